//! Shrinking POMCP.

//! Lawnmower.

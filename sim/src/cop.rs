//! cop (to be written).

//! navigator (to be written).

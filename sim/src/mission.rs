//! mission (to be written).

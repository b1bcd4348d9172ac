//! Random valid worlds (to be written).

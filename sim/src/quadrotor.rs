//! quadrotor (to be written).

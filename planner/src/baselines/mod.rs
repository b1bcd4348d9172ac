//! The paper's non-POMCP baselines.

pub mod greedy;
pub mod lawnmower;


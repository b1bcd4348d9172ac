//! Metrics: the paper's COP metrics (completeness, accuracy, reporting latency) and the one
//! statistics module every table and figure uses.

pub mod cop;
pub mod stats;

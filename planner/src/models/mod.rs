//! Classic benchmark POMDPs that check the generic solver against known answers.

pub mod rocksample;
pub mod tiger;

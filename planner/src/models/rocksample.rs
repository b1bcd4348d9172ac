//! RockSample(n, k) (Smith & Simmons 2004), the standard POMCP benchmark.

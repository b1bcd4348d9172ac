//! Benchmark support for sarbox (the benches live in benches/).

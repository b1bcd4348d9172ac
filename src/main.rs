//! The `sarbox` command line: a thin layer over the `sarbox` library and the sarbox crates.
//!
//! Exit codes: 0 ok, 1 the run failed, 2 bad input (file or argument). Errors go to
//! stderr; results go to stdout or into files.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}

//! `alv-pitch`: the command-line tool of the ALV pitch autopilot study.
//!
//! Exit codes: 0 done, 2 bad input (arguments, scenario, values out of
//! range, options that do not apply, campaign directories that do not fit),
//! 1 a fault of the system (a file that cannot be written, say). Errors are
//! printed on one line with their causes.

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    cli::main()
}

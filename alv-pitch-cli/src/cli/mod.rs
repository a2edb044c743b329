//! The command line of `alv-pitch`: one file per command, each parsing its
//! options, calling the library and reporting. `args` holds the top-level
//! parser, `common` what the commands share.
//!
//! Exit codes: 0 done, 2 bad input (arguments, scenario, values out of
//! range, options that do not apply, campaign directories that do not fit),
//! 1 a fault of the system (a file that cannot be written, say). Errors are
//! printed on one line with their causes.

use std::io::Write as _;
use std::process::ExitCode;

use alv_pitch::error::{chain, Error};
use clap::{CommandFactory, Parser};

/// Writes a line to standard error, and carries on if it cannot: a
/// diagnostic that cannot be shown (`2>/dev/full`) must not lose the
/// results, nor turn a success into a panic.
macro_rules! note {
    ($($arg:tt)*) => {{
        let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("{}\n", format_args!($($arg)*)));
    }};
}

mod analyze;
mod args;
mod coefficients;
mod common;
mod design;
mod merge;
mod monte_carlo;
mod monte_carlo_margins;
mod scenario;
mod simulate;
mod sweep;

use args::{Cli, Cmd};

/// Runs the parsed command line.
fn run(cli: Cli) -> Result<(), Error> {
    // The dispatch caps are read once a process, at the first flight: a
    // value they do not take is refused first, whatever the command.
    alv_pitch_cli::campaign::check_environment()?;
    let top = &cli.top;
    match cli.command {
        Cmd::Scenario(c) => c.run(top),
        Cmd::Coefficients(c) => c.run(top),
        Cmd::Design(c) => c.run(top),
        Cmd::Analyze(c) => c.run(top),
        Cmd::Simulate(c) => c.run(top),
        Cmd::MonteCarlo(c) => c.run(top),
        Cmd::MonteCarloMargins(c) => c.run(top),
        Cmd::Merge(c) => c.run(top),
        Cmd::Sweep(c) => c.run(top),
    }
}

/// A clap error (or help) in the tool's terms: help and version go to
/// standard output (exit 0, or 1 when it cannot be written), an error to
/// standard error on one line (exit 2).
fn clap_exit(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind as K;
    if matches!(e.kind(), K::DisplayHelp | K::DisplayVersion) {
        let text = e.render().to_string();
        let mut out = std::io::stdout().lock();
        return match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                let what = if e.kind() == K::DisplayHelp {
                    "help"
                } else {
                    "version"
                };
                note!("error: cannot write the {what} to standard output: {err}");
                ExitCode::from(1)
            }
        };
    }
    // A value its option's parser refused reads as every other bad value
    // does: `--lanes = 0: must be 1, 4 or 8 (...)`, the value escaped.
    if e.kind() == K::ValueValidation {
        use clap::error::{ContextKind, ContextValue};
        let text = |k| match e.get(k) {
            Some(ContextValue::String(s)) => Some(s.clone()),
            _ => None,
        };
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        if let (Some(arg), Some(value), Some(why)) = (
            text(ContextKind::InvalidArg),
            text(ContextKind::InvalidValue),
            source,
        ) {
            let flag = arg.split([' ', '=']).next().unwrap_or(&arg).to_string();
            let shown = alv_pitch::error::clip(&value, alv_pitch::error::MAX_SHOWN);
            let line =
                alv_pitch::error::clip(&format!("{flag} = {shown}: {why}"), alv_pitch::error::MAX_MESSAGE);
            note!("error: {line}");
            return ExitCode::from(2);
        }
    }
    let text = e.render().to_string();
    let mut parts: Vec<String> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .map(|l| l.strip_prefix("error: ").unwrap_or(l).to_string())
        .collect();
    if e.kind() == K::DisplayHelpOnMissingArgumentOrSubcommand {
        parts = vec![format!(
            "a command is needed: {}",
            Cli::command()
                .get_subcommands()
                .map(|c| c.get_name().to_string())
                .filter(|n| n != "help")
                .collect::<Vec<_>>()
                .join(", ")
        )];
    }
    let line = alv_pitch::error::clip(&parts.join("; "), alv_pitch::error::MAX_MESSAGE);
    note!("error: {line} (see --help)");
    ExitCode::from(2)
}

/// The tool: parses the command line, runs the command, and maps its
/// result to the exit code.
pub fn main() -> ExitCode {
    // A write past a file-size limit (ulimit -f) fails with EFBIG and is
    // reported, instead of killing the process with SIGXFSZ and leaving
    // its temporary files behind.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore" before any thread
    // starts; no handler runs.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return clap_exit(e),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The library names its parameters; the messages name the
            // options the user typed.
            let e = e.named_by(&common::flag);
            note!("error: {}", chain(&e));
            ExitCode::from(e.exit_code())
        }
    }
}

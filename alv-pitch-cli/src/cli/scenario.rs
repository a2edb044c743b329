//! `alv-pitch scenario`: print a scenario: the effective one (defaults, then --scenario FILE,

use std::path::PathBuf;

use alv_pitch::error::{Error, Fault, Name};
use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::InputError;
use clap::Args;

use super::args::ScenarioArgs;
use super::common::load;

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct ScenarioCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// Print the defaults as commented TOML (every parameter, with units).
    #[arg(long, conflicts_with = "check")]
    pub(super) print_default: bool,
    /// Check FILE (with any --set) and print the effective scenario, or
    /// the error (exit 2).
    #[arg(long, value_name = "FILE")]
    pub(super) check: Option<PathBuf>,
}

impl ScenarioCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            print_default,
            check,
        } = self;
        let sc = top.then(&sc)?;
        if print_default {
            if sc.scenario.is_some() {
                return Err(InputError::option(
                    Name::Flag("--scenario"),
                    "--print-default prints the defaults and reads no file",
                )
                .into());
            }
            if !sc.set.is_empty() {
                return Err(InputError::option(
                    Name::Flag("--set"),
                    "does not apply to --print-default (the defaults are printed as they are)",
                )
                .into());
            }
            return alv_pitch_cli::output::print(DEFAULT_TOML.as_bytes());
        }
        if check.is_some() && sc.scenario.is_some() {
            return Err(InputError::option(
                Name::Flag("--scenario"),
                "give the file to check once, with --check",
            )
            .into());
        }
        let sc = ScenarioArgs {
            scenario: check.or(sc.scenario),
            set: sc.set,
        };
        let scenario = load(&sc)?;
        scenario.validate()?;
        let text = toml::to_string(&scenario).map_err(|e| Error::Internal(Fault::Toml(e)))?;
        let origin = sc
            .scenario
            .as_ref()
            .map_or("the defaults".to_string(), |p| alv_pitch::error::shown(p));
        let sets = if sc.set.is_empty() {
            String::new()
        } else {
            format!(" with --set {}", sc.set.join(" --set "))
        };
        let origin = alv_pitch::error::clip(&format!("{origin}{sets}"), 1000);
        alv_pitch_cli::output::print(format!("# the effective scenario: {origin}\n{text}").as_bytes())
    }
}

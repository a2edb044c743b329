//! `alv-pitch merge`: merge shard directories into what one campaign would have written.

use std::path::{Path, PathBuf};

use alv_pitch::error::{Error, Name};
use alv_pitch::InputError;
use alv_pitch_cli::campaign;
use clap::Args;

use super::args::ScenarioArgs;

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct MergeCmd {
    /// The shard directories.
    #[arg(required = true)]
    pub(super) dirs: Vec<PathBuf>,
    /// Output directory, written as a set when complete.
    #[arg(long)]
    pub(super) out: PathBuf,
    /// Replace an --out that holds something other than a campaign.
    #[arg(long)]
    pub(super) force: bool,
}

impl MergeCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self { dirs, out, force } = self;
        let why = "merge uses the scenario the shards were run with";
        if top.scenario.is_some() {
            return Err(InputError::option(Name::Flag("--scenario"), why).into());
        }
        if !top.set.is_empty() {
            return Err(InputError::option(Name::Flag("--set"), why).into());
        }
        let d: Vec<&Path> = dirs.iter().map(|p| p.as_path()).collect();
        // Shards of monte-carlo-margins, or of monte-carlo.
        if d.first().is_some_and(|f| campaign::margins::is_margins_shard(f)) {
            campaign::margins::merge_margins(&d, &out, force)?;
        } else {
            campaign::merge(&d, &out, force)?;
        }
        note!(
            "alv-pitch: merged {} shard(s) into {}",
            d.len(),
            alv_pitch::error::shown(&out)
        );
        Ok(())
    }
}

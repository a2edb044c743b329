//! `alv-pitch sweep`: metrics against one numeric scenario parameter.

use std::path::PathBuf;

use alv_pitch::error::{Error, Name};
use alv_pitch::{Autopilot, InputError};
use alv_pitch_cli::campaign::LaneCount;
use alv_pitch_cli::sweep;
use clap::Args;

use super::args::{finite, lanes, LawArg, ScenarioArgs};
use super::common::{load, not_the_scenario, one_source, other_law, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct SweepCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// TOML path of the parameter, e.g. dsm.wn, csm.rho, csm.k, dsm.eps, vehicle.cmq.
    #[arg(long)]
    pub(super) param: String,
    /// Comma-separated values.
    #[arg(long, value_parser = finite, value_delimiter = ',', allow_hyphen_values = true, required = true)]
    pub(super) values: Vec<f64>,
    /// The autopilot.
    #[arg(long, value_enum)]
    pub(super) law: LawArg,
    /// Values flown at once in the vector lanes of one core, for a parameter
    /// of the disturbances (the others change the autopilot and fly one by
    /// one): 1, 4 or 8 (4 fly in the 8-lane loop with copies in the spare
    /// lanes); the outputs are the same byte for byte. Default: 8.
    #[arg(long, allow_hyphen_values = true, value_parser = lanes)]
    pub(super) lanes: Option<alv_pitch_cli::campaign::LaneCount>,
    /// Output directory for sweep.csv and the figure (CSV on stdout when absent).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// Replace an --out that holds something other than a sweep.
    #[arg(long)]
    pub(super) force: bool,
}

impl SweepCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            param,
            values,
            law,
            lanes,
            out,
            force,
        } = self;
        let sc = top.then(&sc)?;
        let lanes = lanes.unwrap_or_default();
        if force && out.is_none() {
            return Err(InputError::option(Name::Flag("--force"), "applies with --out only").into());
        }
        let flown = Autopilot::from(law);
        sets_apply(
            &sc,
            &["dispersions", other_law(flown)],
            "a sweep flies the nominal truth with one law",
        )?;
        one_source(&sc, &param, "--param", true)?;
        if let Some(o) = &out {
            not_the_scenario(&sc.scenario, "--out", o)?;
        }
        let base = load(&sc)?;
        let law = Autopilot::from(law);
        // Every value is checked before the first flight, and the
        // directory before the work.
        let scenarios = sweep::scenarios(&base, &param, &values, law)?;
        let m = sweep::manifest(&base, &param, &values, law);
        let set = match &out {
            Some(dir) => Some(sweep::open(dir, &m, force)?),
            None => None,
        };
        let n = values.len();
        let (result, flown_in) = sweep::fly_values_in_lanes(m, scenarios, lanes, |i, v| {
            note!("alv-pitch: sweep {param} = {v:?} ({}/{n})", i + 1)
        })?;
        if flown_in > 1 {
            note!(
                "alv-pitch: {n} values flown {flown_in} at a time in lanes ({})",
                alv_pitch_cli::campaign::dispatch(flown_in)
            );
        } else if matches!(lanes, LaneCount::Four | LaneCount::Eight) {
            note!(
                "alv-pitch: {param} changes the autopilot or the nominal flight: its values flew one by one"
            );
        }
        let Some(set) = set else {
            return alv_pitch_cli::output::print(result.csv().as_bytes());
        };
        sweep::write(set.path(), &result).map_err(|e| set.shown(e))?;
        set.commit()?;
        note!(
            "alv-pitch: wrote sweep.csv ({n} rows), sweep.json and sweep.svg/png to {}",
            out.as_deref().map_or(String::new(), alv_pitch::error::shown)
        );
        Ok(())
    }
}

//! `alv-pitch design`: the DSM design at one instant, as JSON.

use alv_pitch::design_report::design_at;
use alv_pitch::error::{Error, Name};
use alv_pitch::Study;
use clap::Args;

use super::args::{finite, ScenarioArgs};
use super::common::{as_options, finite_arg, load, one_source, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct DesignCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// Time, s.
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub(super) at: f64,
    /// ITAE natural frequency, rad/s (the scenario's when absent).
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub(super) wn: Option<f64>,
}

impl DesignCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self { sc, at, wn } = self;
        let sc = top.then(&sc)?;
        sets_apply(
            &sc,
            &["csm", "dispersions", "disturbances", "loss"],
            "the DSM design depends on the nominal flight, the servo and the dsm table",
        )?;
        one_source(&sc, "dsm.wn", "--wn", wn.is_some())?;
        let mut scenario = load(&sc)?;
        if let Some(wn) = wn {
            scenario.dsm.wn = wn;
        }
        // A bad value given as --wn is reported under that name.
        let given: &[(&str, &'static str)] = if wn.is_some() { &[("dsm.wn", "--wn")] } else { &[] };
        let study = Study::new(scenario).map_err(|e| as_options(e, given))?;
        let h = study.scenario().program.horizon;
        finite_arg(
            Name::Flag("--at"),
            at,
            (0.0..=h).contains(&at),
            "a time in [0, horizon] s",
        )?;
        let j = alv_pitch_cli::output::json_text(&design_at(&study, at)?, false, "the design")?;
        alv_pitch_cli::output::print(format!("{j}\n").as_bytes())
    }
}

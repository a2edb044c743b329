//! `alv-pitch simulate`: simulate one autopilot over the flight.

use std::path::PathBuf;
use std::time::Instant;

use alv_pitch::error::{Allowed, Error, Name};
use alv_pitch::{Autopilot, InputError, Study};
use alv_pitch_cli::output::{recorder_csv, write_outputs, Destination, FileKind};
use clap::Args;

use super::args::{at_least_one, finite, LawArg, ScenarioArgs};
use super::common::{as_options, check_outputs, load, ms, one_source, other_law, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct SimulateCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// The autopilot.
    #[arg(long, value_enum)]
    pub(super) law: LawArg,
    /// DSM natural frequency, rad/s (with --law dsm only).
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub(super) wn: Option<f64>,
    /// Switching gain of the chosen law: rad/s^2 for the CSM, rad for the
    /// DSM.
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub(super) rho: Option<f64>,
    /// Integration and control step, s.
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub(super) dt: Option<f64>,
    /// Trace CSV (`-`: standard output).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// Metrics JSON (`-` or absent: standard output).
    #[arg(long)]
    pub(super) metrics: Option<PathBuf>,
    /// Record every N-th integration step in the trace (with --out only; 10
    /// when absent).
    #[arg(long = "every-steps", value_name = "N", allow_hyphen_values = true, value_parser = at_least_one)]
    pub(super) every: Option<usize>,
    /// Replace an existing --out or --metrics file that is not this
    /// command's output (a rerun's files are replaced without it).
    #[arg(long)]
    pub(super) force: bool,
    /// The old name of --every-steps, refused with the new one.
    #[arg(long = "every", hide = true, allow_hyphen_values = true)]
    pub(super) old_every: Option<String>,
}

impl SimulateCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            law,
            wn,
            rho,
            dt,
            out,
            metrics,
            every,
            force,
            old_every,
        } = self;
        if old_every.is_some() {
            return Err(InputError::option(
                Name::Flag("--every"),
                "is --every-steps here (integration steps between trace rows); analyze's --every is in seconds",
            )
            .into());
        }
        simulate(
            &top.then(&sc)?,
            law.into(),
            wn,
            rho,
            dt,
            out,
            metrics,
            every,
            force,
        )
    }
}

/// The largest trace `simulate` records (rows), about 160 MB.
const MAX_TRACE_ROWS: f64 = 1e6;

/// `simulate`: one flight, its metrics and (with `out`) its trace.
#[allow(clippy::too_many_arguments)] // one per option of the command
fn simulate(
    sc: &ScenarioArgs,
    law: Autopilot,
    wn: Option<f64>,
    rho: Option<f64>,
    dt: Option<f64>,
    out: Option<PathBuf>,
    metrics: Option<PathBuf>,
    every: Option<usize>,
    force: bool,
) -> Result<(), Error> {
    sets_apply(
        sc,
        &["dispersions", other_law(law)],
        "simulate flies the nominal truth with one law",
    )?;
    if wn.is_some() && law == Autopilot::Csm {
        return Err(InputError::option(
            Name::Flag("--wn"),
            "applies to --law dsm only (the CSM has no natural frequency)",
        )
        .into());
    }
    if every.is_some() && out.is_none() {
        return Err(InputError::option(
            Name::Flag("--every-steps"),
            "applies with --out only (no trace is written without it)",
        )
        .into());
    }
    let every = every.unwrap_or(10);
    if every == 0 {
        return Err(InputError::field(Name::Flag("--every-steps"), 0.0, "at least 1").into());
    }
    let trace_to = out.as_deref().map(Destination::of);
    let metrics_to = metrics.as_deref().map_or(Destination::Stdout, Destination::of);
    let outputs: Vec<(&Destination, FileKind, &str)> = trace_to
        .iter()
        .map(|d| (d, FileKind::Trace, "--out"))
        .chain([(&metrics_to, FileKind::Metrics, "--metrics")])
        .collect();
    check_outputs(&sc.scenario, &outputs, force)?;
    one_source(sc, "dsm.wn", "--wn", wn.is_some())?;
    let rho_path = match law {
        Autopilot::Csm => "csm.rho",
        Autopilot::Dsm => "dsm.rho",
    };
    one_source(sc, rho_path, "--rho", rho.is_some())?;
    one_source(sc, "integrator.dt", "--dt", dt.is_some())?;
    let mut scenario = load(sc)?;
    if let Some(wn) = wn {
        scenario.dsm.wn = wn;
    }
    if let Some(rho) = rho {
        match law {
            Autopilot::Csm => scenario.csm.rho = rho,
            Autopilot::Dsm => scenario.dsm.rho = rho,
        }
    }
    if let Some(dt) = dt {
        scenario.integrator.dt = dt;
    }
    // A bad value given as an argument is reported under its name.
    let given: Vec<(&str, &'static str)> = [
        (dt.is_some(), "integrator.dt", "--dt"),
        (wn.is_some(), "dsm.wn", "--wn"),
        (rho.is_some(), rho_path, "--rho"),
    ]
    .into_iter()
    .filter_map(|(set, path, flag)| set.then_some((path, flag)))
    .collect();
    let start = Instant::now();
    let study = Study::new(scenario).map_err(|e| as_options(e, &given))?;
    let steps = study.span().steps as f64;
    if trace_to.is_some() && steps / every as f64 > MAX_TRACE_ROWS {
        return Err(InputError::field(
            Name::Flag("--every-steps"),
            every as f64,
            Allowed::bound(
                "at least ",
                (steps / MAX_TRACE_ROWS).ceil(),
                " for a trace of at most 1e6 rows",
            ),
        )
        .into());
    }
    let nominal_time = start.elapsed();
    let every = if trace_to.is_some() { every } else { 0 };
    let mut flight = study.prepare(law, None)?;
    let setup_time = start.elapsed();
    let run = flight.fly(&study, every);
    note!(
        "alv-pitch: {} over {:?} s: set-up {} ms (nominal flight {} ms), flight {} ms ({} steps)",
        law.name(),
        study.scenario().program.horizon,
        ms(setup_time),
        ms(nominal_time),
        ms(run.flight_time),
        run.metrics.steps
    );
    if let (Some(t), Some(r)) = (run.metrics.lost_at, run.metrics.lost_reason) {
        note!(
            "warning: {} lost control at t = {t:?} s ({}; completed: false)",
            law.name(),
            r.name()
        );
    }
    // The trace and the metrics of one flight are a pair: written as one
    // set, so that concurrent runs never leave one's trace beside
    // another's metrics.
    let trace_text = run.trace.as_ref().map(recorder_csv);
    let m = alv_pitch_cli::output::json_text(&run.metrics, false, "the metrics")?;
    let metrics_text = format!("{m}\n");
    let mut set: Vec<(&Destination, FileKind, &[u8])> = Vec::new();
    if let (Some(to), Some(text)) = (&trace_to, &trace_text) {
        set.push((to, FileKind::Trace, text.as_bytes()));
    }
    set.push((&metrics_to, FileKind::Metrics, metrics_text.as_bytes()));
    write_outputs(&set, force)?;
    if let (Some(Destination::File(p)), Some(tr)) = (&trace_to, &run.trace) {
        note!(
            "alv-pitch: wrote the trace ({} rows, every {every} steps) to {}",
            tr.rows().count(),
            alv_pitch::error::shown(p)
        );
    }
    if let Destination::File(p) = &metrics_to {
        note!("alv-pitch: wrote the metrics to {}", alv_pitch::error::shown(p));
    }
    Ok(())
}

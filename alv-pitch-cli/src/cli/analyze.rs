//! `alv-pitch analyze`: frozen-time margins and closed-loop poles along the flight, the loop

use std::path::PathBuf;
use std::time::Instant;

use alv_pitch::error::{chain, Allowed, Error, Name, Param};
use alv_pitch::{Autopilot, InputError, Study};
use alv_pitch_cli::output::{write_outputs, Destination, FileKind};
use clap::Args;

use super::args::{finite, LawArg, ScenarioArgs};
use super::common::{check_outputs, finite_arg, flag, load, ms, other_law, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct AnalyzeCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// The autopilot.
    #[arg(long, value_enum)]
    pub(super) law: LawArg,
    /// One instant, s.
    #[arg(long, value_parser = finite, allow_hyphen_values = true, conflicts_with = "every")]
    pub(super) at: Option<f64>,
    /// Spacing of the instants 0, DT, 2 DT, ... up to the horizon, in
    /// seconds (1 s when neither --at nor --every is given).
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub(super) every: Option<f64>,
    /// Margins and poles CSV (`-` or absent: standard output; not
    /// written when only --loop-at/--loop-out are given).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// The instant of the exported broken loop, s.
    #[arg(long, value_parser = finite, allow_hyphen_values = true, requires = "loop_out")]
    pub(super) loop_at: Option<f64>,
    /// The broken loop at --loop-at as JSON {t, law, states, a, b, c, d,
    /// margins, closed_loop_poles}, row-major (`-`: standard output).
    #[arg(long, requires = "loop_at")]
    pub(super) loop_out: Option<PathBuf>,
    /// How the frozen matrices are taken: central differences, which refuse
    /// a kink met within their step (the figures' way), or dual numbers,
    /// exact to rounding (docs/analysis.md compares them).
    #[arg(long, value_enum, default_value = "differences")]
    pub(super) jacobians: JacobiansArg,
    /// Analyse run INDEX of a campaign (its dispersed vehicle and servo,
    /// drawn as monte-carlo and monte-carlo-margins draw it) instead of the
    /// nominal: the rows of that run in monte-carlo-margins' margins.csv.
    #[arg(long, allow_hyphen_values = true, value_parser = super::args::run_index)]
    pub(super) run: Option<usize>,
    /// The seed of the campaign of --run.
    #[arg(long, requires = "run", allow_hyphen_values = true, value_parser = super::args::seed)]
    pub(super) seed: Option<u64>,
    /// Replace an existing --out or --loop-out file that is not this
    /// command's output (a rerun's files are replaced without it).
    #[arg(long)]
    pub(super) force: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub(super) enum JacobiansArg {
    Differences,
    Exact,
}

impl From<JacobiansArg> for alv_pitch::analysis::Jacobians {
    fn from(j: JacobiansArg) -> Self {
        match j {
            JacobiansArg::Differences => Self::Differences,
            JacobiansArg::Exact => Self::Exact,
        }
    }
}

impl AnalyzeCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            law,
            at,
            every,
            out,
            loop_at,
            loop_out,
            jacobians,
            run,
            seed,
            force,
        } = self;
        let sc = top.then(&sc)?;
        let law = Autopilot::from(law);
        if run.is_some() {
            sets_apply(
                &sc,
                &[other_law(law)],
                "the analysis linearises the loop of one law",
            )?;
        } else {
            sets_apply(
                &sc,
                &["dispersions", other_law(law)],
                "the analysis linearises the nominal loop of one law (--run analyses a dispersed run)",
            )?;
        }
        let run = run.map(|i| (i, seed.unwrap_or(alv_pitch_cli::campaign::DEFAULT_SEED)));
        analyze(
            &sc,
            law,
            at,
            every,
            out,
            loop_at,
            loop_out,
            jacobians.into(),
            run,
            force,
        )
    }
}

/// `analyze`: margins and poles at the instants asked, and the broken loop
/// at one instant.
#[allow(clippy::too_many_arguments)] // one per option of the command
fn analyze(
    sc: &ScenarioArgs,
    law: Autopilot,
    at: Option<f64>,
    every: Option<f64>,
    out: Option<PathBuf>,
    loop_at: Option<f64>,
    loop_out: Option<PathBuf>,
    jacobians: alv_pitch::analysis::Jacobians,
    run: Option<(usize, u64)>,
    force: bool,
) -> Result<(), Error> {
    use alv_pitch::analysis;
    let table = out.is_some() || at.is_some() || every.is_some() || loop_out.is_none();
    let csv_to = table.then(|| out.as_deref().map_or(Destination::Stdout, Destination::of));
    let json_to = loop_out.as_deref().map(Destination::of);
    if let Some(dt) = every {
        finite_arg(Name::Flag("--every"), dt, dt > 0.0, "a spacing > 0 s")?;
    }
    let outputs: Vec<(&Destination, FileKind, &str)> = csv_to
        .iter()
        .map(|d| (d, FileKind::Margins, "--out"))
        .chain(json_to.iter().map(|d| (d, FileKind::Loop, "--loop-out")))
        .collect();
    check_outputs(&sc.scenario, &outputs, force)?;
    let study = Study::new(load(sc)?)?;
    let horizon = study.nominal().horizon();
    // Run `i` of seed `s`: its truth, as the campaigns draw it.
    let truth = match run {
        None => None,
        Some((i, seed)) => {
            let draw = study.scenario().dispersions.draw(seed, i as u64);
            Some(
                study
                    .truth(&draw.apply(study.scenario()))
                    .map_err(|e| InputError::Run {
                        run: i,
                        draw: draw.describe(),
                        source: Box::new(e),
                    })?,
            )
        }
    };
    let autopilots = study.autopilots(&[law])?;
    let analyse =
        |times: &[f64]| analysis::analyse_against(&study, &autopilots, law, truth.as_ref(), times, jacobians);
    let times = match (at, every) {
        (Some(t), _) => {
            finite_arg(
                Name::Flag("--at"),
                t,
                (0.0..=horizon).contains(&t),
                "a time in [0, horizon] s",
            )?;
            vec![t]
        }
        (None, dt) => {
            let dt = dt.unwrap_or(1.0);
            if horizon / dt + 1.0 > analysis::MAX_INSTANTS as f64 {
                return Err(InputError::field(
                    Name::Flag("--every"),
                    dt,
                    Allowed::bound(
                        "at least ",
                        horizon / (analysis::MAX_INSTANTS - 1) as f64,
                        " s for at most 100000 instants",
                    ),
                )
                .into());
            }
            analysis::instants(&study, 0.0, dt)
        }
    };
    if let Some(t) = loop_at {
        finite_arg(
            Name::Flag("--loop-at"),
            t,
            (0.0..=horizon).contains(&t),
            "a time in [0, horizon] s",
        )?;
    }
    // The analysis names the instant it was given; the user gave it as
    // --at, --every (or its default) or --loop-at.
    let instants = if at.is_some() { "--at" } else { "--every" };
    let by = |option: &'static str| {
        move |e: InputError| e.named_by(&|p| if p == Param::At { option } else { flag(p) })
    };
    let start = Instant::now();
    // Both outputs are computed first, then written as one set.
    let mut csv = None;
    if csv_to.is_some() {
        let mut a = analyse(&times).map_err(by(instants))?;
        a.skipped = a.skipped.into_iter().map(|(t, e)| (t, by(instants)(e))).collect();
        for (t, e) in &a.skipped {
            note!("alv-pitch: t = {t:?} s skipped: {}", chain(e));
        }
        if a.rows.is_empty() {
            // Nothing to write: the (first) reason is the error.
            return Err(a
                .skipped
                .into_iter()
                .next()
                .expect("at least one instant")
                .1
                .into());
        }
        csv = Some((analysis::csv(law, &a.rows), a.rows.len(), start.elapsed()));
    }
    let mut json = None;
    if let (Some(t), Some(_)) = (loop_at, &json_to) {
        let mut a = analyse(&[t]).map_err(by("--loop-at"))?;
        let f = match a.rows.pop() {
            Some(f) => f,
            None => return Err(by("--loop-at")(a.skipped.remove(0).1).into()),
        };
        let text = alv_pitch_cli::output::json_text(&analysis::loop_json(&f), true, "the loop JSON")?;
        json = Some((format!("{text}\n"), t));
    }
    let mut set: Vec<(&Destination, FileKind, &[u8])> = Vec::new();
    if let (Some(to), Some((text, _, _))) = (&csv_to, &csv) {
        set.push((to, FileKind::Margins, text.as_bytes()));
    }
    if let (Some(to), Some((text, _))) = (&json_to, &json) {
        set.push((to, FileKind::Loop, text.as_bytes()));
    }
    write_outputs(&set, force)?;
    if let (Some(Destination::File(p)), Some((_, n, took))) = (&csv_to, &csv) {
        note!(
            "alv-pitch: wrote {n} instants of the {} loop to {} in {} ms",
            law.name(),
            alv_pitch::error::shown(p),
            ms(*took)
        );
    }
    if let (Some(Destination::File(p)), Some((_, t))) = (&json_to, &json) {
        note!(
            "alv-pitch: wrote the {} loop at t = {t:?} s to {}",
            law.name(),
            alv_pitch::error::shown(p)
        );
    }
    Ok(())
}

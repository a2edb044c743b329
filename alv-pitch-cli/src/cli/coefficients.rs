//! `alv-pitch coefficients`: the nominal flight and the pitch coefficients as CSV.

use std::path::PathBuf;

use alv_pitch::error::{Allowed, Error, Name};
use alv_pitch::scenario::MAX_TABLE_POINTS;
use alv_pitch::{InputError, Study};
use alv_pitch_cli::output::{coefficients_csv, write_outputs, Destination, FileKind};
use clap::Args;

use super::args::{finite, ScenarioArgs};
use super::common::{check_outputs, finite_arg, load, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct CoefficientsCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// Sampling interval of the table, s (on the nominal's 10 ms grid).
    #[arg(
        long = "sample-dt",
        value_name = "S",
        default_value_t = 0.1,
        allow_hyphen_values = true,
        value_parser = finite
    )]
    pub(super) dt: f64,
    /// Output file (`-` or absent: standard output).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// Replace an existing --out file that is not a coefficient table (a
    /// rerun's file is replaced without it).
    #[arg(long)]
    pub(super) force: bool,
    /// The old name of --sample-dt, refused with the new one.
    #[arg(long = "dt", hide = true, allow_hyphen_values = true)]
    pub(super) old_dt: Option<String>,
}

impl CoefficientsCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            dt,
            out,
            force,
            old_dt,
        } = self;
        if old_dt.is_some() {
            return Err(InputError::option(
                Name::Flag("--dt"),
                "is --sample-dt here (the table's spacing, s); --dt is simulate's integration step",
            )
            .into());
        }
        let sc = top.then(&sc)?;
        sets_apply(
            &sc,
            &[
                "disturbances",
                "servo",
                "gyro",
                "integrator",
                "csm",
                "dsm",
                "loss",
                "dispersions",
            ],
            "the coefficients depend on the vehicle and the program only",
        )?;
        let to = out.as_deref().map_or(Destination::Stdout, Destination::of);
        check_outputs(&sc.scenario, &[(&to, FileKind::Coefficients, "--out")], force)?;
        let study = Study::new(load(&sc)?)?;
        let h = study.scenario().program.horizon;
        finite_arg(
            Name::Flag("--sample-dt"),
            dt,
            dt > 0.0 && dt <= h && h / dt <= MAX_TABLE_POINTS,
            "in [horizon/1e6, horizon] s (at most 1e6 rows)",
        )?;
        // Rows are the nominal's grid points: a spacing off that grid
        // is refused, never rounded to it.
        let grid = study.nominal().dt();
        if alv_pitch::scenario::whole_steps(dt, grid).is_none() {
            return Err(InputError::field(
                Name::Flag("--sample-dt"),
                dt,
                Allowed::bound(
                    "a whole multiple of the nominal's grid program.table_dt = ",
                    grid,
                    " s (rows are its points)",
                ),
            )
            .into());
        }
        let csv = coefficients_csv(study.nominal(), dt);
        write_outputs(&[(&to, FileKind::Coefficients, csv.as_bytes())], force)?;
        if let Destination::File(p) = &to {
            note!(
                "alv-pitch: wrote {} rows of the coefficients to {}",
                csv.lines().count() - 1,
                alv_pitch::error::shown(p)
            );
        }
        Ok(())
    }
}

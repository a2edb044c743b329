//! The error of a coarser grid for the dispersed truth trajectory: flies the
//! first `n` draws of a campaign (seed 1) against truths built on grids of
//! 0.02, 0.05 and 0.1 s, and prints the largest differences of the metrics
//! from the 0.01 s grid of the study, with the cost of building each truth.
//!
//! Run: `cargo run --release -p alv-pitch --example truth_grid -- 40`
use std::time::Instant;

use alv_pitch::{Autopilot, Scenario, Study};

fn main() {
    let n: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(20);
    let study = Study::new(Scenario::default()).expect("default scenario is valid");
    let disp = study.scenario().dispersions;
    println!(
        "grid s | build ms | law | max d(max theta_e) deg | its rel. | max d(RMS theta_e) deg | max d(max alpha) deg | max rel. d(TV delta_c) | verdicts differ"
    );
    for grid in [0.01, 0.02, 0.05, 0.1] {
        for law in [Autopilot::Csm, Autopilot::Dsm] {
            let (mut dte, mut rte, mut drms, mut dal, mut dtv, mut verdicts, mut build) =
                (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0, 0.0);
            for i in 0..n {
                let draw = disp.draw(1, i);
                let sc = draw.apply(study.scenario());
                // The reference on the study's grid (a campaign's draw puts
                // its truth on dispersions.truth_table_dt).
                let mut fine_sc = sc.clone();
                fine_sc.program.table_dt = study.scenario().program.table_dt;
                let fine = study.truth(&fine_sc).expect("valid truth");
                let mut coarse_sc = sc.clone();
                coarse_sc.program.table_dt = grid;
                let start = Instant::now();
                let coarse = study.truth(&coarse_sc).expect("valid truth");
                build += start.elapsed().as_secs_f64() * 1e3;
                let a = study.simulate_against(law, 0, &fine).unwrap().metrics;
                let b = study.simulate_against(law, 0, &coarse).unwrap().metrics;
                if a.completed != b.completed {
                    verdicts += 1;
                    continue;
                }
                dte = dte.max((a.max_abs_theta_e_deg - b.max_abs_theta_e_deg).abs());
                rte =
                    rte.max(((a.max_abs_theta_e_deg - b.max_abs_theta_e_deg) / a.max_abs_theta_e_deg).abs());
                drms = drms.max((a.rms_theta_e_deg - b.rms_theta_e_deg).abs());
                dal = dal.max((a.max_abs_alpha_deg - b.max_abs_alpha_deg).abs());
                dtv = dtv.max(((a.tv_delta_c_deg - b.tv_delta_c_deg) / a.tv_delta_c_deg).abs());
            }
            // The study's own grid builds the same truth: no difference at all.
            if grid == study.scenario().program.table_dt {
                assert_eq!(
                    (dte, drms, dal, dtv, verdicts),
                    (0.0, 0.0, 0.0, 0.0, 0),
                    "{grid} s: the study's grid"
                );
            }
            println!(
                "{grid} | {:.3} | {} | {dte:.2e} | {rte:.2e} | {drms:.2e} | {dal:.2e} | {dtv:.2e} | {verdicts}",
                build / n as f64,
                law.name()
            );
        }
    }
}

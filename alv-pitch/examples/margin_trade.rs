//! How `rho/eps` and `wn` trade frozen-time margin for tracking: the table
//! of docs/reproduction.md ("Frozen-time margins").
//!
//! For each design, the worst margins over t = 1..100 s (every second) and
//! the max `|theta_e|` of its flight at the defaults otherwise.
//!
//! ```sh
//! cargo run --release -p alv-pitch --example margin_trade
//! ```

use alv_pitch::analysis::{analyse, instants};
use alv_pitch::{Autopilot, Scenario, Study};

/// One row of the table, as markdown.
fn row(sc: Scenario, law: Autopilot, label: &str) -> Result<String, alv_pitch::InputError> {
    let study = Study::new(sc)?;
    let a = analyse(&study, law, &instants(&study, 1.0, 1.0))?;
    let worst = |f: &dyn Fn(&alv_pitch::analysis::Frozen) -> Option<f64>, max: bool| {
        a.rows
            .iter()
            .filter_map(f)
            .reduce(|x, y| if (y > x) == max { y } else { x })
    };
    let m = |v: Option<f64>, inf: &str| v.map_or(inf.to_string(), |x| format!("{x:.3}"));
    let gm_low = worst(&|f| f.margins.gain_margin_low().map(|p| p.gain_margin_db()), true);
    let gm_high = worst(
        &|f| f.margins.gain_margin_high().map(|p| p.gain_margin_db()),
        false,
    );
    let pm = worst(&|f| f.margins.phase_margin().map(|g| g.phase_margin_deg), false);
    let dm = worst(&|f| f.margins.delay_margin().map(|d| d.1 * 1e3), false);
    let wc = worst(&|f| f.margins.phase_margin().map(|g| g.w), true);
    let unstable = a.rows.iter().filter(|f| !f.margins.is_stable()).count();
    // What the columns mean: a gain-reduction margin is a loss of gain (dB
    // <= 0), a gain-increase margin a rise (dB >= 0), and a stable loop's
    // worst phase margin is positive.
    assert!(
        gm_low.is_none_or(|g| g <= 0.0),
        "{label}: gain-reduction margin {gm_low:?} dB"
    );
    assert!(
        gm_high.is_none_or(|g| g >= 0.0),
        "{label}: gain-increase margin {gm_high:?} dB"
    );
    if unstable == 0 {
        assert!(
            pm.is_none_or(|p| p > 0.0),
            "{label}: stable with phase margin {pm:?} deg"
        );
    }
    let metrics = study.simulate(law, 0)?.metrics;
    Ok(format!(
        "| {label} | {} | {} | {} | {} | {} | {unstable} | {:.4} |",
        m(gm_low, "-inf"),
        m(gm_high, "inf"),
        m(pm, "-"),
        m(dm, "-"),
        m(wc, "-"),
        metrics.max_abs_theta_e_deg
    ))
}

fn main() -> Result<(), alv_pitch::InputError> {
    let base = Scenario::default();
    println!("| design | gain-red. (dB) | gain-inc. (dB) | PM (deg) | delay (ms) | crossover (rad/s) | unstable instants | max theta_e (deg) |");
    println!("|---|---|---|---|---|---|---|---|");
    for (rho, eps) in [(0.01, 1e-2), (0.01, 1e-3), (0.1, 1e-2), (0.1, 1e-3), (1.0, 1e-3)] {
        let mut s = base.clone();
        s.csm.rho = rho;
        s.csm.eps = eps;
        println!(
            "{}",
            row(s, Autopilot::Csm, &format!("CSM rho = {rho}, eps = {eps}"))?
        );
    }
    for (rho, wn) in [(0.01, 5.0), (0.1, 5.0), (1.0, 5.0), (0.1, 2.0), (0.1, 10.0)] {
        let mut s = base.clone();
        s.dsm.rho = rho;
        s.dsm.wn = wn;
        println!(
            "{}",
            row(s, Autopilot::Dsm, &format!("DSM rho = {rho}, wn = {wn}"))?
        );
    }
    Ok(())
}

//! The comparison cases of the reproduction and their metrics table: the
//! paper's constants, the documented defaults, and the runs that show why
//! the defaults are what they are. One catalogue, used by
//! `cargo xtask reproduce-figures`, the tests and the benchmarks.

use crate::scenario::{DsmReading, DsmVariant};
use crate::trace::Channel;
use crate::{Autopilot, InputError, Metrics, Run, Scenario, Study};

/// One row of the comparison table.
#[derive(Clone, Debug)]
pub struct Case {
    /// Short identifier (used in `metrics.json`).
    pub id: &'static str,
    /// What the row is.
    pub label: &'static str,
    /// The autopilot.
    pub law: Autopilot,
    /// The scenario.
    pub scenario: Scenario,
}

/// The cases of the table: the paper's constants, the documented defaults
/// and the comparison runs that show why the defaults are what they are.
pub fn cases(base: &Scenario) -> Vec<Case> {
    let with = |f: &dyn Fn(&mut Scenario)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    vec![
        Case {
            id: "csm_paper",
            label: "CSM, paper constants (K = 1, rho = 0.01)",
            law: Autopilot::Csm,
            scenario: base.clone(),
        },
        Case {
            id: "csm_rho_0.1",
            label: "CSM, rho = 0.1 > max abs f12",
            law: Autopilot::Csm,
            scenario: with(&|s| s.csm.rho = 0.1),
        },
        Case {
            id: "dsm_default",
            label: "DSM, default (variant b, rho = 0.1, wn = 5)",
            law: Autopilot::Dsm,
            scenario: base.clone(),
        },
        Case {
            id: "dsm_variant_a",
            label: "DSM, variant a (eq. 25), rho = 0.1",
            law: Autopilot::Dsm,
            scenario: with(&|s| s.dsm.variant = DsmVariant::A),
        },
        Case {
            id: "dsm_paper_rho",
            label: "DSM, variant a, paper rho = 1",
            law: Autopilot::Dsm,
            scenario: with(&|s| {
                s.dsm.variant = DsmVariant::A;
                s.dsm.rho = 1.0;
            }),
        },
        Case {
            id: "dsm_paper_wn",
            label: "DSM, paper wn = 10 Hz (62.83 rad/s)",
            law: Autopilot::Dsm,
            scenario: with(&|s| s.dsm.wn = 20.0 * std::f64::consts::PI),
        },
        Case {
            id: "dsm_rate_all_poles",
            label: "DSM, rejected reading (rate error, 4 poles at ITAE-4)",
            law: Autopilot::Dsm,
            scenario: with(&|s| s.dsm.reading = DsmReading::RateAllPoles),
        },
        Case {
            id: "dsm_wn_2",
            label: "DSM, wn = 2",
            law: Autopilot::Dsm,
            scenario: with(&|s| s.dsm.wn = 2.0),
        },
        Case {
            id: "dsm_wn_20",
            label: "DSM, wn = 20",
            law: Autopilot::Dsm,
            scenario: with(&|s| s.dsm.wn = 20.0),
        },
        Case {
            id: "dsm_wn_30",
            label: "DSM, wn = 30",
            law: Autopilot::Dsm,
            scenario: with(&|s| s.dsm.wn = 30.0),
        },
    ]
}

/// Runs one case.
///
/// # Errors
/// [`InputError`] for a bad scenario.
pub fn run_case(c: &Case, every: usize) -> Result<Run, InputError> {
    Study::new(c.scenario.clone())?.simulate(c.law, every)
}

/// `v` rounded to `n` significant digits, as text.
pub fn sig(v: f64, n: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    let digits = n as i32 - 1 - mag;
    if (-3..=8).contains(&mag) {
        format!("{:.*}", digits.max(0) as usize, v)
    } else {
        format!("{:.*e}", n - 1, v)
    }
}

/// The metrics table in Markdown (4 significant digits).
pub fn metrics_markdown(rows: &[(Case, Metrics)]) -> String {
    let mut s = String::from(
        "| case | completed | lost at (s) | max abs theta_e (deg) | RMS theta_e (deg) | max abs q_e (deg/s) | ITAE theta_e (rad s^2) | max abs delta (deg) | max abs alpha (deg) | TV delta_c (deg) | held designs |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (c, m) in rows {
        let lost = m.lost_at.map_or("-".to_string(), |t| sig(t, 4));
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.label,
            if m.completed { "yes" } else { "no" },
            lost,
            sig(m.max_abs_theta_e_deg, 4),
            sig(m.rms_theta_e_deg, 4),
            sig(m.max_abs_q_e_deg_s, 4),
            sig(m.itae_theta_e, 4),
            sig(m.max_abs_delta_deg, 4),
            sig(m.max_abs_alpha_deg, 4),
            sig(m.tv_delta_c_deg, 4),
            m.held_steps,
        ));
    }
    s
}

/// The metrics of every case as JSON (full precision).
pub fn metrics_json(rows: &[(Case, Metrics)]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|(c, m)| serde_json::json!({"case": c.id, "label": c.label, "metrics": m}))
            .collect(),
    )
}

/// A recorded channel of a run, scaled (empty when the run has no trace
/// or the channel is not the run's law's).
pub fn channel(run: &Run, channel: Channel, scale: f64) -> Vec<f64> {
    run.channel(channel)
        .unwrap_or_default()
        .into_iter()
        .map(|v| v * scale)
        .collect()
}

/// The data of the CSM-vs-DSM comparison figure (Figure 9) from the two
/// runs' traces, sampled at common instants.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Time, s.
    pub t: Vec<f64>,
    /// `theta_e` of the CSM, deg.
    pub theta_e_csm_deg: Vec<f64>,
    /// `theta_e` of the DSM, deg.
    pub theta_e_dsm_deg: Vec<f64>,
    /// `delta_c` of the CSM, deg.
    pub delta_c_csm_deg: Vec<f64>,
    /// `delta_c` of the DSM, deg.
    pub delta_c_dsm_deg: Vec<f64>,
}

impl Comparison {
    /// The comparison of a CSM and a DSM run recorded at the same instants.
    pub fn of(csm: &Run, dsm: &Run) -> Self {
        let deg = 180.0 / std::f64::consts::PI;
        Self {
            t: channel(dsm, Channel::T, 1.0),
            theta_e_csm_deg: channel(csm, Channel::ThetaE, deg),
            theta_e_dsm_deg: channel(dsm, Channel::ThetaE, deg),
            delta_c_csm_deg: channel(csm, Channel::DeltaC, deg),
            delta_c_dsm_deg: channel(dsm, Channel::DeltaC, deg),
        }
    }

    /// `|theta_e|` of the CSM, deg (the log panel).
    pub fn abs_theta_e_csm_deg(&self) -> Vec<f64> {
        self.theta_e_csm_deg.iter().map(|v| v.abs()).collect()
    }

    /// `|theta_e|` of the DSM, deg.
    pub fn abs_theta_e_dsm_deg(&self) -> Vec<f64> {
        self.theta_e_dsm_deg.iter().map(|v| v.abs()).collect()
    }
}

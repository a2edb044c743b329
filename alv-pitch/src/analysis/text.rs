//! The analysis as text: the margins table as CSV ([`csv`], the columns of
//! `analyze --out`) and a frozen loop as JSON ([`loop_json`]).

use vsc_core::frozen::rows;

use super::{state_names, Frozen};
use crate::study::Autopilot;

/// The columns of the margins CSV (see docs/analysis.md for their meaning),
/// before the pole columns `pole<k>_re_rad_s`, `pole<k>_im_rad_s`.
pub const CSV_COLUMNS: [&str; 25] = [
    "t_s",
    "law",
    "gm_low_db",
    "w_gm_low_rad_s",
    "gm_high_db",
    "w_gm_high_rad_s",
    "pm_deg",
    "w_pm_rad_s",
    "delay_margin_ms",
    "w_delay_margin_rad_s",
    "gain_crossovers",
    "phase_crossovers",
    "ol_unstable_poles",
    "nyquist_ccw",
    "cl_unstable_poles",
    "stable",
    "min_damping",
    "wn_min_damping_rad_s",
    "slowest_pole_rad_s",
    "fastest_pole_rad_s",
    "plant_rate_1_s",
    "gain_rate_1_s",
    "slowness",
    "design_held",
    "eig_cond",
];

/// A number for the CSV: shortest round-trip form, `inf` and `NaN` as
/// Python's `float` reads them.
fn num(v: f64) -> String {
    crate::output::number(v)
}

/// The margins and poles of `rows` (all of the law `law`) as CSV with a
/// header: the same columns whatever the rows, none included (a pole's two
/// columns for each state of the law's loop, [`state_names`]).
pub fn csv(law: Autopilot, rows: &[Frozen]) -> String {
    let mut out = csv_header(law);
    for f in rows {
        out.push_str(&csv_row(f));
    }
    out
}

/// The header line of [`csv`] for `law`, with its line end.
pub fn csv_header(law: Autopilot) -> String {
    let n = state_names(law).len();
    let mut head: Vec<String> = CSV_COLUMNS.iter().map(|s| s.to_string()).collect();
    for k in 1..=n {
        head.push(format!("pole{k}_re_rad_s"));
        head.push(format!("pole{k}_im_rad_s"));
    }
    let mut out = head.join(",");
    out.push('\n');
    out
}

/// One row of [`csv`], with its line end.
pub fn csv_row(f: &Frozen) -> String {
    let m = &f.margins;
    let sum = m.summary();
    let (zeta, wz) = f.least_damped().map_or((f64::NAN, f64::NAN), |p| (p.zeta, p.wn));
    let slowest = f.poles.first().map_or(f64::NAN, |p| p.wn);
    let fastest = f.poles.last().map_or(f64::NAN, |p| p.wn);
    let mut fields = vec![
        num(f.t),
        f.law.name().to_string(),
        num(sum.gm_low_db),
        num(sum.w_gm_low),
        num(sum.gm_high_db),
        num(sum.w_gm_high),
        num(sum.pm_deg),
        num(sum.w_pm),
        num(sum.delay_margin * 1e3),
        num(sum.w_delay_margin),
        m.gain_crossovers.len().to_string(),
        m.phase_crossovers.len().to_string(),
        m.open_loop_unstable.to_string(),
        m.nyquist_ccw.to_string(),
        m.closed_loop_unstable.to_string(),
        u8::from(m.is_stable()).to_string(),
        num(zeta),
        num(wz),
        num(slowest),
        num(fastest),
        num(f.plant_rate),
        num(f.gain_rate),
        num(f.slowness()),
        u8::from(f.design_held).to_string(),
        num(f.eig_cond),
    ];
    for p in &f.poles {
        fields.push(num(p.s.re));
        fields.push(num(p.s.im));
    }
    let mut out = fields.join(",");
    out.push('\n');
    out
}

/// The keys of [`loop_json`]'s object, in its order.
pub const LOOP_JSON_KEYS: [&str; 10] = [
    "t",
    "law",
    "convention",
    "states",
    "a",
    "b",
    "c",
    "d",
    "margins",
    "closed_loop_poles",
];

/// The loop broken at the servo command at one instant, as JSON: `t`,
/// `law`, the state names, `a`, `b`, `c`, `d` row-major (`b` a column,
/// `c` a row), the convention, and this tool's margins and poles to compare.
/// A number that is not finite is a string (`"inf"`, `"-inf"`, `"nan"`:
/// [`crate::output::json_number`]); the worst margins follow the CSV's
/// conventions ([`vsc_core::margins::Margins::summary`]).
pub fn loop_json(f: &Frozen) -> serde_json::Value {
    let l = f
        .frozen
        .loop_at_input(0)
        .expect("the pitch loop has one command channel");
    let n = crate::output::json_number;
    let matrix = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<serde_json::Value>> {
        rows(m)
            .into_iter()
            .map(|r| r.into_iter().map(n).collect())
            .collect()
    };
    let b: Vec<Vec<serde_json::Value>> = l.b.iter().map(|v| vec![n(*v)]).collect();
    let c: Vec<Vec<serde_json::Value>> = vec![l.c.iter().map(|v| n(*v)).collect()];
    let m = &f.margins;
    // The worst margins with the CSV's conventions: no gain-reduction margin
    // is -inf dB, no gain-increase margin +inf dB, no phase or delay margin
    // NaN.
    let sum = m.summary();
    serde_json::json!({
        "t": n(f.t),
        "law": f.law.name(),
        "convention": "L(s) = c (sI - a)^-1 b + d, broken at the servo command delta_c; the closed loop is 1/(1 + L) (negative feedback), as python-control's stability_margins and MATLAB's margin take it",
        "states": state_names(f.law),
        "a": matrix(&l.a),
        "b": b,
        "c": c,
        "d": [[n(l.d)]],
        "margins": {
            "gain_crossovers": m.gain_crossovers.iter().map(|g| serde_json::json!({"w_rad_s": n(g.w), "pm_deg": n(g.phase_margin_deg)})).collect::<Vec<_>>(),
            "phase_crossovers": m.phase_crossovers.iter().map(|p| serde_json::json!({"w_rad_s": n(p.w), "gm": n(p.gain_margin), "gm_db": n(p.gain_margin_db())})).collect::<Vec<_>>(),
            "gm_low_db": n(sum.gm_low_db),
            "gm_high_db": n(sum.gm_high_db),
            "pm_deg": n(sum.pm_deg),
            "delay_margin_s": n(sum.delay_margin),
            "open_loop_unstable_poles": m.open_loop_unstable,
            "nyquist_ccw": m.nyquist_ccw,
            "closed_loop_unstable_poles": m.closed_loop_unstable,
        },
        "closed_loop_poles": f.poles.iter().map(|p| [n(p.s.re), n(p.s.im)]).collect::<Vec<_>>(),
    })
}

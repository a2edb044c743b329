//! Axis ranges and tick labels: one precision per axis, never `-0`.

pub(super) fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 * hi.abs().max(lo.abs())).max(1e-12);
    (lo - pad, hi + pad)
}

/// The range of an axis over `v`: linear with 8 % padding (and `top` more
/// headroom above, for the legend), or logarithmic over the positive values.
pub(super) fn axis(v: impl Iterator<Item = f64>, log: bool, top: f64) -> (f64, f64) {
    if log {
        let (lo, hi) = v
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if lo.is_finite() {
            (lo / 1.5, hi * 1.5 * (1.0 + 10.0 * top))
        } else {
            (0.1, 10.0)
        }
    } else {
        let (lo, hi) = range(v.filter(|v| v.is_finite()));
        (lo, hi + top * (hi - lo))
    }
}

/// Decimals for the tick labels of a linear axis: the fewest that write
/// every tick exactly (to a millionth of their spacing), so that an axis
/// has one precision and integer steps have none.
pub(super) fn decimals(ticks: &[f64]) -> usize {
    let step = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    if !(step.is_finite() && step > 0.0) {
        return 1;
    }
    (0..=12)
        .find(|&d| {
            let k = 10f64.powi(d as i32);
            ticks
                .iter()
                .all(|v| ((v * k).round() / k - v).abs() <= 1e-6 * step)
        })
        .unwrap_or(12)
}

/// A tick label: fixed decimals (linear axes) or the shortest form (log
/// axes), never `-0`.
pub(super) fn tick(v: f64, decimals: Option<usize>) -> String {
    let text = match decimals {
        Some(d) => format!("{v:.d$}"),
        None if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) => format!("{v:.0e}"),
        None => {
            let t = format!("{v:.6}");
            let t = t.trim_end_matches('0');
            t.trim_end_matches('.').to_string()
        }
    };
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".to_string()
    } else {
        text
    }
}

/// The runs of finite points of one curve (a value that is not finite, or
/// not positive on a log axis, breaks the curve).
pub(super) fn runs(x: &[f64], y: &[f64], log_x: bool, log: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() && (!log || b > 0.0) && (!log_x || a > 0.0) {
            out.last_mut().expect("one run at least").push((a, b));
        } else if !out.last().expect("one run at least").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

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

/// The labels of one axis, in one format for all its ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ticks {
    /// A linear axis: every tick with these decimals.
    Linear(usize),
    /// A logarithmic axis: which ticks are labelled, and whether in
    /// scientific notation (`1e-4`) or plain (`0.001`), the same for all.
    Log {
        /// Label only the ticks whose mantissa is one of these (1; or 1, 2
        /// and 5 on an axis of at most three decades); the others keep their
        /// grid line and no label, so that labels cannot run together.
        mantissas: &'static [f64],
        /// Every label in scientific notation.
        scientific: bool,
    },
}

/// The mantissa of a positive `v` (`v / 10^floor(log10 v)`, in `[1, 10)`).
fn mantissa(v: f64) -> f64 {
    let m = v / 10f64.powf(v.log10().floor());
    // 9.9999999 is 10, that is 1 of the next decade.
    if m > 9.999_999 {
        1.0
    } else {
        m
    }
}

/// The mantissas of a log axis that labels every tick.
const EVERY: &[f64] = &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];

/// Whether a log axis labelling `mantissas` labels the tick `v > 0`.
fn shown(mantissas: &[f64], v: f64) -> bool {
    std::ptr::eq(mantissas, EVERY) || mantissas.iter().any(|m| (mantissa(v) - m).abs() < 1e-6)
}

impl Ticks {
    /// The labels of a linear axis with these ticks.
    pub fn linear(ticks: &[f64]) -> Self {
        Ticks::Linear(decimals(ticks))
    }

    /// The labels of a logarithmic axis with these ticks (plotters' key
    /// points of the axis, which span it).
    pub fn log(ticks: &[f64]) -> Self {
        let pos: Vec<f64> = ticks
            .iter()
            .copied()
            .filter(|v| *v > 0.0 && v.is_finite())
            .collect();
        let (lo, hi) = pos.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        let decades = if lo < hi { (hi / lo).log10() } else { 0.0 };
        let mut mantissas: &'static [f64] = if decades <= 3.0 { &[1.0, 2.0, 5.0] } else { &[1.0] };
        // Fewer than two labels that way: label every tick.
        if pos.iter().filter(|&&v| shown(mantissas, v)).count() < 2 {
            mantissas = EVERY;
        }
        let scientific = pos
            .iter()
            .filter(|&&v| shown(mantissas, v))
            .any(|v| *v >= 1e5 || *v < 1e-3);
        Ticks::Log {
            mantissas,
            scientific,
        }
    }

    /// The label of tick `v`: never a negative zero (`-0.0` is `0.0`), and
    /// empty for a tick a log axis leaves unlabelled.
    pub fn label(&self, v: f64) -> String {
        let text = match *self {
            Ticks::Linear(d) => format!("{v:.d$}"),
            Ticks::Log {
                mantissas,
                scientific,
            } => {
                let m = mantissa(v);
                if !(v > 0.0) || !shown(mantissas, v) {
                    return String::new();
                }
                if scientific {
                    if (m - 1.0).abs() < 1e-6 {
                        format!("1e{}", v.log10().round() as i32)
                    } else {
                        format!("{}e{}", (m * 10.0).round() / 10.0, v.log10().floor() as i32)
                    }
                } else {
                    let t = format!("{v:.6}");
                    let t = t.trim_end_matches('0');
                    t.trim_end_matches('.').to_string()
                }
            }
        };
        // A negative zero loses its sign, and keeps the axis's decimals.
        match text.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => text,
        }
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

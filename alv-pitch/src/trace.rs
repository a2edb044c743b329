//! The trace of a flight: its columns.

use crate::study::Law;

/// The column of `theta_e` in a trace row (see [`trace_columns`]).
pub(crate) const THETA_E: usize = 10;

/// The names of the trace columns of a law.
pub fn trace_columns(law: Law) -> Vec<&'static str> {
    let mut v = vec![
        "t", "theta_c", "theta", "q_c", "q", "q_m", "vz", "alpha", "delta", "delta_c", "theta_e", "q_e",
        "sigma", "f11", "f12",
    ];
    if law == Law::Dsm {
        v.extend(["a1", "a2", "a3", "b2", "p"]);
    }
    v
}

//! Outputs: CSV tables, JSON, atomic writes.
//!
//! Floats are printed in Rust's shortest round-trip form (`{:?}`). Files are
//! written to a temporary sibling and renamed into place, so a failed or
//! interrupted write never leaves a truncated file where a good one was.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use vsc_core::sim::Recorder;
use vsc_plants::launch::Nominal;

/// The header of `alv-pitch coefficients`.
pub const COEFFICIENT_COLUMNS: [&str; 16] = [
    "t", "V", "h", "mach", "qbar", "theta_c", "q_c", "qdot_c", "Zv", "Zq", "Ztheta", "Zdelta", "Mvz", "Mq",
    "Mdelta", "c",
];

/// Appends one CSV row of floats.
pub fn push_row(out: &mut String, row: &[f64]) {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{v:?}");
    }
    out.push('\n');
}

/// A recorder as CSV text.
pub fn recorder_csv(r: &Recorder) -> String {
    let mut s = r.names().join(",");
    s.push('\n');
    for row in r.rows() {
        push_row(&mut s, row);
    }
    s
}

/// The coefficient schedule sampled every `dt` seconds (on the nominal grid
/// points nearest to multiples of `dt`), as CSV.
pub fn coefficients_csv(nominal: &Nominal, dt: f64) -> String {
    let mut s = COEFFICIENT_COLUMNS.join(",");
    s.push('\n');
    let stride = ((dt / nominal.dt()).round() as usize).max(1);
    for p in nominal.points().iter().step_by(stride) {
        let c = p.coeffs;
        push_row(
            &mut s,
            &[
                p.t, p.v, p.h, p.mach, p.qbar, p.theta_c, p.q_c, p.qdot_c, c.zv, c.zq, c.ztheta, c.zdelta,
                c.mvz, c.mq, c.mdelta, c.c,
            ],
        );
    }
    s
}

/// Writes `contents` to `path` atomically (temporary file in the same
/// directory, then rename).
///
/// # Errors
/// The I/O error, with the path in its message.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("output directory {} does not exist", dir.display()),
        ));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

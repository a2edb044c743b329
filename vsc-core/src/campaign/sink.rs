//! A streaming CSV sink of a campaign's records ([`CsvSink`]).

use std::io::Write;

use crate::sim::ClosedLoop;

use super::{Measure, RunRecord};

/// Writes a campaign's records as CSV as they come: a header
/// `run,lost_at,<measures>`, then one row a run (`lost_at` empty for a run
/// that flew the whole span, a value empty for an instant not reached;
/// numbers in Rust's shortest round-trip form, so that equal bytes mean
/// equal numbers).
#[derive(Debug)]
pub struct CsvSink<W: Write> {
    out: W,
    header: Option<String>,
    line: String,
}

impl<W: Write> CsvSink<W> {
    /// A sink writing to `out`, its header the columns of `measures`
    /// (written with the first row, or by [`CsvSink::finish`]).
    pub fn new<L: ClosedLoop>(out: W, measures: &impl Measure<L>) -> Self {
        Self::with_columns(out, &measures.columns())
    }

    /// A sink writing to `out` with the columns `names`.
    pub fn with_columns(out: W, names: &[&str]) -> Self {
        let mut header = String::from("run,lost_at");
        for n in names {
            header.push(',');
            header.push_str(n);
        }
        header.push('\n');
        CsvSink {
            out,
            header: Some(header),
            line: String::new(),
        }
    }

    fn flush_header(&mut self) -> std::io::Result<()> {
        if let Some(h) = self.header.take() {
            self.out.write_all(h.as_bytes())?;
        }
        Ok(())
    }

    /// Writes one run's row.
    ///
    /// # Errors
    /// What the writer returns.
    pub fn write(&mut self, r: &RunRecord) -> std::io::Result<()> {
        use core::fmt::Write as _;
        self.flush_header()?;
        self.line.clear();
        let _ = write!(self.line, "{},", r.run);
        if let Some(t) = r.lost_at {
            let _ = write!(self.line, "{t:?}");
        }
        for v in &r.values {
            self.line.push(',');
            if let Some(v) = v {
                let _ = write!(self.line, "{v:?}");
            }
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    /// Writes the header if no row did, flushes, and hands the writer back.
    ///
    /// # Errors
    /// What the writer returns.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.flush_header()?;
        self.out.flush()?;
        Ok(self.out)
    }
}

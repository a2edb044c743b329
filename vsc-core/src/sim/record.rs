//! Recording a flight: [`record`], the [`Recorder`] of rows and its
//! [`SnapshotText`] for snapshot tests.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use crate::scalar::Real;
use crate::state::StateVector;

use super::drive::{simulate, ClosedLoop, Flow, Outcome, Span, Step};
use super::integrate::Integrator;

/// [`simulate`] keeping every `every`-th step (and the last) in a
/// [`Recorder`] with channels `t`, `x0 .. x{n-1}`, `u0 .. u{m-1}` (as
/// `f64`; for a scalar of several lanes, one channel a lane: `x0@0`,
/// `x0@1`, ...). `every = 0` is taken as 1. Rename the channels with
/// [`Recorder::renamed`]; record more with [`record_with`].
pub fn record<L, I>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    every: usize,
) -> (Outcome<L::State>, Recorder)
where
    L: ClosedLoop + ?Sized,
    L::Control: StateVector,
    I: Integrator,
{
    record_with(sys, integrator, x0, span, every, Vec::<String>::new(), |_, _| {})
}

/// [`record`] with channels of your own after `t`, the states and the
/// inputs: `extra` names them, and `probe` appends their values to the row
/// of each kept step. The step's `system` is the loop after its control at
/// that step, so a controller's parts are the step's own: record `sigma`,
/// `u_eq` and `u_disc` of a loop whose controller
/// [`ReportsParts`](crate::controller::ReportsParts) with
///
/// ```ignore
/// record_with(&mut sys, &Rk4, x0, &span, 10, ControlParts::<1>::channels(), |st, row| {
///     ControlParts::append(st.system.last_parts().as_ref(), row)
/// })
/// ```
///
/// # Panics
/// If `probe` appends other than one value per name of `extra` (a
/// programming error, as [`Recorder::push`]).
pub fn record_with<L, I, S, F>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    every: usize,
    extra: impl IntoIterator<Item = S>,
    mut probe: F,
) -> (Outcome<L::State>, Recorder)
where
    L: ClosedLoop + ?Sized,
    L::Control: StateVector,
    I: Integrator,
    S: Into<String>,
    F: FnMut(&Step<'_, L>, &mut Vec<f64>),
{
    let every = every.max(1);
    let (n, m) = (L::State::DIM, L::Control::DIM);
    let lanes = <<L::State as StateVector>::Scalar as Real>::LANES;
    let u_lanes = <<L::Control as StateVector>::Scalar as Real>::LANES;
    let names: Vec<String> = core::iter::once(String::from("t"))
        .chain((0..n).flat_map(move |i| (0..lanes).map(move |l| lane_channel("x", i, l, lanes))))
        .chain((0..m).flat_map(move |i| (0..u_lanes).map(move |l| lane_channel("u", i, l, u_lanes))))
        .chain(extra.into_iter().map(Into::into))
        .collect();
    let width = names.len();
    let mut rec = Recorder::new(names, span.steps / every + 2);
    let mut row = Vec::with_capacity(width);
    let last = span.steps;
    let out = simulate(sys, integrator, x0, span, |st| {
        if st.k % every == 0 || st.k == last {
            row.clear();
            row.push(st.t);
            for v in st.x.as_slice() {
                row.extend((0..lanes).map(|l| v.lane(l)));
            }
            for v in st.u.as_slice() {
                row.extend((0..u_lanes).map(|l| v.lane(l)));
            }
            probe(st, &mut row);
            rec.push(&row);
        }
        Flow::Continue
    });
    (out, rec)
}

/// The name of entry `i` of a recorded vector, lane `l` of `lanes`:
/// `{prefix}{i}` for one lane, `{prefix}{i}@{l}` for several.
pub(crate) fn lane_channel(prefix: &str, i: usize, l: usize, lanes: usize) -> String {
    if lanes == 1 {
        format!("{prefix}{i}")
    } else {
        format!("{prefix}{i}@{l}")
    }
}

/// A table of named channels sampled at common instants, stored row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recorder {
    names: Vec<String>,
    data: Vec<f64>,
}

impl Recorder {
    /// An empty recorder with the given channel names and room for
    /// `capacity` rows.
    pub fn new<S: Into<String>>(names: impl IntoIterator<Item = S>, capacity: usize) -> Self {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        let data = Vec::with_capacity(capacity * names.len());
        Self { names, data }
    }

    /// Channel names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Appends one row.
    ///
    /// # Panics
    /// If the row does not have one value per channel (a programming error).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.names.len(),
            "row length must equal the number of channels"
        );
        self.data.extend_from_slice(row);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.names.len();
        &self.data[i * w..(i + 1) * w]
    }

    /// Index of a channel by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A channel's values by name.
    pub fn channel(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.index(name)?;
        Some((0..self.len()).map(|i| self.row(i)[j]).collect())
    }

    /// Iterates over rows.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.names.len().max(1))
    }

    /// Keeps the channels for which `keep(index, name)` holds, in order,
    /// and drops the others from every row (the idle states of a block
    /// chosen at run time, say: the `Option` blocks of
    /// [`blocks`](crate::blocks)).
    pub fn retain_channels(&mut self, mut keep: impl FnMut(usize, &str) -> bool) {
        let w = self.names.len();
        let kept: Vec<bool> = self.names.iter().enumerate().map(|(j, n)| keep(j, n)).collect();
        if kept.iter().all(|&k| k) {
            return;
        }
        let mut i = 0;
        self.data.retain(|_| {
            let k = kept[i % w];
            i += 1;
            k
        });
        let mut j = 0;
        self.names.retain(|_| {
            let k = kept[j];
            j += 1;
            k
        });
    }

    /// The same recording with its channels renamed, in order: your own
    /// names (`["t_s", "x1_m", "x2_m_s", "u_N"]`) for [`record`]'s `t, x0,
    /// .., u0`, with their units as you like them.
    ///
    /// # Errors
    /// [`ChannelCount`] when `names` does not give one name a channel.
    pub fn renamed<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<Self, ChannelCount> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.len() != self.names.len() {
            return Err(ChannelCount {
                given: names.len(),
                channels: self.names.len(),
            });
        }
        self.names = names;
        Ok(self)
    }

    /// The recording as CSV: a header of the channel names, then one line a
    /// row, each value in Rust's shortest round-trip form (`{:?}`; a negative
    /// zero as `0.0`, `inf` and `NaN` as Python's `float` reads them), so that
    /// `numpy.loadtxt(.., delimiter=",", skiprows=1)` or `pandas.read_csv`
    /// reads it back exactly.
    pub fn to_csv(&self) -> String {
        use core::fmt::Write;
        let header = self.names.join(",");
        // About 20 characters a value: one allocation for most recordings,
        // none per value.
        let rows = self.data.len() / self.names.len().max(1);
        let mut out = String::with_capacity(header.len() + 1 + rows * (20 * self.names.len() + 1));
        out.push_str(&header);
        out.push('\n');
        for row in self.rows() {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                // Writing to a String cannot fail.
                let _ = write!(out, "{:?}", v + 0.0);
            }
            out.push('\n');
        }
        out
    }
}

/// [`Recorder::renamed`] was given a number of names other than its
/// channels'.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{given} names for {channels} channels")]
pub struct ChannelCount {
    /// Names given.
    pub given: usize,
    /// Channels of the recording.
    pub channels: usize,
}

/// A stable text form of a [`Recorder`] for snapshot regression tests
/// (insta, say): chosen columns, every `every`-th row, each value with
/// `digits` significant digits in scientific notation, and values below
/// `floor` in magnitude as `0`, so that a one-ulp change of a libm cannot
/// move the text but a change of behaviour does.
///
/// ```
/// use vsc_core::sim::{Recorder, SnapshotText};
///
/// let mut r = Recorder::new(["t", "x", "u"], 3);
/// r.push(&[0.0, 1.0, 0.25]);
/// r.push(&[0.5, 0.606530659712633, -3e-12]);
/// r.push(&[1.0, 0.36787944117144233, 0.1]);
/// let text = SnapshotText { digits: 4, floor: 1e-9, every: 1, columns: &["t", "x", "u"] }
///     .render(&r)
///     .unwrap();
/// assert_eq!(text, "t x u\n0 1.000e0 2.500e-1\n5.000e-1 6.065e-1 0\n1.000e0 3.679e-1 1.000e-1\n");
/// ```
///
/// In a test of your own plant (with `insta` as a dev-dependency):
///
/// ```ignore
/// let (_, trace) = vsc_core::sim::record(&mut sys, &Rk4, x0, &span, 100);
/// let text = SnapshotText { digits: 5, floor: 1e-9, every: 10, columns: &["t", "x0", "x1", "u0"] };
/// insta::assert_snapshot!(text.render(&trace).unwrap());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnapshotText<'a> {
    /// Significant digits of each value (at least 1).
    pub digits: usize,
    /// Values of smaller magnitude print as `0` (in the channel's unit).
    pub floor: f64,
    /// Every `every`-th row, from the first (0 or 1: every row).
    pub every: usize,
    /// The columns, by channel name, in order.
    pub columns: &'a [&'a str],
}

/// [`SnapshotText::render`] was asked for a column the recording does not
/// have (the name as given).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no channel {name:?} in the trace")]
pub struct MissingChannel<'a> {
    /// The column asked for.
    pub name: &'a str,
}

impl<'a> SnapshotText<'a> {
    /// One value: `0` below the floor, else `digits` significant digits.
    pub fn value(&self, v: f64) -> String {
        if v.abs() < self.floor {
            alloc::string::String::from("0")
        } else {
            alloc::format!("{:.*e}", self.digits.max(1) - 1, v)
        }
    }

    /// The text: a header of the column names, then one line a row, values
    /// separated by single spaces, each line ending in a newline.
    ///
    /// # Errors
    /// [`MissingChannel`] naming a column the recorder does not have.
    pub fn render(&self, r: &Recorder) -> Result<String, MissingChannel<'a>> {
        let idx = self
            .columns
            .iter()
            .map(|&name| r.index(name).ok_or(MissingChannel { name }))
            .collect::<Result<Vec<usize>, _>>()?;
        let mut out = self.columns.join(" ");
        out.push('\n');
        for row in r.rows().step_by(self.every.max(1)) {
            let line: Vec<String> = idx.iter().map(|&j| self.value(row[j])).collect();
            out.push_str(&line.join(" "));
            out.push('\n');
        }
        Ok(out)
    }
}

//! Uniform time series with O(1) lookup, for coefficient schedules in the
//! per-step path.
//!
//! A [`UniformSeries`] holds samples of any [`Lerp`] value at `t0 + k dt`;
//! it is linear between samples and **clamped** outside (the end values are
//! held). Lookups are O(1) and allocate nothing.

use alloc::vec::Vec;

/// Values that can be blended linearly.
pub trait Lerp: Copy {
    /// The increment `other - self`.
    fn delta(&self, other: &Self) -> Self;
    /// `self + f d`.
    fn step(&self, d: &Self, f: f64) -> Self;
    /// `self + f (other - self)`.
    #[inline(always)]
    fn lerp(&self, other: &Self, f: f64) -> Self {
        self.step(&self.delta(other), f)
    }
}

impl Lerp for f64 {
    #[inline(always)]
    fn delta(&self, other: &Self) -> Self {
        other - self
    }
    #[inline(always)]
    fn step(&self, d: &Self, f: f64) -> Self {
        self + f * d
    }
}

/// Why a series could not be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("a uniform series needs 2 to 2^32 samples and a finite start and step dt > 0 (got {samples} samples, t0 = {t0:?}, dt = {dt:?})")]
pub struct SeriesError {
    /// Number of samples given.
    pub samples: usize,
    /// Start given.
    pub t0: f64,
    /// Step given.
    pub dt: f64,
}

/// Samples of a value of type `T` at `t0 + k dt`, interpolated linearly.
///
/// Each interval keeps its start and its increment, so an evaluation is one
/// multiply-add per component (`a + f (b - a)`, the increment computed once).
#[derive(Clone, Debug, PartialEq)]
pub struct UniformSeries<T> {
    t0: f64,
    dt: f64,
    inv_dt: f64,
    /// `len - 1` as a float and `len - 2` as an index: the clamps of `locate`.
    u_max: f64,
    i_max: u32,
    samples: Vec<T>,
    /// `(a_i, a_{i+1} - a_i)` of each interval.
    intervals: Vec<(T, T)>,
}

impl<T: Lerp> UniformSeries<T> {
    /// A series starting at `t0` with step `dt`.
    ///
    /// # Errors
    /// [`SeriesError`] with fewer than two samples or a start or step that is
    /// not finite (the step must also be positive).
    pub fn new(t0: f64, dt: f64, samples: Vec<T>) -> Result<Self, SeriesError> {
        if samples.len() < 2
            || samples.len() > u32::MAX as usize
            || !(dt.is_finite() && dt > 0.0)
            || !t0.is_finite()
        {
            return Err(SeriesError {
                samples: samples.len(),
                t0,
                dt,
            });
        }
        let intervals = samples.windows(2).map(|w| (w[0], w[0].delta(&w[1]))).collect();
        Ok(Self {
            t0,
            dt,
            inv_dt: 1.0 / dt,
            u_max: (samples.len() - 1) as f64,
            i_max: (samples.len() - 2) as u32,
            samples,
            intervals,
        })
    }

    /// The first sample time.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// The grid step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The samples.
    pub fn samples(&self) -> &[T] {
        &self.samples
    }

    /// The last sample time.
    pub fn t_end(&self) -> f64 {
        self.t0 + self.dt * (self.samples.len() - 1) as f64
    }

    /// Index `i` and fraction `f` of `t` in the grid, clamped to the range:
    /// `t` lies `f` of the way from sample `i` to sample `i + 1`, `f` in
    /// `[0, 1]` and `i + 1 < len`. A NaN `t` gives the first sample.
    #[inline(always)]
    pub fn locate(&self, t: f64) -> (usize, f64) {
        // Clamp in floating point first, so the conversion is a plain
        // truncation of a number in [0, len - 1] (NaN goes to 0).
        let u = (t - self.t0) * self.inv_dt;
        let u = if u > 0.0 { u } else { 0.0 };
        let u = if u < self.u_max { u } else { self.u_max };
        let i = (u as u32).min(self.i_max);
        (i as usize, u - i as f64)
    }

    /// The samples at the ends of interval `i` (`i` as from [`Self::locate`],
    /// which keeps `i + 1` in range).
    #[inline(always)]
    pub fn pair(&self, i: usize) -> (&T, &T) {
        (&self.samples[i], &self.samples[i + 1])
    }

    /// The start value and increment of interval `i` (as from
    /// [`Self::locate`]).
    #[inline(always)]
    pub fn interval(&self, i: usize) -> &(T, T) {
        &self.intervals[i]
    }

    /// Value at `t`: linear between samples, the end values outside.
    #[inline(always)]
    pub fn eval(&self, t: f64) -> T {
        let (i, f) = self.locate(t);
        let (a, d) = self.interval(i);
        a.step(d, f)
    }
}

//! Fixed-step integrators and the zero-order-hold control loop.
//!
//! The integrators advance a whole closed loop, plant, actuator, sensor and
//! compensator states together, as one `SVector<f64, N>` on the stack: a
//! step allocates nothing. The control is computed once per step from the
//! state at its start and held over the step (zero-order hold), as a
//! sampled autopilot does.

use alloc::string::String;
use alloc::vec::Vec;
use nalgebra::SVector;

/// A time-varying vector field `x' = f(t, x)`.
pub trait Dynamics<const N: usize> {
    /// The derivative at `(t, x)`.
    fn derivative(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N>;
}

impl<F, const N: usize> Dynamics<N> for F
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    #[inline]
    fn derivative(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self(t, x)
    }
}

/// A one-step method.
pub trait Integrator {
    /// Order of accuracy (global error `O(h^ORDER)`).
    const ORDER: usize;
    /// Advances `x` from `t` to `t + h`.
    fn step<const N: usize, D: Dynamics<N> + ?Sized>(
        &self,
        f: &D,
        t: f64,
        x: &SVector<f64, N>,
        h: f64,
    ) -> SVector<f64, N>;
}

/// Explicit Euler, first order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Euler;

impl Integrator for Euler {
    const ORDER: usize = 1;
    #[inline]
    fn step<const N: usize, D: Dynamics<N> + ?Sized>(
        &self,
        f: &D,
        t: f64,
        x: &SVector<f64, N>,
        h: f64,
    ) -> SVector<f64, N> {
        x + f.derivative(t, x) * h
    }
}

/// Classic fourth-order Runge-Kutta.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rk4;

impl Integrator for Rk4 {
    const ORDER: usize = 4;
    #[inline]
    fn step<const N: usize, D: Dynamics<N> + ?Sized>(
        &self,
        f: &D,
        t: f64,
        x: &SVector<f64, N>,
        h: f64,
    ) -> SVector<f64, N> {
        let h2 = 0.5 * h;
        let k1 = f.derivative(t, x);
        let k2 = f.derivative(t + h2, &(x + k1 * h2));
        let k3 = f.derivative(t + h2, &(x + k2 * h2));
        let k4 = f.derivative(t + h, &(x + k3 * h));
        x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    }
}

/// A closed loop sampled with a zero-order hold: the control is computed
/// at the start of each step and held while the state is integrated.
pub trait ClosedLoop<const N: usize> {
    /// What the controller hands to the plant (held over a step).
    type Control: Copy;
    /// Computes the control at the start of a step (may update controller
    /// memory such as on-line designs or reaching-law states).
    fn control(&mut self, t: f64, x: &SVector<f64, N>, h: f64) -> Self::Control;
    /// The closed-loop derivative with the held control `u`.
    fn derivative(&self, t: f64, x: &SVector<f64, N>, u: &Self::Control) -> SVector<f64, N>;
}

/// One zero-order-hold step: the control at `t`, then the integrator over
/// `[t, t + h]`. Returns the new state and the control that was held.
#[inline]
pub fn zoh_step<const N: usize, L: ClosedLoop<N>, I: Integrator>(
    sys: &mut L,
    integ: &I,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> (SVector<f64, N>, L::Control) {
    let u = sys.control(t, x, h);
    let f = |tt: f64, xx: &SVector<f64, N>| sys.derivative(tt, xx, &u);
    (integ.step(&f, t, x, h), u)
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
}

//! Terminal sliding manifolds: convergence in finite time on the manifold,
//! for a second-order regular form `x1' = a12 x2` (+ `a11 x1`), `x2' = ... + b2 u`
//! with `N1 = M = 1` (a double integrator, a position and its rate).
//!
//! - [`TerminalManifold`] (Man, Paplinski and Wu, "A robust MIMO terminal
//!   sliding mode control scheme for rigid robotic manipulators", IEEE TAC
//!   39(12), 1994, eq. 5): `sigma = x2 + beta |x1|^gamma sign(x1)`,
//!   `0 < gamma = q/p < 1`. On `sigma = 0` of a double integrator,
//!   `x1' = -beta |x1|^gamma sign(x1)` reaches 0 at
//!   `t_s = |x1(0)|^(1 - gamma) / (beta (1 - gamma))`.
//! - [`FastTerminalManifold`] (Yu and Man, "Fast terminal sliding-mode
//!   control design for nonlinear dynamical systems", IEEE TCAS-I 49(2),
//!   2002, eq. 3): `sigma = x2 + alpha x1 + beta |x1|^gamma sign(x1)`; on
//!   `sigma = 0`, `t_s = ln((alpha |x1(0)|^(1 - gamma) + beta) / beta) / (alpha (1 - gamma))`,
//!   faster than either term alone far from and near the origin.
//!
//! Symbols: `x1` the position (any unit `U`), `x2` its rate (`U/s`),
//! `beta` (`U^(1-gamma)/s`), `alpha` (`1/s`), `gamma` dimensionless.
//!
//! - [`NonsingularTerminalManifold`] (Feng, Yu and Man, "Non-singular
//!   terminal sliding mode control of rigid manipulators", Automatica
//!   38(12), 2002, eq. 4): `sigma = x1 + (1 / beta) |x2|^gamma sign(x2)`,
//!   `1 < gamma = p/q < 2`. On `sigma = 0` of a double integrator,
//!   `x1' = -(beta |x1|)^(1/gamma) sign(x1)` reaches 0 at
//!   `t_s = |x1(0)|^(1 - 1/gamma) / (beta^(1/gamma) (1 - 1/gamma))` (their
//!   eq. 9).
//!
//! Symbols: `x1` the position (any unit `U`), `x2` its rate (`U/s`),
//! `beta` (`U^(1-gamma)/s` in the terminal forms, `U^(gamma-1)/s^gamma`
//! in the nonsingular one), `alpha` (`1/s`), `gamma` dimensionless.
//!
//! **The singularity.** The terminal drift (`sigma'` at `u = 0`) holds
//! `beta gamma |x1|^(gamma - 1) x1'`, unbounded as `x1 -> 0` with
//! `x2 != 0`: the plain terminal law demands an unbounded command when the
//! state crosses `x1 = 0` off the manifold. The drift is evaluated with
//! `|x1|` floored at [`TerminalManifold::floor`] so that it stays finite;
//! `vsc-laws/tests/suite/terminal.rs` shows the command growing without that bound
//! as the floor falls.
//!
//! **The nonsingular form** moves the power onto `x2`: `sigma' = k (d + b2 u)`
//! with `k = (gamma / beta) |x2|^(gamma - 1) >= 0` and
//! `d = (beta / gamma) |x2|^(1 - gamma) x1' + x2'(u = 0)`. With
//! `x1' = a12 x2` the first term is `(beta / gamma) a12 |x2|^(2 - gamma) sign(x2)`,
//! bounded since `gamma < 2`: the control of Feng, Yu and Man,
//! `u = -b2^-1 (d + rho sign(sigma))`, is what the framework's controller
//! computes from this drift, and it stays bounded everywhere. The factor
//! `k`, which vanishes at `x2 = 0`, is the manifold's
//! [`SlidingManifold::rate_scale`]: the reaching law acts as
//! `sigma' = k r(sigma)`. A model with `x1' = a11 x1 + c1 + a12 x2` and
//! `a11 x1 + c1 != 0` brings back a singular `|x2|^(1 - gamma)` (the form is
//! nonsingular for the chain of integrators it was made for); that term is
//! evaluated with `|x2|` floored at the manifold's floor.

use nalgebra::SVector;
use vsc_core::manifold::SlidingManifold;
use vsc_core::plant::RegularModel;
use vsc_core::scalar::Real;

/// Why a terminal manifold cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TerminalError {
    /// A parameter out of its domain.
    Field {
        /// The parameter.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
}

impl core::fmt::Display for TerminalError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let Self::Field {
            field,
            value,
            allowed,
        } = self;
        write!(f, "{field} = {value:?}: must be {allowed}")
    }
}

fn check(field: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), TerminalError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(TerminalError::Field {
            field,
            value,
            allowed,
        })
    }
}

#[inline(always)]
fn constant<T: Real>(v: f64) -> T {
    T::from_lanes(|_| v)
}

/// `|x|^g sign(x)` and `g |x|^(g-1)` (its derivative), with `|x|` floored
/// at `floor` in the derivative.
#[inline(always)]
fn power_sign<T: Real>(x: T, g: f64, floor: f64) -> (T, T) {
    let a = x.abs();
    let s = T::select(
        x.gt(T::zero()),
        T::one(),
        T::select(x.lt(T::zero()), -T::one(), T::zero()),
    );
    let value = a.powf(constant(g)) * s;
    let af = T::select(a.lt(constant(floor)), constant(floor), a);
    let slope = constant::<T>(g) * af.powf(constant(g - 1.0));
    (value, slope)
}

/// `sigma = x2 + beta |x1|^gamma sign(x1)` (Man, Paplinski and Wu 1994):
/// see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerminalManifold {
    beta: f64,
    gamma: f64,
    floor: f64,
}

impl TerminalManifold {
    /// The manifold of gain `beta > 0` and power `0 < gamma < 1`, its drift
    /// evaluated with `|x1| >= floor` (`floor > 0`, in the unit of `x1`).
    ///
    /// # Errors
    /// [`TerminalError::Field`] naming the parameter out of its domain.
    pub fn new(beta: f64, gamma: f64, floor: f64) -> Result<Self, TerminalError> {
        check("beta", beta, beta > 0.0, "finite and > 0")?;
        check("gamma", gamma, gamma > 0.0 && gamma < 1.0, "in (0, 1)")?;
        check("floor", floor, floor > 0.0, "finite and > 0")?;
        Ok(Self { beta, gamma, floor })
    }

    /// The floor of `|x1|` in the drift.
    pub fn floor(&self) -> f64 {
        self.floor
    }

    /// The time to reach `x1 = 0` on `sigma = 0` of a double integrator
    /// (`x1' = x2`) from `x1(0)`, s.
    pub fn settling_time(&self, x1: f64) -> f64 {
        num_traits::Float::powf(x1.abs(), 1.0 - self.gamma) / (self.beta * (1.0 - self.gamma))
    }
}

impl<T: Real> SlidingManifold<1, 1, T> for TerminalManifold {
    type State = SVector<T, 0>;
    type Sample = ();
    type Preview = ();

    fn sample(&self, _t: f64) {}

    fn preview(&self, _t: f64, _model: &RegularModel<1, 1, T::Elem>) {}

    #[inline]
    fn sigma(&self, _s: &(), x1: &SVector<T, 1>, x2: &SVector<T, 1>, _z: &SVector<T, 0>) -> SVector<T, 1> {
        let (p, _) = power_sign(x1[0], self.gamma, self.floor);
        SVector::<T, 1>::new(x2[0] + constant::<T>(self.beta) * p)
    }

    #[inline]
    fn drift(
        &self,
        _s: &(),
        x1: &SVector<T, 1>,
        x2: &SVector<T, 1>,
        _z: &SVector<T, 0>,
        m: &RegularModel<1, 1, T::Elem>,
    ) -> SVector<T, 1> {
        let (_, slope) = power_sign(x1[0], self.gamma, self.floor);
        let x1_dot = m.x1_dot_of(x1, x2)[0];
        SVector::<T, 1>::new(m.x2_drift_of(x1, x2)[0] + constant::<T>(self.beta) * slope * x1_dot)
    }
}

/// `sigma = x2 + alpha x1 + beta |x1|^gamma sign(x1)` (Yu and Man 2002):
/// see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastTerminalManifold {
    alpha: f64,
    terminal: TerminalManifold,
}

impl FastTerminalManifold {
    /// The manifold of linear gain `alpha > 0`, terminal gain `beta > 0`
    /// and power `0 < gamma < 1`, its drift evaluated with `|x1| >= floor`.
    ///
    /// # Errors
    /// [`TerminalError::Field`] naming the parameter out of its domain.
    pub fn new(alpha: f64, beta: f64, gamma: f64, floor: f64) -> Result<Self, TerminalError> {
        check("alpha", alpha, alpha > 0.0, "finite and > 0")?;
        Ok(Self {
            alpha,
            terminal: TerminalManifold::new(beta, gamma, floor)?,
        })
    }

    /// The time to reach `x1 = 0` on `sigma = 0` of a double integrator
    /// from `x1(0)`, s.
    pub fn settling_time(&self, x1: f64) -> f64 {
        let (a, b, g) = (self.alpha, self.terminal.beta, self.terminal.gamma);
        num_traits::Float::ln((a * num_traits::Float::powf(x1.abs(), 1.0 - g) + b) / b) / (a * (1.0 - g))
    }
}

impl<T: Real> SlidingManifold<1, 1, T> for FastTerminalManifold {
    type State = SVector<T, 0>;
    type Sample = ();
    type Preview = ();

    fn sample(&self, _t: f64) {}

    fn preview(&self, _t: f64, _model: &RegularModel<1, 1, T::Elem>) {}

    #[inline]
    fn sigma(&self, s: &(), x1: &SVector<T, 1>, x2: &SVector<T, 1>, z: &SVector<T, 0>) -> SVector<T, 1> {
        let t: SVector<T, 1> = SlidingManifold::<1, 1, T>::sigma(&self.terminal, s, x1, x2, z);
        SVector::<T, 1>::new(t[0] + constant::<T>(self.alpha) * x1[0])
    }

    #[inline]
    fn drift(
        &self,
        s: &(),
        x1: &SVector<T, 1>,
        x2: &SVector<T, 1>,
        z: &SVector<T, 0>,
        m: &RegularModel<1, 1, T::Elem>,
    ) -> SVector<T, 1> {
        let d: SVector<T, 1> = SlidingManifold::<1, 1, T>::drift(&self.terminal, s, x1, x2, z, m);
        SVector::<T, 1>::new(d[0] + constant::<T>(self.alpha) * m.x1_dot_of(x1, x2)[0])
    }
}

/// `sigma = x1 + (1 / beta) |x2|^gamma sign(x2)` (Feng, Yu and Man 2002):
/// see the module docs. Its input gain depends on the state, so its drift
/// and gain are divided by [`SlidingManifold::rate_scale`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonsingularTerminalManifold {
    beta: f64,
    gamma: f64,
    floor: f64,
}

impl NonsingularTerminalManifold {
    /// The manifold of gain `beta > 0` and power `1 < gamma < 2` (`p/q`
    /// of the paper, `p`, `q` odd), with `|x2| >= floor` (`floor > 0`) in
    /// the singular term a model with `a11 x1 + c1 != 0` brings (none on a
    /// chain of integrators).
    ///
    /// # Errors
    /// [`TerminalError::Field`] naming the parameter out of its domain.
    pub fn new(beta: f64, gamma: f64, floor: f64) -> Result<Self, TerminalError> {
        check("beta", beta, beta > 0.0, "finite and > 0")?;
        check("gamma", gamma, gamma > 1.0 && gamma < 2.0, "in (1, 2)")?;
        check("floor", floor, floor > 0.0, "finite and > 0")?;
        Ok(Self { beta, gamma, floor })
    }

    /// The time to reach `x1 = 0` on `sigma = 0` of a double integrator
    /// (`x1' = x2`) from `x1(0)`, s.
    pub fn settling_time(&self, x1: f64) -> f64 {
        let r = 1.0 / self.gamma;
        num_traits::Float::powf(x1.abs(), 1.0 - r) / (num_traits::Float::powf(self.beta, r) * (1.0 - r))
    }

    /// The state on `sigma = 0` at `x1`: `x2 = -(beta |x1|)^(1/gamma) sign(x1)`.
    pub fn on_manifold(&self, x1: f64) -> [f64; 2] {
        let x2 = num_traits::Float::powf(self.beta * x1.abs(), 1.0 / self.gamma);
        [
            x1,
            if x1 > 0.0 {
                -x2
            } else if x1 < 0.0 {
                x2
            } else {
                0.0
            },
        ]
    }
}

impl<T: Real> SlidingManifold<1, 1, T> for NonsingularTerminalManifold {
    type State = SVector<T, 0>;
    type Sample = ();
    type Preview = ();

    fn sample(&self, _t: f64) {}

    fn preview(&self, _t: f64, _model: &RegularModel<1, 1, T::Elem>) {}

    #[inline]
    fn sigma(&self, _s: &(), x1: &SVector<T, 1>, x2: &SVector<T, 1>, _z: &SVector<T, 0>) -> SVector<T, 1> {
        let (p, _) = power_sign(x2[0], self.gamma, self.floor);
        SVector::<T, 1>::new(x1[0] + constant::<T>(1.0 / self.beta) * p)
    }

    /// `d = (beta / gamma) |x2|^(1 - gamma) x1' + x2'(u = 0)`, the `a12 x2`
    /// part of `x1'` as `a12 |x2|^(2 - gamma) sign(x2)` (bounded).
    #[inline]
    fn drift(
        &self,
        _s: &(),
        x1: &SVector<T, 1>,
        x2: &SVector<T, 1>,
        _z: &SVector<T, 0>,
        m: &RegularModel<1, 1, T::Elem>,
    ) -> SVector<T, 1> {
        let v = x2[0];
        let (bounded, _) = power_sign(v, 2.0 - self.gamma, self.floor);
        let a = v.abs();
        let af = T::select(a.lt(constant(self.floor)), constant(self.floor), a);
        let rest = T::splat(m.a11[0]) * x1[0] + T::splat(m.c1[0]);
        let x1_term = T::splat(m.a12[0]) * bounded + rest * af.powf(constant(1.0 - self.gamma));
        SVector::<T, 1>::new(constant::<T>(self.beta / self.gamma) * x1_term + m.x2_drift_of(x1, x2)[0])
    }

    /// `k = (gamma / beta) |x2|^(gamma - 1)`.
    #[inline]
    fn rate_scale(
        &self,
        _s: &(),
        _x1: &SVector<T, 1>,
        x2: &SVector<T, 1>,
        _z: &SVector<T, 0>,
    ) -> SVector<T, 1> {
        SVector::<T, 1>::new(
            constant::<T>(self.gamma / self.beta) * x2[0].abs().powf(constant(self.gamma - 1.0)),
        )
    }
}

//! Frozen-time linearisation of a closed loop: the linear loop at one
//! instant, and the loop broken at the actuator command.
//!
//! # The frozen loop
//! At an instant `t` every coefficient of the loop (plant, actuator, sensor,
//! the controller's design model and on-line design) is frozen at its value
//! at `t`, and the loop is linearised about a base state `x0` in its linear
//! regime (every saturation inside its linear range: a boundary-layer law
//! with `|sigma| < eps`, an actuator below its rate limit):
//!
//! ```text
//!     x' = A x + B u,    u = K x        A = df/dx,  B = df/du,  K = dk/dx
//! ```
//!
//! `f(x, u)` is the loop's derivative with the command `u` held
//! ([`ClosedLoop::derivative`]) and `k(x)` its control
//! ([`ClosedLoop::control`]) at `t`; `x` is the stacked closed-loop state,
//! `u` the command (the actuator's input). The frozen closed loop is
//! `x' = (A + B K) x` ([`FrozenLoop::closed`]). The reference and the
//! disturbances are offsets of the affine loop and do not enter `A`, `B`,
//! `K`. A sampled loop is treated as continuous: its zero-order hold of
//! period `h` adds a delay of about `h / 2`, to be read against the delay
//! margin.
//!
//! # The loop transfer at an input (the loop broken at a command)
//! Broken at command channel `i` (the other channels closed),
//!
//! ```text
//!     L(s) = -K_i (sI - A_i)^{-1} B_i,     A_i = A + sum_{j != i} B_j K_j
//! ```
//!
//! is the return ratio with the negative-feedback sign: closing the loop
//! gives `1 / (1 + L)`, so the margins of python-control's
//! `stability_margins` (and `vsc_core::margins`, feature `faer`) apply to it as they stand
//! ([`FrozenLoop::loop_at_input`]).
//!
//! # How the derivatives are taken
//! In its linear regime the loop is affine in `x` and `u`, so a central
//! difference has no truncation error, only rounding. Each column is a
//! central difference of step `1e-6 max(|x0_i|, 1)` whose forward and
//! backward halves must agree: a saturation, a rate limit or any other kink
//! met within the step is [`LinearizeError::NotAffine`], never a wrong
//! matrix. A jump at the base state itself (a relay exactly on its
//! switching surface, whose value there is the mean of its two sides) has
//! equal halves; the central difference at half the step, which must agree
//! with the one at the step, tells it: [`LinearizeError::Jump`]. So does a
//! linear regime narrower than the step (a boundary layer `eps` crossed on
//! both sides at once, the quotient clipped to `rho / step`): there the step
//! is halved until the two differences agree, up to 16 times. A smooth
//! nonlinear loop (a terminal manifold off its origin, where `|x1|^gamma`
//! is smooth) has halves that differ by its curvature, `f'' step`: that
//! difference halves with the step, where a kink's gain jump does not, and
//! the differences at the step and at half of it agree to `O(step^2)`. Its
//! matrices are the tangent's. (A base state outside a boundary layer is linear too, with the
//! layer's gain zero: keep `|sigma| < eps` at the base.) A held command
//! (a singular input gain at `t`) is [`LinearizeError::Held`]: a loop that
//! holds has no linear control law there.
//!
//! **Exact derivatives: dual numbers.** [`linearize_exact`] flies the loop
//! once in [`Dual`](crate::dual::Dual) numbers of `n + m` partials (a loop whose blocks are
//! generic over their scalar, instantiated in `Dual<K>`): the stacked state
//! is seeded as partials `0..n`, the command as `n..n + m`, and one
//! derivative and one control evaluation give `A`, `B` and `K` exact to
//! rounding, with no step. Against the differences (measured on the study's
//! loops, docs/analysis.md "Exact Jacobians"): they agree to 1e-11 of each
//! matrix's largest entry, the differences' own error `u |f| / step`; on a
//! smooth nonlinear loop the differences carry the curvature (1e-7 on the
//! terminal manifold of `vsc-laws/tests/suite/exact.rs`, the duals 2e-16); and
//! the duals cost one evaluation of each function in `n + m`-wide numbers
//! where the differences take at least `8n + 4m` scalar ones. What they do
//! not do is the kink test: a dual takes the derivative of the branch it is
//! on, so a saturation met at the base state gives a one-sided matrix where
//! [`linearize`] reports [`LinearizeError::NotAffine`]. So both are kept:
//! the differences for a loop of unknown regime, the duals for a base state
//! known to be inside every linear regime.
//!
//! The loop `sys` is left untouched. The linearisation runs on a clone that
//! has formed its command at `t`, so that its memory is the one of `t` (an
//! on-line design redesigned at `t` enters both the control and the
//! compensator's dynamics); every further control evaluation runs on a
//! clone of that one. A reaching law with states (super-twisting, say) is
//! linearised with its states frozen.

use nalgebra::{DMatrix, DVector};

use crate::poly::StateSpace;
use crate::sim::ClosedLoop;
use crate::state::StateVector;

mod exact;
pub use exact::linearize_exact;

/// Why a loop could not be linearised at an instant.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinearizeError {
    /// The base state lies outside the reaching law's boundary layer
    /// ([`linearize_in_layer`]).
    #[error(
        "the base state lies outside the boundary layer at t = {t:?} s: sigma[{channel}] = {sigma:?} \
         with eps = {eps:?} (the law switches there; the loop linearised would not be the one that \
         slides, and its margins another loop's): give a state with |sigma| < eps"
    )]
    OutsideLayer {
        /// The instant, s.
        t: f64,
        /// The channel.
        channel: usize,
        /// Its sliding variable at the base state.
        sigma: f64,
        /// The layer's half-width.
        eps: f64,
    },
    /// A state asked to be dropped ([`FrozenLoop::without_states`]) that
    /// is not idle: out of range, or coupled to the rest of the loop.
    #[error("state {state} of the loop frozen at t = {t:?} s cannot be dropped: it is out of range, or coupled to the loop (nonzero in A, B, K or the base state)")]
    Coupled {
        /// The instant, s.
        t: f64,
        /// The state's index in the stacked state.
        state: usize,
    },
    /// The derivative or the control is not affine about the base state
    /// (a saturation or limit is met within the difference step).
    #[error(
        "the loop is not linear about the base state at t = {t:?} s: d{what}/d{wrt}[{index}] is \
         {forward:?} forward and {backward:?} backward (a saturation or limit is met within {step:?} \
         of the base state)"
    )]
    NotAffine {
        /// The instant, s.
        t: f64,
        /// `"f"` (the derivative) or `"k"` (the control).
        what: &'static str,
        /// `"x"` (the state) or `"u"` (the command).
        wrt: &'static str,
        /// The index of the perturbed variable.
        index: usize,
        /// The difference step.
        step: f64,
        /// The forward difference of the first entry that disagrees.
        forward: f64,
        /// Its backward difference.
        backward: f64,
    },
    /// The derivative or the control jumps at the base state itself: its
    /// central differences at the step and at half the step disagree (a
    /// relay exactly on its switching surface, where the forward and
    /// backward halves of a jump are equal and only the step tells it).
    #[error(
        "the loop is not linear about the base state at t = {t:?} s: d{what}/d{wrt}[{index}] is \
         {at_step:?} at a step of {step:?} and {at_half_step:?} at half of it (a switch or jump sits \
         at the base state)"
    )]
    Jump {
        /// The instant, s.
        t: f64,
        /// `"f"` (the derivative) or `"k"` (the control).
        what: &'static str,
        /// `"x"` (the state) or `"u"` (the command).
        wrt: &'static str,
        /// The index of the perturbed variable.
        index: usize,
        /// The difference step.
        step: f64,
        /// The central difference at the step, of the first entry that disagrees.
        at_step: f64,
        /// The central difference at half the step.
        at_half_step: f64,
    },
    /// The controller formed no command at the instant (the loop held it).
    #[error(
        "the controller formed no command at t = {t:?} s (singular input gain): no linear control law there"
    )]
    Held {
        /// The instant, s.
        t: f64,
    },
    /// The base state, its command or derivative is not finite.
    #[error("the {what} at the base state is not finite at t = {t:?} s")]
    NotFinite {
        /// The instant, s.
        t: f64,
        /// What was not finite.
        what: &'static str,
    },
}

/// The loop frozen at one instant, linearised about a base state.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenLoop {
    /// The instant, s.
    pub t: f64,
    /// The base state `x0` (the loop's stacked state).
    pub x0: DVector<f64>,
    /// The base command `u0 = k(x0)`.
    pub u0: DVector<f64>,
    /// `A = df/dx` (n x n).
    pub a: DMatrix<f64>,
    /// `B = df/du` (n x m).
    pub b: DMatrix<f64>,
    /// `K = dk/dx` (m x n).
    pub k: DMatrix<f64>,
}

impl FrozenLoop {
    /// The number of states `n`.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// The number of command channels `m`.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// The frozen closed-loop matrix `A + B K`.
    pub fn closed(&self) -> DMatrix<f64> {
        &self.a + &self.b * &self.k
    }

    /// The frozen loop without the states `drop` (their rows and columns
    /// removed from `A`, `B`, `K` and `x0`): exact when they are decoupled,
    /// as the idle states of a block chosen at run time are (an `Option`
    /// block of [`blocks`](crate::blocks) that is `None`), so the same
    /// matrices as the loop built without them.
    ///
    /// # Errors
    /// [`LinearizeError::Coupled`] for a dropped state that is out of
    /// range, or that another state, the command or the control reads or
    /// that moves (a nonzero entry in its row or column of `A`, its row of
    /// `B` or its column of `K`, or a nonzero base value): dropping it would
    /// change the loop.
    pub fn without_states(&self, drop: &[usize]) -> Result<FrozenLoop, LinearizeError> {
        let n = self.states();
        for &d in drop {
            let coupled = d >= n
                || self.x0[d] != 0.0
                || self.a.row(d).iter().any(|&v| v != 0.0)
                || self.a.column(d).iter().any(|&v| v != 0.0)
                || self.b.row(d).iter().any(|&v| v != 0.0)
                || self.k.column(d).iter().any(|&v| v != 0.0);
            if coupled {
                return Err(LinearizeError::Coupled { t: self.t, state: d });
            }
        }
        let keep: alloc::vec::Vec<usize> = (0..n).filter(|i| !drop.contains(i)).collect();
        let m = self.inputs();
        Ok(FrozenLoop {
            t: self.t,
            x0: DVector::from_fn(keep.len(), |i, _| self.x0[keep[i]]),
            u0: self.u0.clone(),
            a: DMatrix::from_fn(keep.len(), keep.len(), |i, j| self.a[(keep[i], keep[j])]),
            b: DMatrix::from_fn(keep.len(), m, |i, j| self.b[(keep[i], j)]),
            k: DMatrix::from_fn(m, keep.len(), |i, j| self.k[(i, keep[j])]),
        })
    }

    /// The loop transfer function at input `channel`, the loop opened at
    /// that command channel and the others closed (python-control's and
    /// MATLAB's "loop transfer at the plant input", `L_i` with
    /// `S_i = 1 / (1 + L_i)`): `L(s) = -K_i (sI - A_i)^{-1} B_i` with the
    /// negative-feedback sign (see the module docs); `None` for a channel out
    /// of range.
    pub fn loop_at_input(&self, channel: usize) -> Option<StateSpace> {
        if channel >= self.inputs() {
            return None;
        }
        let mut a = self.a.clone();
        for j in (0..self.inputs()).filter(|&j| j != channel) {
            a += self.b.column(j) * self.k.row(j);
        }
        Some(StateSpace {
            a,
            b: self.b.column(channel).into_owned(),
            c: -self.k.row(channel).transpose(),
            d: 0.0,
        })
    }
}

/// Central differences of `g` about `x0` along each coordinate, at steps
/// `1e-6 max(|x0_i|, 1)` (halved while the difference at half the step
/// disagrees, up to 16 times), whose forward and backward halves must agree
/// to rounding, and which must agree with the central difference at half
/// the step (a jump at `x0` itself has equal halves, but its difference
/// quotient doubles when the step halves). `scale` bounds the magnitude of the terms that make up each
/// entry of `g` besides `J x0` (the offsets the result may cancel), so that
/// rounding is judged by the terms and not by a cancelled result.
fn jacobian(
    t: f64,
    what: &'static str,
    wrt: &'static str,
    x0: &[f64],
    scale: &DVector<f64>,
    mut g: impl FnMut(&[f64]) -> DVector<f64>,
) -> Result<DMatrix<f64>, LinearizeError> {
    const REL: f64 = 1e-6;
    const HALVINGS: usize = 16;
    let n = x0.len();
    let rows = scale.len();
    let mut out = DMatrix::zeros(rows, n);
    let mut gap = DMatrix::zeros(rows, n);
    let mut half = DMatrix::zeros(rows, n);
    let mut steps = alloc::vec![0.0; n];
    let mut smooth = alloc::vec![false; n];
    let mut x = x0.to_vec();
    let g0 = g(&x);
    for i in 0..n {
        // A step larger than the linear regime (a boundary layer thinner
        // than the step times the gain) saturates both sides alike: the
        // halves agree, the quotient is too small, and only the half step
        // tells it. Such a step is halved until the two agree (at most
        // `HALVINGS` times); a jump at `x0` itself never agrees.
        let mut step = REL * x0[i].abs().max(1.0);
        for k in 0..=HALVINGS {
            x[i] = x0[i] + step;
            let plus = g(&x);
            x[i] = x0[i] - step;
            let minus = g(&x);
            x[i] = x0[i] + 0.5 * step;
            let half_plus = g(&x);
            x[i] = x0[i] - 0.5 * step;
            let half_minus = g(&x);
            x[i] = x0[i];
            let central = (&plus - &minus) / (2.0 * step);
            let at_half = (&half_plus - &half_minus) / step;
            // Forward minus backward difference: zero for an affine map, up to
            // rounding; a kink within the step makes it the kink's gain jump,
            // a smooth curvature f'' makes it f'' step.
            let kink = (&plus - &g0 * 2.0 + &minus) / step;
            let kink_half = (&half_plus - &g0 * 2.0 + &half_minus) / (0.5 * step);
            let tol = |r: usize, h: f64| {
                1e3 * f64::EPSILON * (scale[r] + g0[r].abs() + (central[r] * x0[i]).abs()) / h
                    + 1e-6 * central[r].abs()
            };
            // Per row: the half-step difference agrees with the step's, and
            // the forward and backward differences agree (no curvature).
            let agrees = |r: usize| (at_half[r] - central[r]).abs() <= 2.0 * tol(r, step);
            let flat = |r: usize| kink[r].abs() <= tol(r, step);
            let agree = (0..rows).all(agrees);
            let affine = (0..rows).all(|r| agrees(r) && flat(r));
            // A smooth nonlinear loop (a terminal manifold off its origin):
            // the halves differ by f'' step, which halves with the step (a
            // kink's gain jump does not), and the central differences at the
            // step and at half of it agree to O(step^2).
            let curved = (0..rows).all(|r| {
                let halves = (kink_half[r] - 0.5 * kink[r]).abs() <= 0.1 * kink[r].abs() + 2.0 * tol(r, step);
                let second_order =
                    (at_half[r] - central[r]).abs() <= 0.25 * kink[r].abs() + 2.0 * tol(r, step);
                (agrees(r) && flat(r)) || (halves && second_order)
            });
            half.set_column(i, &at_half);
            gap.set_column(i, &kink);
            out.set_column(i, &central);
            steps[i] = step;
            if !affine && curved {
                smooth[i] = true;
                break;
            }
            if agree || k == HALVINGS {
                break;
            }
            step *= 0.5;
        }
    }
    for r in 0..rows {
        let terms = scale[r] + g0[r].abs() + (0..n).map(|k| (out[(r, k)] * x0[k]).abs()).sum::<f64>();
        for i in (0..n).filter(|&i| !smooth[i]) {
            let v = out[(r, i)];
            let tol = 1e3 * f64::EPSILON * terms / steps[i] + 1e-6 * v.abs();
            if !(v.is_finite() && gap[(r, i)].abs() <= tol) {
                let d = 0.5 * gap[(r, i)];
                return Err(LinearizeError::NotAffine {
                    t,
                    what,
                    wrt,
                    index: i,
                    step: steps[i],
                    forward: v + d,
                    backward: v - d,
                });
            }
            // At half the step rounding weighs twice as much.
            let h = half[(r, i)];
            if !(h.is_finite() && (h - v).abs() <= 2.0 * tol) {
                return Err(LinearizeError::Jump {
                    t,
                    what,
                    wrt,
                    index: i,
                    step: steps[i],
                    at_step: v,
                    at_half_step: h,
                });
            }
        }
    }
    Ok(out)
}

/// The loop `sys` frozen at `t` and linearised about the stacked state `x0`
/// (see the module docs); `h` is the control period handed to
/// [`ClosedLoop::control`], s.
///
/// # Errors
/// [`LinearizeError`] when the loop is not affine about `x0`, holds its
/// command at `t`, or is not finite there.
pub fn linearize<L>(sys: &L, t: f64, h: f64, x0: &L::State) -> Result<FrozenLoop, LinearizeError>
where
    L: ClosedLoop + Clone,
    L::State: StateVector<Scalar = f64>,
    L::Control: StateVector<Scalar = f64>,
{
    linearize_loop(sys, t, h, x0).map(|(f, _)| f)
}

/// A loop or controller that can say whether its sliding variable lies in
/// its reaching law's boundary layer, where the law is linear: what
/// [`linearize_in_layer`] checks.
pub trait InLayer {
    /// `Some((channel, sigma, eps))` for the first channel whose last
    /// sliding variable lies outside its layer `|sigma| < eps`; `None` when
    /// every channel with a layer is inside it (or none has one).
    fn outside_layer(&self) -> Option<(usize, f64, f64)>;
}

impl<P, A: crate::blocks::Actuator, S, C: InLayer> InLayer for crate::feedback::FeedbackLoop<P, A, S, C> {
    fn outside_layer(&self) -> Option<(usize, f64, f64)> {
        self.controller.outside_layer()
    }
}

/// [`linearize`] of a sliding-mode loop, refused where the base state lies
/// outside the reaching law's boundary layer: there the law switches (its
/// rate is constant), the loop is affine but not the one that slides, and
/// its margins would be another loop's (the open loop's, say). The check is
/// on the sliding variable the controller formed at `x0` and `t`.
///
/// # Errors
/// [`LinearizeError::OutsideLayer`] with the channel, its `sigma` and the
/// layer's `eps`; what [`linearize`] returns.
pub fn linearize_in_layer<L>(sys: &L, t: f64, h: f64, x0: &L::State) -> Result<FrozenLoop, LinearizeError>
where
    L: ClosedLoop + Clone + InLayer,
    L::State: StateVector<Scalar = f64>,
    L::Control: StateVector<Scalar = f64>,
{
    let (f, at) = linearize_loop(sys, t, h, x0)?;
    match at.outside_layer() {
        Some((channel, sigma, eps)) => Err(LinearizeError::OutsideLayer {
            t,
            channel,
            sigma,
            eps,
        }),
        None => Ok(f),
    }
}

/// [`linearize`], and the loop it linearised: `sys` after forming its
/// command at `x0` and `t`, whose memory is the one of `t` (its on-line
/// design, its last sliding variable), for the caller to inspect.
///
/// # Errors
/// As [`linearize`].
pub fn linearize_loop<L>(sys: &L, t: f64, h: f64, x0: &L::State) -> Result<(FrozenLoop, L), LinearizeError>
where
    L: ClosedLoop + Clone,
    L::State: StateVector<Scalar = f64>,
    L::Control: StateVector<Scalar = f64>,
{
    let s = sys.sample(t);
    let p = sys.preview(t);
    // The loop after forming its command at t: its memory (an on-line
    // design, say) is the one of t, for the derivative as for the control.
    let mut base = sys.clone();
    let held0 = base.held_commands();
    let u0 = base.control(t, &s, &p, x0, h);
    let base = base;
    let held1 = base.held_commands();
    let mut held = held1 != held0;
    let mut control = |x: &L::State| -> L::Control {
        let mut c = base.clone();
        let u = c.control(t, &s, &p, x, h);
        held |= c.held_commands() != held1;
        u
    };
    let f0 = base.derivative(&s, x0, &u0);
    let x0s = StateVector::as_slice(x0);
    let (n, m) = (x0s.len(), StateVector::as_slice(&u0).len());
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    for (what, v) in [
        ("state", x0s),
        ("command", StateVector::as_slice(&u0)),
        ("derivative", StateVector::as_slice(&f0)),
    ] {
        if !finite(v) {
            return Err(LinearizeError::NotFinite { t, what });
        }
    }
    let vec = |v: &[f64]| DVector::from_column_slice(v);
    let zeros = |r: usize| DVector::zeros(r);
    let a = jacobian(t, "f", "x", x0s, &zeros(n), |x| {
        vec(StateVector::as_slice(&base.derivative(
            &s,
            &L::State::from_slice(x),
            &u0,
        )))
    })?;
    // The state's terms in f, beside those of the command.
    let state_terms = DVector::from_fn(n, |r, _| (0..n).map(|k| (a[(r, k)] * x0s[k]).abs()).sum());
    let b = jacobian(t, "f", "u", StateVector::as_slice(&u0), &state_terms, |u| {
        vec(StateVector::as_slice(&base.derivative(
            &s,
            x0,
            &L::Control::from_slice(u),
        )))
    })?;
    let k = jacobian(t, "k", "x", x0s, &zeros(m), |x| {
        vec(StateVector::as_slice(&control(&L::State::from_slice(x))))
    })?;
    if held {
        return Err(LinearizeError::Held { t });
    }
    let frozen = FrozenLoop {
        t,
        x0: vec(x0s),
        u0: vec(StateVector::as_slice(&u0)),
        a,
        b,
        k,
    };
    Ok((frozen, base))
}

/// A loop with its time frozen at `t`: every sample, preview and control is
/// taken at `t` whatever the integrator's time. Simulating it shows the
/// response of the frozen loop (the one [`linearize`] linearises).
#[derive(Clone, Debug)]
pub struct FrozenTime<L> {
    /// The loop.
    pub inner: L,
    /// The frozen instant, s.
    pub t: f64,
}

impl<L: ClosedLoop> ClosedLoop for FrozenTime<L> {
    type State = L::State;
    type Control = L::Control;
    type Sample = L::Sample;
    type Preview = L::Preview;

    fn sample(&self, _t: f64) -> L::Sample {
        self.inner.sample(self.t)
    }

    fn preview(&self, _t: f64) -> L::Preview {
        self.inner.preview(self.t)
    }

    fn control(&mut self, _t: f64, s: &L::Sample, p: &L::Preview, x: &L::State, h: f64) -> L::Control {
        self.inner.control(self.t, s, p, x, h)
    }

    fn derivative(&self, s: &L::Sample, x: &L::State, u: &L::Control) -> L::State {
        self.inner.derivative(s, x, u)
    }

    fn held_commands(&self) -> u64 {
        self.inner.held_commands()
    }
}

/// The matrix as rows of numbers, for messages and exports.
pub fn rows(m: &DMatrix<f64>) -> alloc::vec::Vec<alloc::vec::Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

//! Dynamic sliding manifolds with on-line redesign (the paper's eq. 12-15,
//! 21-25).
//!
//! For a regular-form design model with one matched state `x2` and a tracked
//! output `y = h^T x1`, the dynamic manifold is
//!
//! ```text
//!     sigma = x2 + W(s) e,   e = h^T (x1d - x1),   W(s) = P(s) / Q(s)        (eq. 12, 21)
//! ```
//!
//! with `W` proper, `x1d` the reference of `x1` (a [`Setpoint`] of a
//! [`Reference`], the same as the conventional manifold's; only `x1d`, `x1d'`
//! are read). Units: `sigma` in the units of `x2` (for the launch vehicle,
//! the servo angle `delta` in rad), `e` in the units of `y` (the attitude
//! error in rad), `W` in units of `x2` per unit of `y`. On `sigma = 0`,
//! `x2 = -W(s) e`: the manifold is a dynamic compensator in the loop
//! `y = G(s) x2`, `G = h^T (sI - A11)^{-1} A12 = N/D`, whose characteristic
//! polynomial is `D(s) Q(s) - N(s) P(s)` (the paper's eq. 23-24). A pole of
//! `W` at `s = 0` gives integral action and rejects constant unmatched
//! disturbances, which a static manifold cannot.
//!
//! **A trap with step references.** At `t = 0`, with the compensator at
//! rest, `sigma(0) = x2(0) + d e(0)`, `d` the feed-through of `W`: a step
//! `e(0)` starts the loop off the manifold by `d e(0)`, and with a small
//! `rho` reaching it takes about `|d e(0)| / rho` (the law's reaching time).
//! Start on the manifold (`x2(0) = -d e(0)`) or smooth the reference.
//!
//! **Its linear margins.** In the boundary layer the law is linear:
//! [`vsc_core::frozen::linearize`] freezes the loop at an instant and
//! `vsc_core::margins` (feature `faer`) gives its gain, phase and delay margins. With the
//! equivalent control and an exact actuator model the loop's crossover sits
//! at the reaching law's layer gain `rho / eps` (1/s), whatever `W` is.
//!
//! `W` is realised in controllable canonical form ([`Compensator`]), whose
//! states `z` are integrated with the plant. The equivalent control of
//! eq. 13 follows from
//!
//! ```text
//!     sigma' = x2' + d e' + sum_k c_k z_k',     e' = h^T (x1d' - x1')
//! ```
//!
//! with `x1'`, `x2'` from the design model. A [`CompensatorDesigner`]
//! redesigns `W` at every control step from the frozen model (the redesign
//! at `t` depends on time alone, so the controller previews it one step
//! ahead):
//! [`PolePlacementDesigner`] by the general Sylvester solver (any plant
//! order, fixed factors, free roots), [`ClosedFormDesigner`] in closed form
//! for a second-order `W` with an integrator on a three-state plant of
//! relative degree two. [`OnlineDesign`] keeps the last good design when a
//! new one is singular or badly conditioned, and counts how often it held.

mod closed_form;
mod compensator;
mod design;

pub use closed_form::{
    ClosedFormDesigner, Conditioning, EstimatedCondition, ExactCondition, FrozenDesign, TabulatedCondition,
    ThirdOrderPlant, MAX_ZERO_RATIO,
};
pub use compensator::Compensator;
pub use design::{
    CompensatorDesigner, Design, DesignerBuilder, FixedDesign, OnlineDesign, PolePlacementDesigner, Redesign,
};

use nalgebra::SVector;
use vsc_core::controller::{SmcController, Split};
use vsc_core::design::DesignError;
use vsc_core::linalg::{Output, OutputRow};
use vsc_core::manifold::{Reference, Setpoint, SlidingManifold};
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::scalar::{Element, Real};

/// A controller on a dynamic manifold, by name: the design model `D`, the
/// designer `Des` (a [`PolePlacementDesigner`], say), the reaching law `R`,
/// the sizes `N1`, `NQ` and the reference (regulation to zero unless
/// given), for `SmcController<D, Split, DynamicManifold<Ref, Des, N1, NQ>,
/// R, N1, 1>`.
pub type DynamicController<
    D,
    Des,
    R,
    const N1: usize,
    const NQ: usize,
    Ref = vsc_core::manifold::Regulation,
> = SmcController<D, Split, DynamicManifold<Ref, Des, N1, NQ>, R, N1, 1>;

/// `sigma = x2 + W(s) e`, `e = h^T (x1d - x1)`, for a regular-form design
/// model with `M = 1` (see the module docs). Its output row and design are
/// in the element scalar `E` (`f64` by default); it evaluates in any scalar
/// whose lanes take `E`. The output `O` is a row given at run time
/// ([`OutputRow`], the default) or a state known at compile time
/// ([`StateOutput`](vsc_core::linalg::StateOutput), from
/// [`DynamicManifold::with_output`]), which evaluates the error without a
/// test of the row.
#[derive(Clone, Debug)]
pub struct DynamicManifold<R, D, const N1: usize, const NQ: usize, E = f64, O = OutputRow<N1, E>> {
    /// Output row `h`.
    pub output: O,
    /// The reference of `x1`.
    pub reference: R,
    /// The designer run at every control step.
    pub designer: D,
    /// The design in force.
    pub design: OnlineDesign<NQ, E>,
}

impl<R, D, E, const N1: usize, const NQ: usize> DynamicManifold<R, D, N1, NQ, E>
where
    E: Element,
    D: CompensatorDesigner<N1, NQ, E>,
{
    /// A manifold for output `h` tracking `reference`, whose first design
    /// `designer` makes at `t = 0` on the frozen design model `model`.
    ///
    /// # Errors
    /// The designer's [`DesignError`] when that first design fails.
    pub fn new(
        output: SVector<E, N1>,
        reference: R,
        designer: D,
        model: &RegularModel<N1, 1, E>,
    ) -> Result<Self, DesignError> {
        let first = designer.design(0.0, model)?;
        Ok(Self::with_design(output, reference, designer, first))
    }

    /// As [`DynamicManifold::new`], with the first design made at the first
    /// of `times` where the designer succeeds on `model`'s frozen model.
    ///
    /// # Errors
    /// The [`DesignError`] at the first of `times` when no instant gives a
    /// design ([`CompensatorDesigner::first_good`]); [`DesignError::NoInstant`]
    /// when `times` is empty.
    pub fn first_good(
        output: SVector<E, N1>,
        reference: R,
        designer: D,
        model: &impl RegularForm<N1, 1, E>,
        times: impl IntoIterator<Item = f64>,
    ) -> Result<Self, DesignError> {
        let (_, d) = designer.first_good(model, times)?;
        Ok(Self::with_design(output, reference, designer, d))
    }

    /// A manifold that starts from the given design.
    pub fn with_design(output: SVector<E, N1>, reference: R, designer: D, design: Design<NQ, E>) -> Self {
        Self {
            output: OutputRow::new(output),
            reference,
            designer,
            design: OnlineDesign::new(design),
        }
    }
}

impl<R, D, E, O, const N1: usize, const NQ: usize> DynamicManifold<R, D, N1, NQ, E, O>
where
    E: Element,
    O: Output<N1, E>,
{
    /// The same manifold with its output row in another representation
    /// (a [`StateOutput`](vsc_core::linalg::StateOutput) for a unit row, say):
    /// the row must be the same, since the design in force was made for it.
    ///
    /// # Errors
    /// [`DesignError::OutputRow`] when `output`'s row is not this one's.
    pub fn with_output<O2: Output<N1, E>>(
        self,
        output: O2,
    ) -> Result<DynamicManifold<R, D, N1, NQ, E, O2>, DesignError> {
        if output.row() != self.output.row() {
            return Err(DesignError::OutputRow);
        }
        Ok(DynamicManifold {
            output,
            reference: self.reference,
            designer: self.designer,
            design: self.design,
        })
    }

    /// The error `e = h^T (x1d - x1)` at setpoint `r`.
    #[inline(always)]
    pub fn error<T: Real<Elem = E>>(&self, r: &Setpoint<N1, 1, T>, x1: &SVector<T, N1>) -> T {
        self.output.dot(&(r.x1 - x1))
    }
}

impl<R, D, O, T, const N1: usize, const NQ: usize> SlidingManifold<N1, 1, T>
    for DynamicManifold<R, D, N1, NQ, T::Elem, O>
where
    T: Real,
    R: Reference<N1, 1, T>,
    D: CompensatorDesigner<N1, NQ, T::Elem>,
    O: Output<N1, T::Elem>,
{
    type State = SVector<T, NQ>;
    type Sample = R::Sample;
    /// The redesign at the instant (`None` when the designer does not
    /// redesign).
    type Preview = Option<Result<Design<NQ, T::Elem>, DesignError>>;

    #[inline(always)]
    fn sample(&self, t: f64) -> R::Sample {
        self.reference.sample(t)
    }

    #[inline(always)]
    fn preview(&self, t: f64, model: &RegularModel<N1, 1, T::Elem>) -> Self::Preview {
        (self.designer.redesign() == Redesign::EveryStep).then(|| self.designer.design(t, model))
    }

    #[inline(always)]
    fn sigma(
        &self,
        s: &R::Sample,
        x1: &SVector<T, N1>,
        x2: &SVector<T, 1>,
        z: &SVector<T, NQ>,
    ) -> SVector<T, 1> {
        let e = self.error(&self.reference.setpoint(s), x1);
        SVector::<T, 1>::new(x2[0] + self.design.current.w.output(z, e))
    }

    #[inline(always)]
    fn drift(
        &self,
        s: &R::Sample,
        x1: &SVector<T, N1>,
        x2: &SVector<T, 1>,
        z: &SVector<T, NQ>,
        m: &RegularModel<N1, 1, T::Elem>,
    ) -> SVector<T, 1> {
        let r = self.reference.setpoint(s);
        let e = self.error(&r, x1);
        let e_dot = self.output.dot(&(r.x1_dot - m.x1_dot_of(x1, x2)));
        m.x2_drift_of(x1, x2) + SVector::<T, 1>::new(self.design.current.w.output_rate(z, e, e_dot))
    }

    #[inline(always)]
    fn state_derivative(
        &self,
        s: &R::Sample,
        x1: &SVector<T, N1>,
        _x2: &SVector<T, 1>,
        z: &SVector<T, NQ>,
    ) -> SVector<T, NQ> {
        let e = self.error(&self.reference.setpoint(s), x1);
        self.design.current.w.state_derivative(z, e)
    }

    #[inline(always)]
    fn update(&mut self, _t: f64, _model: &RegularModel<N1, 1, T::Elem>, preview: &Self::Preview) {
        if let Some(d) = preview {
            self.design.offer(*d);
        }
    }
}

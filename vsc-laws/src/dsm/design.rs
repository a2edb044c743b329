//! On-line design of `W`: the designer contract, the general pole-placement
//! designer, and the bookkeeping of held designs.

use nalgebra::{Const, DimNameAdd, SVector};
use vsc_core::design::{DesignError, Feedback, Prototype, Sizes, SquareProblem, SquareSizes, MAX_LEN};
use vsc_core::linalg::siso_transfer;
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::scalar::Element;

use super::Compensator;

/// The result of one redesign, in the element scalar `E` (`f64` by
/// default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design<const NQ: usize, E = f64> {
    /// The compensator.
    pub w: Compensator<NQ, E>,
    /// Lower coefficients of the monic free factor `R` of the closed loop
    /// (ascending, the first `free_roots` entries are used).
    pub free: [E; 4],
    /// Condition number of the (frequency-normalised) design system, as the
    /// designer's conditioning policy measures it.
    pub cond: E,
}

impl<E: Element, const NQ: usize> Design<NQ, E> {
    /// The same design in the element scalar `E2` (see
    /// [`Compensator::cast`]).
    pub fn cast<E2: Element>(&self) -> Design<NQ, E2> {
        let e = |v: E| <E2 as vsc_core::scalar::Real>::from_f64(v.to_f64());
        Design {
            w: self.w.cast(),
            free: self.free.map(e),
            cond: e(self.cond),
        }
    }
}

/// Something that designs `W` from the frozen design model at one instant,
/// in the element scalar `E` (`f64` by default).
pub trait CompensatorDesigner<const N1: usize, const NQ: usize, E: Element = f64> {
    /// A new design at time `t` (s), or why there is none.
    ///
    /// # Errors
    /// [`DesignError`] when the design system is singular, badly
    /// conditioned, or the model does not fit the designer.
    fn design(&self, t: f64, model: &RegularModel<N1, 1, E>) -> Result<Design<NQ, E>, DesignError>;

    /// When this designer redesigns: [`Redesign::EveryStep`], or
    /// [`Redesign::Never`] for [`FixedDesign`] (its steps are then not
    /// counted as held).
    fn redesign(&self) -> Redesign {
        Redesign::EveryStep
    }

    /// The first of `times` at which this designer gives a design on the
    /// frozen models of `model`, with that design: the first good design of
    /// a flight (`times` ascending), or the last good one before an instant
    /// (`times` descending from it), which is what an [`OnlineDesign`] holds
    /// there.
    ///
    /// # Errors
    /// The [`DesignError`] at the first of `times` when none gives a
    /// design; [`DesignError::NoInstant`] when `times` is empty.
    fn first_good(
        &self,
        model: &impl RegularForm<N1, 1, E>,
        times: impl IntoIterator<Item = f64>,
    ) -> Result<(f64, Design<NQ, E>), DesignError> {
        let mut first = None;
        for t in times {
            match self.design(t, &model.model(t)) {
                Ok(d) => return Ok((t, d)),
                Err(e) => {
                    first.get_or_insert(e);
                }
            }
        }
        Err(first.unwrap_or(DesignError::NoInstant))
    }
}

/// When a designer redesigns ([`CompensatorDesigner::redesign`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Redesign {
    /// At every control step, on that step's frozen model.
    EveryStep,
    /// Never: the compensator given at construction is kept.
    Never,
}

/// No redesign: the compensator given at construction is kept.
#[derive(Clone, Copy, Debug, Default)]
pub struct FixedDesign;

impl<E: Element, const N1: usize, const NQ: usize> CompensatorDesigner<N1, NQ, E> for FixedDesign {
    fn design(&self, _t: f64, _m: &RegularModel<N1, 1, E>) -> Result<Design<NQ, E>, DesignError> {
        Err(DesignError::NoDesigner)
    }
    fn redesign(&self) -> Redesign {
        Redesign::Never
    }
}

/// The compensator in force, with the bookkeeping of held designs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnlineDesign<const NQ: usize, E = f64> {
    /// The design in force.
    pub current: Design<NQ, E>,
    /// Control steps at which a redesign was rejected and `current` held.
    pub held_steps: u64,
    /// Control steps at which a redesign was attempted.
    pub attempts: u64,
}

impl<E: Element, const NQ: usize> OnlineDesign<NQ, E> {
    /// Starts from `initial`.
    pub fn new(initial: Design<NQ, E>) -> Self {
        Self {
            current: initial,
            held_steps: 0,
            attempts: 0,
        }
    }

    /// The same bookkeeping with the design in the element scalar `E2`.
    pub fn cast<E2: Element>(&self) -> OnlineDesign<NQ, E2> {
        OnlineDesign {
            current: self.current.cast(),
            held_steps: self.held_steps,
            attempts: self.attempts,
        }
    }

    /// Takes a redesign if it succeeded, else holds and counts. Returns
    /// whether it held.
    #[inline(always)]
    pub fn offer(&mut self, candidate: Result<Design<NQ, E>, DesignError>) -> bool {
        self.attempts += 1;
        match candidate {
            Ok(d) if d.w.is_finite_fast() => {
                self.current = d;
                false
            }
            _ => {
                self.held_steps += 1;
                true
            }
        }
    }
}
/// Pole placement at every step by the Sylvester solver of
/// [`vsc_core::design`], with every size a type: `G = y/x2 = N/D` of order
/// `N1` (`y = h^T x1`), `W = P/Q` of order `NQ` with `Q = F Q'` and the fixed
/// monic factor `F` of degree `DF` (default 1: `F = s`, integral action), and
/// the closed loop `D Q - N P = T(s) R(s)` with `T` the monic target of degree
/// `2 NQ + 1 - DF` and `R` monic with `N1 + DF - NQ - 1` free roots
/// ([`SquareSizes`]). Sizes that do not make the system square do not
/// compile, the compiler's first line saying "the sizes `Sizes<3, 4, 1>` do
/// not make a square pole-placement design" and its note the rule:
///
/// ```compile_fail,E0277
/// use vsc_core::nalgebra::Vector3;
/// use vsc_laws::dsm::PolePlacementDesigner;
/// // A third-order plant with an integrator in W of order 4: R < 0.
/// let _ = PolePlacementDesigner::<3, 4>::builder(Vector3::new(0.0, 0.0, 1.0));
/// ```
///
/// Allocates nothing at a step; reports the exact 1-norm condition number
/// of the frequency-normalised system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolePlacementDesigner<const N1: usize, const NQ: usize, const DF: usize = 1>
where
    Sizes<N1, NQ, DF>: SquareSizes,
{
    /// Output row `h` (`y = h^T x1`).
    pub output: SVector<f64, N1>,
    /// Lower coefficients of the monic fixed factor `F` of `Q`, ascending
    /// (`[0.0]` is `F = s`).
    pub fixed: [f64; DF],
    /// Lower coefficients of the monic target `T`, ascending.
    pub target: <Sizes<N1, NQ, DF> as SquareSizes>::Target,
    /// Frequency used to normalise the system (its natural frequency).
    pub scale: f64,
    /// Designs with a larger condition number are rejected (held).
    pub max_cond: f64,
}

impl<const N1: usize, const NQ: usize, const DF: usize> PolePlacementDesigner<N1, NQ, DF>
where
    Sizes<N1, NQ, DF>: SquareSizes,
{
    /// The number of free roots of the closed loop, `N1 + DF - NQ - 1`.
    pub const FREE_ROOTS: usize = <Sizes<N1, NQ, DF> as SquareSizes>::FREE_ROOTS;

    /// The order of the target `T`, `2 NQ + 1 - DF`.
    pub const TARGET_ORDER: usize = N1 + NQ - Self::FREE_ROOTS;

    /// A designer for output `h`, the lower coefficients of the fixed factor
    /// `F` (ascending; `[0.0]` for `s`), the monic target `T` (ascending, all
    /// its coefficients, as [`Prototype::polynomial`] gives them), the
    /// normalising frequency `scale` (rad/s) and the hold threshold
    /// `max_cond`.
    ///
    /// # Errors
    /// [`DesignError::TargetOrder`] when `T` is not of order
    /// [`Self::TARGET_ORDER`], [`DesignError::BadFrequency`] for a bad
    /// `scale`.
    pub fn new(
        output: SVector<f64, N1>,
        fixed: [f64; DF],
        target: &[f64],
        scale: f64,
        max_cond: f64,
    ) -> Result<Self, DesignError> {
        Self::with_target(output, fixed, Self::lower_target(target)?, scale, max_cond)
    }

    /// The lower coefficients of `target` (monic, ascending, all its
    /// coefficients), which must be of order [`Self::TARGET_ORDER`].
    fn lower_target(target: &[f64]) -> Result<<Sizes<N1, NQ, DF> as SquareSizes>::Target, DesignError> {
        let needed = Self::TARGET_ORDER;
        if target.len() != needed + 1 {
            return Err(DesignError::TargetOrder {
                order: target.len().saturating_sub(1),
                needed,
            });
        }
        let mut t = <Sizes<N1, NQ, DF> as SquareSizes>::zero_target();
        t.as_mut().copy_from_slice(&target[..needed]);
        Ok(t)
    }

    /// The designer of a checked target, once `scale` is checked.
    fn with_target(
        output: SVector<f64, N1>,
        fixed: [f64; DF],
        target: <Sizes<N1, NQ, DF> as SquareSizes>::Target,
        scale: f64,
        max_cond: f64,
    ) -> Result<Self, DesignError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(DesignError::BadFrequency { wn: scale });
        }
        Ok(Self {
            output,
            fixed,
            target,
            scale,
            max_cond,
        })
    }

    /// The designer's parameters by name, from the output row `h` (`y = h^T
    /// x1`); the sizes are the type's (`PolePlacementDesigner<N1, NQ, DF>`,
    /// `DF = 1` unless named):
    ///
    /// ```
    /// use vsc_core::design::Prototype;
    /// use vsc_core::nalgebra::Vector2;
    /// use vsc_laws::dsm::PolePlacementDesigner;
    ///
    /// // W of order 2 with an integrator, all four closed-loop poles ITAE at 0.2 rad/s.
    /// let designer = PolePlacementDesigner::<2, 2>::builder(Vector2::new(1.0, 0.0))
    ///     .integral_action()
    ///     .prototype(Prototype::Itae(4), 0.2)
    ///     .max_cond(1e8)
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(PolePlacementDesigner::<2, 2>::FREE_ROOTS, 0);
    /// assert_eq!(designer.fixed, [0.0]);
    /// ```
    ///
    /// Unset: `F = s^DF` (its lower coefficients zero), `max_cond` 1e8; the
    /// target (`prototype` or `target` with `scale`) must be given.
    pub fn builder(output: SVector<f64, N1>) -> DesignerBuilder<N1, NQ, DF> {
        DesignerBuilder {
            output,
            fixed: [0.0; DF],
            target: Target::Unset,
            max_cond: 1e8,
        }
    }

    /// The plant `G = y / x2 = N / D` of the frozen model, ascending: `N`
    /// has `N1` coefficients and `D` is monic with `N1` lower coefficients.
    pub fn plant(&self, model: &RegularModel<N1, 1>) -> (SVector<f64, N1>, SVector<f64, N1>) {
        siso_transfer(&model.a11, &model.a12.column(0).into_owned(), &self.output)
    }
}

/// The target polynomial of a [`DesignerBuilder`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target<T> {
    Unset,
    Prototype(Prototype, f64),
    Given(T, f64),
    Refused(DesignError),
}

/// [`PolePlacementDesigner`]'s parameters by name (see
/// [`PolePlacementDesigner::builder`]); [`DesignerBuilder::build`] checks
/// them as [`PolePlacementDesigner::new`] does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignerBuilder<const N1: usize, const NQ: usize, const DF: usize = 1>
where
    Sizes<N1, NQ, DF>: SquareSizes,
{
    output: SVector<f64, N1>,
    fixed: [f64; DF],
    target: Target<<Sizes<N1, NQ, DF> as SquareSizes>::Target>,
    max_cond: f64,
}

impl<const N1: usize, const NQ: usize> DesignerBuilder<N1, NQ, 1>
where
    Sizes<N1, NQ, 1>: SquareSizes,
{
    /// The fixed factor `F = s` of `Q`: an integrator in `W`, which removes
    /// a constant error (the paper's choice; the default of `DF = 1`).
    pub fn integral_action(self) -> Self {
        self.fixed_factor([0.0])
    }
}

impl<const N1: usize, const NQ: usize, const DF: usize> DesignerBuilder<N1, NQ, DF>
where
    Sizes<N1, NQ, DF>: SquareSizes,
{
    /// The fixed monic factor `F` of `Q` by its `DF` lower coefficients,
    /// ascending (`[0.0]` is `s`, `[a, 0.0]` is `s^2 + a`).
    pub fn fixed_factor(mut self, lower: [f64; DF]) -> Self {
        self.fixed = lower;
        self
    }

    /// The closed-loop target: `prototype` at the natural frequency `wn`
    /// (rad/s), which also normalises the design. Its order must be
    /// [`PolePlacementDesigner::TARGET_ORDER`] (`2 NQ + 1 - DF`).
    pub fn prototype(mut self, prototype: Prototype, wn: f64) -> Self {
        self.target = Target::Prototype(prototype, wn);
        self
    }

    /// The closed-loop target as a monic polynomial, ascending (all its
    /// coefficients), and the frequency `scale` (rad/s) that normalises the
    /// design (its natural frequency, say).
    pub fn target(mut self, target: &[f64], scale: f64) -> Self {
        self.target = match PolePlacementDesigner::<N1, NQ, DF>::lower_target(target) {
            Ok(t) => Target::Given(t, scale),
            Err(e) => Target::Refused(e),
        };
        self
    }

    /// Redesigns of a larger condition number are rejected (the last good
    /// design is held).
    pub fn max_cond(mut self, c: f64) -> Self {
        self.max_cond = c;
        self
    }

    /// The designer.
    ///
    /// # Errors
    /// [`DesignError::Degrees`] without a target, [`DesignError::TargetOrder`]
    /// for a target of another order, [`DesignError::BadFrequency`], and a
    /// prototype's own errors.
    pub fn build(self) -> Result<PolePlacementDesigner<N1, NQ, DF>, DesignError> {
        match self.target {
            Target::Unset => Err(DesignError::Degrees {
                reason: "no target: give .prototype(p, wn) or .target(t, scale)",
            }),
            Target::Refused(e) => Err(e),
            Target::Given(t, scale) => {
                PolePlacementDesigner::with_target(self.output, self.fixed, t, scale, self.max_cond)
            }
            Target::Prototype(p, wn) => PolePlacementDesigner::new(
                self.output,
                self.fixed,
                p.polynomial(wn)?.coeffs(),
                wn,
                self.max_cond,
            ),
        }
    }
}

impl<const N1: usize, const NQ: usize, const DF: usize, const NS: usize> CompensatorDesigner<N1, NQ>
    for PolePlacementDesigner<N1, NQ, DF>
where
    Sizes<N1, NQ, DF>: SquareSizes,
    Const<N1>: DimNameAdd<Const<NQ>, Output = Const<NS>>,
{
    fn design(&self, _t: f64, model: &RegularModel<N1, 1>) -> Result<Design<NQ>, DesignError> {
        let (n, d) = self.plant(model);
        let problem = SquareProblem::<N1, NQ, DF> {
            num: &n,
            den: &d,
            fixed: &self.fixed,
            target: &self.target,
            feedback: Feedback::Positive,
            scale: self.scale,
        };
        let (x, cond) = problem.solve::<NS>(self.max_cond)?;
        let x = x.as_slice();
        // Q = F Q', Q' monic with the first unknowns as its lower coefficients.
        let nqf = <Sizes<N1, NQ, DF> as SquareSizes>::FREE_DEN;
        let mut q = [0.0; MAX_LEN];
        for i in 0..=DF {
            let fi = if i < DF { self.fixed[i] } else { 1.0 };
            for j in 0..=nqf {
                let qj = if j < nqf { x[j] } else { 1.0 };
                q[i + j] += fi * qj;
            }
        }
        let p = &x[nqf..nqf + NQ + 1];
        let w = Compensator::<NQ>::from_polynomials(p, &q[..NQ + 1])
            .ok_or(DesignError::Singular { cond: f64::INFINITY })?;
        let mut free = [0.0; 4];
        let r = Self::FREE_ROOTS;
        free[..r].copy_from_slice(&x[nqf + NQ + 1..]);
        Ok(Design { w, free, cond })
    }
}

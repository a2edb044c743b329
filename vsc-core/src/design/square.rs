//! Square pole placement whose sizes are types; [`SquareSizes`] documents
//! the sizes' arithmetic.

use nalgebra::{Const, DimNameAdd, DimNameSub, SMatrix, SVector, U1};

use super::{DesignError, Feedback, Problem, Shape, MAX_LEN};
use crate::linalg::solve_fixed;

/// The sizes of a square design: plant order `N1`, compensator order `NQ`,
/// degree `DF` of the fixed factor `F` of `Q`. A marker: see
/// [`SquareSizes`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sizes<const N1: usize, const NQ: usize, const DF: usize>;

/// Sizes whose pole-placement system is square.
///
/// A plant of order `N1` (`G = N/D`, `D` monic of degree `N1`, `deg N < N1`),
/// a compensator of order `NQ` whose denominator `Q = F Q'` holds a fixed
/// monic factor `F` of degree `DF`, and a closed loop `C = T R` of degree
/// `N1 + NQ`: the unknowns are the `NQ - DF` lower coefficients of `Q'`, the
/// `NQ + 1` of `P` and the `R` lower coefficients of the monic free factor, and
/// the equations are the `N1 + NQ` lower coefficients of `C`. The system is
/// square exactly when
///
/// ```text
///     R = N1 + DF - NQ - 1 >= 0        (free roots)
///     deg T = N1 + NQ - R = 2 NQ + 1 - DF
/// ```
///
/// [`SquareSizes`] is implemented for [`Sizes<N1, NQ, DF>`](Sizes) only when
/// these hold (`DF <= NQ` and `R >= 0`, by typenum arithmetic through
/// nalgebra's `DimNameAdd`/`DimNameSub`), so a [`SquareProblem`] of sizes that
/// do not fit does not compile, and its solve checks no shape at run time.
/// The compiler's error names the subtraction that fails, for `Sizes<3, 4, 1>`
/// "required for `Const<4>` to implement `DimNameSub<Const<5>>`" (`N1 + DF`
/// less than `NQ + 1`), then "required for `Sizes<3, 4, 1>` to implement
/// `SquareSizes`":
///
/// ```compile_fail
/// use vsc_core::design::{Sizes, SquareSizes};
/// // A third-order plant with an integrator needs NQ <= 3: NQ = 4 leaves
/// // R = 3 + 1 - 4 - 1 < 0.
/// let _ = <Sizes<3, 4, 1> as SquareSizes>::FREE_ROOTS;
/// ```
///
/// ```
/// use vsc_core::design::{Sizes, SquareSizes};
/// assert_eq!(<Sizes<3, 2, 1> as SquareSizes>::FREE_ROOTS, 1); // the ALV's closed form
/// assert_eq!(<Sizes<2, 2, 1> as SquareSizes>::FREE_ROOTS, 0);
/// ```
///
/// The assembly is [`Problem`]'s (one code for both): a [`SquareProblem`] is
/// a [`Problem`] whose shape the types fix.
pub trait SquareSizes {
    /// The number of free roots, `R = N1 + DF - NQ - 1` (at most 4; more
    /// fails to compile where it is used).
    const FREE_ROOTS: usize;
    /// The degree of the free monic part `Q'` of `Q`, `NQ - DF`.
    const FREE_DEN: usize;
    /// The lower coefficients of the monic target `T`: `[f64; 2 NQ + 1 - DF]`.
    type Target: Copy + core::fmt::Debug + PartialEq + AsRef<[f64]> + AsMut<[f64]>;
    /// A target of zeros (`T = s^deg T`), to fill in.
    fn zero_target() -> Self::Target;
}

impl<
        const N1: usize,
        const NQ: usize,
        const DF: usize,
        const N1DF: usize,
        const NQ1: usize,
        const R: usize,
        const NQF: usize,
        const NT: usize,
    > SquareSizes for Sizes<N1, NQ, DF>
where
    Const<N1>: DimNameAdd<Const<DF>, Output = Const<N1DF>>,
    Const<NQ>: DimNameAdd<U1, Output = Const<NQ1>>,
    Const<N1DF>: DimNameSub<Const<NQ1>, Output = Const<R>>,
    Const<NQ>: DimNameSub<Const<DF>, Output = Const<NQF>>,
    Const<NQF>: DimNameAdd<Const<NQ1>, Output = Const<NT>>,
{
    const FREE_ROOTS: usize = {
        assert!(R <= 4, "a square design has at most 4 free roots (Design::free)");
        assert!(
            N1 + NQ < MAX_LEN,
            "the closed loop of a square design has at most MAX_LEN - 1 = 23 as its degree"
        );
        R
    };
    const FREE_DEN: usize = NQF;
    type Target = [f64; NT];
    fn zero_target() -> [f64; NT] {
        [0.0; NT]
    }
}

/// A square pole-placement problem of the sizes of the types (see
/// [`SquareSizes`]): the unknowns in the order of [`Problem`] (`Q'`, `P`,
/// the free factor), `N1 + NQ` of them.
#[derive(Clone, Copy, Debug)]
pub struct SquareProblem<'a, const N1: usize, const NQ: usize, const DF: usize>
where
    Sizes<N1, NQ, DF>: SquareSizes,
{
    /// Plant numerator `N`, ascending (`deg N < N1`).
    pub num: &'a SVector<f64, N1>,
    /// Lower coefficients of the monic plant denominator `D`, ascending.
    pub den: &'a SVector<f64, N1>,
    /// Lower coefficients of the monic fixed factor `F`, ascending (`[0.0]`
    /// is `F = s`; `[]` is `F = 1`).
    pub fixed: &'a [f64; DF],
    /// Lower coefficients of the monic target `T`, ascending.
    pub target: &'a <Sizes<N1, NQ, DF> as SquareSizes>::Target,
    /// Loop sign.
    pub feedback: Feedback,
    /// Frequency used to normalise the system (rad/s; 1 for none).
    pub scale: f64,
}

impl<const N1: usize, const NQ: usize, const DF: usize> SquareProblem<'_, N1, NQ, DF>
where
    Sizes<N1, NQ, DF>: SquareSizes,
{
    /// The normalised Sylvester system `A x = b` (`s` replaced by
    /// `scale * s`), of the size the types give. Allocates nothing.
    pub fn system<const NS: usize>(&self) -> (SMatrix<f64, NS, NS>, SVector<f64, NS>)
    where
        Const<N1>: DimNameAdd<Const<NQ>, Output = Const<NS>>,
    {
        self.with_problem(assemble::<NS>)
    }

    /// The unknowns in original units and the 1-norm condition number of
    /// the normalised system. Allocates nothing.
    ///
    /// # Errors
    /// [`DesignError::Singular`] when the system is singular to working
    /// precision or its condition number exceeds `max_cond`.
    pub fn solve<const NS: usize>(&self, max_cond: f64) -> Result<(SVector<f64, NS>, f64), DesignError>
    where
        Const<N1>: DimNameAdd<Const<NQ>, Output = Const<NS>>,
    {
        // One completion of the polynomials for the assembly and the
        // unscaling (this runs at every step of an on-line redesign).
        self.with_problem(|p| {
            let (a, b) = assemble::<NS>(p);
            let sol = solve_fixed(&a, &b).ok_or(DesignError::Singular { cond: f64::INFINITY })?;
            if !(sol.cond <= max_cond) {
                return Err(DesignError::Singular { cond: sol.cond });
            }
            let mut x = sol.x;
            for (j, v) in x.iter_mut().enumerate() {
                *v = p.unscale(j, *v);
            }
            Ok((x, sol.cond))
        })
    }

    /// The same problem as the general [`Problem`] (monic polynomials
    /// completed), whose shape is this one's by the types.
    pub fn with_problem<T>(&self, f: impl FnOnce(&Problem<'_>) -> T) -> T {
        let mut den = [0.0; MAX_LEN];
        den[..N1].copy_from_slice(self.den.as_slice());
        den[N1] = 1.0;
        let mut fixed = [0.0; MAX_LEN];
        fixed[..DF].copy_from_slice(self.fixed);
        fixed[DF] = 1.0;
        let t = self.target.as_ref();
        let mut target = [0.0; MAX_LEN];
        target[..t.len()].copy_from_slice(t);
        target[t.len()] = 1.0;
        f(&Problem {
            num: self.num.as_slice(),
            den: &den[..=N1],
            fixed: &fixed[..=DF],
            free_den_degree: <Sizes<N1, NQ, DF> as SquareSizes>::FREE_DEN,
            num_degree: NQ,
            target: &target[..=t.len()],
            free_roots: <Sizes<N1, NQ, DF> as SquareSizes>::FREE_ROOTS,
            feedback: self.feedback,
            scale: self.scale,
        })
    }
}

/// The normalised system of `p`, whose shape is `NS x NS` by the types of
/// the [`SquareProblem`] that made it.
fn assemble<const NS: usize>(p: &Problem<'_>) -> (SMatrix<f64, NS, NS>, SVector<f64, NS>) {
    let mut a = SMatrix::<f64, NS, NS>::zeros();
    let mut b = SVector::<f64, NS>::zeros();
    p.fill(
        Shape { rows: NS, cols: NS },
        &mut |i, j, v| a[(i, j)] = v,
        &mut |i, v| b[i] = v,
    );
    (a, b)
}

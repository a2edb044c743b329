//! Square pole placement whose sizes are types; [`SquareSizes`] documents
//! the sizes' arithmetic.

use nalgebra::{Const, DimNameAdd, SMatrix, SVector};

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
/// these hold with at most 4 free roots and `N1 + NQ <= 23`, for every
/// `N1 = 1..=20` and `DF = 0..=4` (a list, `square!`), so a
/// [`SquareProblem`] of sizes that do not fit does not compile, and its
/// solve checks no shape at run time. The compiler's first line says so in
/// these words ("the sizes `Sizes<2, 3, 1>` do not make a square
/// pole-placement design", with the rule in a note: `#[diagnostic::on_unimplemented]`);
/// a type-level derivation of the sizes (nalgebra's `DimNameSub`) led with
/// typenum's `UTerm: PrivateSub<...>` instead:
///
/// ```compile_fail,E0277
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
#[diagnostic::on_unimplemented(
    message = "the sizes `{Self}` do not make a square pole-placement design",
    label = "not a square design: `Sizes<N1, NQ, DF>` needs DF <= NQ <= N1 + DF - 1",
    note = "a plant of order N1 with a compensator of order NQ whose denominator holds a fixed factor of degree DF \
            (1: integral action) is square when R = N1 + DF - NQ - 1 free roots is 0 to 4, and N1 + NQ <= 23; \
            for integral action (DF = 1) take NQ from N1 - 4 to N1 (PolePlacementDesigner::<N1, N1> has R = 0)"
)]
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

/// Implements [`SquareSizes`] for each size given (`R = N1 + DF - NQ - 1`
/// free roots, `deg T = 2 NQ + 1 - DF`).
macro_rules! square {
    ($(($n1:literal, $nq:literal, $df:literal)),* $(,)?) => {$(
        impl SquareSizes for Sizes<$n1, $nq, $df> {
            const FREE_ROOTS: usize = $n1 + $df - $nq - 1;
            const FREE_DEN: usize = $nq - $df;
            type Target = [f64; 2 * $nq + 1 - $df];
            fn zero_target() -> Self::Target {
                [0.0; 2 * $nq + 1 - $df]
            }
        }
    )*};
}

// Every square size with N1 = 1..=20, DF = 0..=4, at most 4 free roots and a
// closed loop of degree at most MAX_LEN - 1 = 23 (N1 + NQ <= 23): listed, not
// derived by type-level arithmetic, so that a size outside the list fails on
// `SquareSizes` itself, whose message says why (`#[diagnostic::on_unimplemented]`).
square![
    (1, 0, 0),
    (1, 1, 1),
    (1, 2, 2),
    (1, 3, 3),
    (1, 4, 4),
    (2, 0, 0),
    (2, 1, 0),
    (2, 1, 1),
    (2, 2, 1),
    (2, 2, 2),
    (2, 3, 2),
    (2, 3, 3),
    (2, 4, 3),
    (2, 4, 4),
    (2, 5, 4),
    (3, 0, 0),
    (3, 1, 0),
    (3, 2, 0),
    (3, 1, 1),
    (3, 2, 1),
    (3, 3, 1),
    (3, 2, 2),
    (3, 3, 2),
    (3, 4, 2),
    (3, 3, 3),
    (3, 4, 3),
    (3, 5, 3),
    (3, 4, 4),
    (3, 5, 4),
    (3, 6, 4),
    (4, 0, 0),
    (4, 1, 0),
    (4, 2, 0),
    (4, 3, 0),
    (4, 1, 1),
    (4, 2, 1),
    (4, 3, 1),
    (4, 4, 1),
    (4, 2, 2),
    (4, 3, 2),
    (4, 4, 2),
    (4, 5, 2),
    (4, 3, 3),
    (4, 4, 3),
    (4, 5, 3),
    (4, 6, 3),
    (4, 4, 4),
    (4, 5, 4),
    (4, 6, 4),
    (4, 7, 4),
    (5, 0, 0),
    (5, 1, 0),
    (5, 2, 0),
    (5, 3, 0),
    (5, 4, 0),
    (5, 1, 1),
    (5, 2, 1),
    (5, 3, 1),
    (5, 4, 1),
    (5, 5, 1),
    (5, 2, 2),
    (5, 3, 2),
    (5, 4, 2),
    (5, 5, 2),
    (5, 6, 2),
    (5, 3, 3),
    (5, 4, 3),
    (5, 5, 3),
    (5, 6, 3),
    (5, 7, 3),
    (5, 4, 4),
    (5, 5, 4),
    (5, 6, 4),
    (5, 7, 4),
    (5, 8, 4),
    (6, 1, 0),
    (6, 2, 0),
    (6, 3, 0),
    (6, 4, 0),
    (6, 5, 0),
    (6, 2, 1),
    (6, 3, 1),
    (6, 4, 1),
    (6, 5, 1),
    (6, 6, 1),
    (6, 3, 2),
    (6, 4, 2),
    (6, 5, 2),
    (6, 6, 2),
    (6, 7, 2),
    (6, 4, 3),
    (6, 5, 3),
    (6, 6, 3),
    (6, 7, 3),
    (6, 8, 3),
    (6, 5, 4),
    (6, 6, 4),
    (6, 7, 4),
    (6, 8, 4),
    (6, 9, 4),
    (7, 2, 0),
    (7, 3, 0),
    (7, 4, 0),
    (7, 5, 0),
    (7, 6, 0),
    (7, 3, 1),
    (7, 4, 1),
    (7, 5, 1),
    (7, 6, 1),
    (7, 7, 1),
    (7, 4, 2),
    (7, 5, 2),
    (7, 6, 2),
    (7, 7, 2),
    (7, 8, 2),
    (7, 5, 3),
    (7, 6, 3),
    (7, 7, 3),
    (7, 8, 3),
    (7, 9, 3),
    (7, 6, 4),
    (7, 7, 4),
    (7, 8, 4),
    (7, 9, 4),
    (7, 10, 4),
    (8, 3, 0),
    (8, 4, 0),
    (8, 5, 0),
    (8, 6, 0),
    (8, 7, 0),
    (8, 4, 1),
    (8, 5, 1),
    (8, 6, 1),
    (8, 7, 1),
    (8, 8, 1),
    (8, 5, 2),
    (8, 6, 2),
    (8, 7, 2),
    (8, 8, 2),
    (8, 9, 2),
    (8, 6, 3),
    (8, 7, 3),
    (8, 8, 3),
    (8, 9, 3),
    (8, 10, 3),
    (8, 7, 4),
    (8, 8, 4),
    (8, 9, 4),
    (8, 10, 4),
    (8, 11, 4),
    (9, 4, 0),
    (9, 5, 0),
    (9, 6, 0),
    (9, 7, 0),
    (9, 8, 0),
    (9, 5, 1),
    (9, 6, 1),
    (9, 7, 1),
    (9, 8, 1),
    (9, 9, 1),
    (9, 6, 2),
    (9, 7, 2),
    (9, 8, 2),
    (9, 9, 2),
    (9, 10, 2),
    (9, 7, 3),
    (9, 8, 3),
    (9, 9, 3),
    (9, 10, 3),
    (9, 11, 3),
    (9, 8, 4),
    (9, 9, 4),
    (9, 10, 4),
    (9, 11, 4),
    (9, 12, 4),
    (10, 5, 0),
    (10, 6, 0),
    (10, 7, 0),
    (10, 8, 0),
    (10, 9, 0),
    (10, 6, 1),
    (10, 7, 1),
    (10, 8, 1),
    (10, 9, 1),
    (10, 10, 1),
    (10, 7, 2),
    (10, 8, 2),
    (10, 9, 2),
    (10, 10, 2),
    (10, 11, 2),
    (10, 8, 3),
    (10, 9, 3),
    (10, 10, 3),
    (10, 11, 3),
    (10, 12, 3),
    (10, 9, 4),
    (10, 10, 4),
    (10, 11, 4),
    (10, 12, 4),
    (10, 13, 4),
    (11, 6, 0),
    (11, 7, 0),
    (11, 8, 0),
    (11, 9, 0),
    (11, 10, 0),
    (11, 7, 1),
    (11, 8, 1),
    (11, 9, 1),
    (11, 10, 1),
    (11, 11, 1),
    (11, 8, 2),
    (11, 9, 2),
    (11, 10, 2),
    (11, 11, 2),
    (11, 12, 2),
    (11, 9, 3),
    (11, 10, 3),
    (11, 11, 3),
    (11, 12, 3),
    (11, 10, 4),
    (11, 11, 4),
    (11, 12, 4),
    (12, 7, 0),
    (12, 8, 0),
    (12, 9, 0),
    (12, 10, 0),
    (12, 11, 0),
    (12, 8, 1),
    (12, 9, 1),
    (12, 10, 1),
    (12, 11, 1),
    (12, 9, 2),
    (12, 10, 2),
    (12, 11, 2),
    (12, 10, 3),
    (12, 11, 3),
    (12, 11, 4),
    (13, 8, 0),
    (13, 9, 0),
    (13, 10, 0),
    (13, 9, 1),
    (13, 10, 1),
    (13, 10, 2),
    (14, 9, 0),
];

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

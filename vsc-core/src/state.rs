//! Fixed-size state vectors, and the stacking of block states by type-level
//! dimension arithmetic.
//!
//! Every block of a closed loop (plant, actuator, sensor, controller) names
//! its state as an associated type implementing [`StateVector`], in practice
//! an `SVector<f64, N>` (`SVector<f64, 0>` for a block without states). Its
//! dimension is also carried as a type, `Const<N>`, so that the closed loop
//! can compute the size of the stacked state `[plant; actuator; sensor;
//! controller]` at compile time with nalgebra's typenum-backed
//! [`DimNameAdd`](nalgebra::DimNameAdd): a loop whose parts do not add up to
//! its state vector does not compile, and no index into it can be out of
//! range.
//!
//! ```
//! use nalgebra::{Const, DimNameAdd, DimNameSum, SVector};
//! use vsc_core::state::StateVector;
//! // The sum of a 3-state and a 2-state block, computed by the compiler.
//! type Five = DimNameSum<<SVector<f64, 3> as StateVector>::Dim, Const<2>>;
//! let x: nalgebra::OVector<f64, Five> = SVector::<f64, 5>::zeros();
//! assert_eq!(<SVector<f64, 5> as StateVector>::DIM, 5);
//! # let _ = x;
//! ```

use core::fmt::Debug;
use core::ops::{Add, Sub};
use nalgebra::{Const, DimName, SVector};

use crate::scalar::Real;

/// A real state vector of fixed size, `Copy` and on the stack.
///
/// Implemented for `SVector<T, N>` of every `N` and every [`Real`] `T`
/// (`f64`, `f32`, [`Lanes`](crate::scalar::Lanes)); the integrators and the
/// closed loop only need these operations. A loop's blocks share one
/// scalar.
pub trait StateVector: Copy + Debug + PartialEq + Add<Output = Self> + Sub<Output = Self> {
    /// The scalar of the entries.
    type Scalar: Real;
    /// The dimension as a type (`Const<N>`), for type-level stacking.
    type Dim: DimName;
    /// The dimension as a number.
    const DIM: usize;
    /// The zero vector.
    fn zeros() -> Self;
    /// Every entry times `k`.
    fn scale(self, k: Self::Scalar) -> Self;
    /// The entries.
    fn as_slice(&self) -> &[Self::Scalar];
    /// The entries, mutable.
    fn as_mut_slice(&mut self) -> &mut [Self::Scalar];
    /// A vector from the first [`Self::DIM`] entries of `s`.
    ///
    /// # Panics
    /// If `s` is shorter than [`Self::DIM`]; the closed loop only calls it
    /// on sub-slices whose length the type-level stacking guarantees.
    fn from_slice(s: &[Self::Scalar]) -> Self;
}

impl<T: Real, const N: usize> StateVector for SVector<T, N> {
    type Scalar = T;
    type Dim = Const<N>;
    const DIM: usize = N;

    #[inline(always)]
    fn zeros() -> Self {
        SVector::zeros()
    }

    #[inline(always)]
    fn scale(self, k: T) -> Self {
        self * k
    }

    #[inline(always)]
    fn as_slice(&self) -> &[T] {
        nalgebra::Matrix::as_slice(self)
    }

    #[inline(always)]
    fn as_mut_slice(&mut self) -> &mut [T] {
        nalgebra::Matrix::as_mut_slice(self)
    }

    #[inline(always)]
    fn from_slice(s: &[T]) -> Self {
        let s = &s[..N];
        SVector::from_fn(|i, _| s[i])
    }
}

/// Copies `part` into `out` at `offset` (a helper of the stacked layouts).
#[inline(always)]
pub(crate) fn put<V: StateVector>(out: &mut [V::Scalar], offset: usize, part: &V) {
    out[offset..offset + V::DIM].copy_from_slice(part.as_slice());
}

/// Reads the part of type `V` at `offset`.
#[inline(always)]
pub(crate) fn take<V: StateVector>(x: &[V::Scalar], offset: usize) -> V {
    V::from_slice(&x[offset..offset + V::DIM])
}

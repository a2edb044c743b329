//! Levant's robust exact differentiator of order `n = K - 1`, 1 to 3 (Levant,
//! "Higher-order sliding modes, differentiation and output-feedback
//! control", Int. J. Control 76(9-10), 2003, eq. 7), as a block and as a
//! sensor of the loop.
//!
//! For a signal `f` whose `n`-th derivative is Lipschitz with constant `L`
//! (`|f^(n+1)| <= L`), the recursive form
//!
//! ```text
//! z0' = v0,       v0      = -l_n     L^(1/(n+1)) |z0 - f|^(n/(n+1))         sign(z0 - f)      + z1
//! z1' = v1,       v1      = -l_(n-1) L^(1/n)     |z1 - v0|^((n-1)/n)        sign(z1 - v0)     + z2
//! ...
//! z_(n-1)' = v_(n-1), v_(n-1) = -l_1 L^(1/2)     |z_(n-1) - v_(n-2)|^(1/2)  sign(...)         + z_n
//! z_n' = -l_0 L sign(z_n - v_(n-1))
//! ```
//!
//! gives `z_i = f^(i)` exactly after a finite transient (Levant's Theorem
//! 5). With measurement noise bounded by `eps` the error is
//! `|z_i - f^(i)| <= mu_i L^(i/(n+1)) eps^((n+1-i)/(n+1))`, and sampled
//! with period `tau` it is `mu_i L tau^(n+1-i)`: the best a differentiator
//! of a signal of that class can do (`vsc-laws/tests/suite/differentiator.rs`
//! holds the block to both).
//!
//! Symbols: `f` the signal (any unit `U`), `z_i` the estimate of
//! `f^(i)` (`U / s^i`), `L` the Lipschitz constant of `f^(n)` (`U / s^(n+1)`),
//! `l_j` the gains, Levant's `l_0 .. l_5 = 1.1, 1.5, 2, 3, 5, 8` by default
//! (valid for `n <= 5`).
//!
//! **Orders.** Orders 1 to 3 are held to the theorem by the tests (the
//! fitted noise exponents are within 0.02 of `(n+1-i)/(n+1)`; after the
//! transient the errors fall with the step). Higher orders are refused
//! until tests hold them too.
//!
//! **Rounding is noise.** In `f64` the first estimate tracks `f` to its
//! rounding, `~1e-16 |f|`, and that is a noise `eps` like any other: the
//! last estimate of order 3 has a floor `mu_3 L^(3/4) eps^(1/4)`, about
//! `2e-3` for `|f| ~ 2e3` and `L = 2`, that no smaller step lowers. Keep
//! the signal near the origin (differentiate an error, not a position of
//! a thousand units) where the last estimate matters.
//!
//! The right-hand side is discontinuous: integrate it with a fixed step
//! (Euler at the sampling period is Levant's discretisation, and what the
//! accuracy `mu_i L tau^(n+1-i)` is stated for).

use nalgebra::SVector;
use vsc_core::blocks::Sensor;
use vsc_core::scalar::Real;

/// Levant's gains `l_0 .. l_5` (2003, section 4).
pub const LEVANT_GAINS: [f64; 6] = [1.1, 1.5, 2.0, 3.0, 5.0, 8.0];

/// Why a differentiator cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DifferentiatorError {
    /// The order is outside 1 ..= 3 (`K` outside 2 ..= 4; see the module docs).
    Order {
        /// The number of states `K` asked for.
        states: usize,
    },
    /// The Lipschitz constant is not finite and positive.
    Lipschitz {
        /// The value given.
        value: f64,
    },
    /// A gain is not finite and positive.
    Gain {
        /// Which gain `l_j`.
        index: usize,
        /// The value given.
        value: f64,
    },
}

impl core::fmt::Display for DifferentiatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Order { states } => write!(
                f,
                "a differentiator of {states} states: the order K - 1 must be 1, 2 or 3"
            ),
            Self::Lipschitz { value } => write!(f, "lipschitz = {value:?}: must be finite and > 0"),
            Self::Gain { index, value } => write!(f, "gain l_{index} = {value:?}: must be finite and > 0"),
        }
    }
}

/// Levant's differentiator with `K` states `z_0 .. z_(K-1)`, of order
/// `n = K - 1` (see the module docs); its rates are evaluated in any scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Levant<const K: usize> {
    /// `L^(1/(n+1-j)) l_(n-j)`: the gain of the `j`-th row, precomputed.
    row_gain: [f64; K],
    /// `(n - j) / (n + 1 - j)`: the exponent of the `j`-th row (0 for the last).
    power: [f64; K],
    /// The Lipschitz constant `L`.
    lipschitz: f64,
}

impl<const K: usize> Levant<K> {
    /// The differentiator of order `K - 1` (1 to 3) for signals whose `(K-1)`-th
    /// derivative has Lipschitz constant `lipschitz`, with Levant's gains.
    ///
    /// # Errors
    /// [`DifferentiatorError`] for `K` outside 2 ..= 4 or a bad constant.
    pub fn new(lipschitz: f64) -> Result<Self, DifferentiatorError> {
        let mut gains = [0.0; K];
        if K >= 2 && K <= LEVANT_GAINS.len() {
            gains.copy_from_slice(&LEVANT_GAINS[..K]);
        }
        Self::with_gains(lipschitz, gains)
    }

    /// As [`Levant::new`] with the gains `l_0 .. l_(K-1)` given.
    ///
    /// # Errors
    /// As [`Levant::new`], and [`DifferentiatorError::Gain`].
    pub fn with_gains(lipschitz: f64, gains: [f64; K]) -> Result<Self, DifferentiatorError> {
        if !(2..=4).contains(&K) {
            return Err(DifferentiatorError::Order { states: K });
        }
        if !(lipschitz.is_finite() && lipschitz > 0.0) {
            return Err(DifferentiatorError::Lipschitz { value: lipschitz });
        }
        if let Some((index, &value)) = gains
            .iter()
            .enumerate()
            .find(|(_, g)| !(g.is_finite() && **g > 0.0))
        {
            return Err(DifferentiatorError::Gain { index, value });
        }
        let n = (K - 1) as f64;
        let mut row_gain = [0.0; K];
        let mut power = [0.0; K];
        for j in 0..K {
            // Row j is the (n - j)-th order sub-differentiator: L^(1/(n+1-j)), l_(n-j).
            let m = n - j as f64;
            row_gain[j] = num_traits::Float::powf(lipschitz, 1.0 / (m + 1.0)) * gains[K - 1 - j];
            power[j] = m / (m + 1.0);
        }
        Ok(Self {
            row_gain,
            power,
            lipschitz,
        })
    }
}

impl<const K: usize> Levant<K> {
    /// The Lipschitz constant `L` the block was built for.
    pub fn lipschitz(&self) -> f64 {
        self.lipschitz
    }

    /// The rates `z'` for the estimates `z` and the measured signal `f`, in
    /// any scalar (each lane its own signal).
    #[inline]
    pub fn rates<T: Real>(&self, z: &SVector<T, K>, f: T) -> SVector<T, K> {
        let mut out = SVector::<T, K>::zeros();
        let mut reference = f;
        for j in 0..K {
            let e = z[j] - reference;
            let s = sign(e);
            let term = if j + 1 < K {
                -constant::<T>(self.row_gain[j]) * e.abs().powf(constant(self.power[j])) * s + z[j + 1]
            } else {
                -constant::<T>(self.row_gain[j]) * s
            };
            out[j] = term;
            reference = term;
        }
        out
    }
}

#[inline(always)]
fn constant<T: Real>(v: f64) -> T {
    T::from_lanes(|_| v)
}

#[inline(always)]
fn sign<T: Real>(x: T) -> T {
    let one = T::one();
    T::select(x.gt(T::zero()), one, T::select(x.lt(T::zero()), -one, T::zero()))
}

/// A plant in phase-variable form measured through a differentiator: the
/// plant's `K` states are `f, f', ..., f^(K-1)` of its first, and the sensor
/// reads only the first and reports the differentiator's estimates of all
/// `K` (the controller never sees the other states).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DifferentiatorSensor<const K: usize> {
    /// The differentiator.
    pub differentiator: Levant<K>,
}

impl<const K: usize> Sensor for DifferentiatorSensor<K> {
    type State = SVector<f64, K>;
    type Input = SVector<f64, K>;
    type Output = SVector<f64, K>;

    #[inline]
    fn output(&self, z: &SVector<f64, K>, _input: &SVector<f64, K>) -> SVector<f64, K> {
        *z
    }

    #[inline]
    fn derivative(&self, z: &SVector<f64, K>, input: &SVector<f64, K>) -> SVector<f64, K> {
        self.differentiator.rates(z, input[0])
    }
}

//! The standard characteristic-polynomial shapes (see [the design
//! module](super#prototypes)): ITAE, Butterworth, binomial.

use alloc::vec;
use alloc::vec::Vec;
use nalgebra::Complex;
use num_traits::Float;

use super::DesignError;
use crate::poly::Polynomial;

/// A standard characteristic-polynomial shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Prototype {
    /// ITAE-optimal for a step input, orders 1 to 8.
    Itae(usize),
    /// Butterworth, any order >= 1.
    Butterworth(usize),
    /// Binomial `(s + wn)^n`, any order >= 1.
    Binomial(usize),
}

const ITAE: [&[f64]; 8] = [
    &[1.0, 1.0],
    &[1.0, 1.4, 1.0],
    &[1.0, 1.75, 2.15, 1.0],
    &[1.0, 2.1, 3.4, 2.7, 1.0],
    &[1.0, 2.8, 5.0, 5.5, 3.4, 1.0],
    &[1.0, 3.25, 6.60, 8.60, 7.45, 3.95, 1.0],
    &[1.0, 4.475, 10.42, 15.08, 15.54, 10.64, 4.58, 1.0],
    &[1.0, 5.20, 12.80, 21.60, 25.75, 22.20, 13.30, 5.15, 1.0],
];

impl Prototype {
    /// Order of the polynomial.
    pub fn order(&self) -> usize {
        match *self {
            Prototype::Itae(n) | Prototype::Butterworth(n) | Prototype::Binomial(n) => n,
        }
    }

    /// The monic polynomial for natural frequency `wn` (rad/s).
    ///
    /// # Errors
    /// [`DesignError::PrototypeOrder`] or [`DesignError::BadFrequency`].
    pub fn polynomial(&self, wn: f64) -> Result<Polynomial, DesignError> {
        if !(wn.is_finite() && wn > 0.0) {
            return Err(DesignError::BadFrequency { wn });
        }
        let n = self.order();
        match *self {
            Prototype::Itae(n) => {
                let row = ITAE
                    .get(n.wrapping_sub(1))
                    .ok_or(DesignError::PrototypeOrder { order: n })?;
                Ok(Polynomial::from_descending(row)
                    .scale_variable(1.0 / wn)
                    .scale(Float::powi(wn, n as i32)))
            }
            Prototype::Butterworth(n) if n >= 1 => {
                let roots: Vec<Complex<f64>> = (0..n)
                    .map(|k| {
                        let ang =
                            core::f64::consts::PI * (2.0 * k as f64 + n as f64 + 1.0) / (2.0 * n as f64);
                        Complex::new(wn * Float::cos(ang), wn * Float::sin(ang))
                    })
                    .collect();
                Ok(Polynomial::from_roots(&roots))
            }
            Prototype::Binomial(n) if n >= 1 => Ok(Polynomial::from_real_roots(&vec![-wn; n])),
            _ => Err(DesignError::PrototypeOrder { order: n }),
        }
    }

    /// The polynomial for `wn = 1` as descending coefficients.
    pub fn normalised(&self) -> Result<Vec<f64>, DesignError> {
        let p = self.polynomial(1.0)?;
        Ok(p.coeffs().iter().rev().copied().collect())
    }
}

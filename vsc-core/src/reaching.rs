//! The reaching-law contract.
//!
//! A reaching law prescribes the sliding variable's rate,
//! `sigma' = r(sigma)`, channel by channel; for the Lyapunov function
//! `V = sigma^2 / 2` (paper eq. 9) it must satisfy `sigma r(sigma) < 0` for
//! `sigma != 0` outside its boundary layer (paper eq. 10).

use crate::scalar::Real;

/// A reaching law `sigma' = r(sigma)` for one channel, in the scalar `T`
/// (`f64` by default; a law of several runs in [`Lanes`](crate::scalar::Lanes)
/// switches each lane on its own).
pub trait ReachingLaw<T: Real = f64> {
    /// The prescribed rate `r(sigma)`.
    fn rate(&self, sigma: T) -> T;

    /// Advances internal states over one control step `h` (s), for laws
    /// with memory such as super-twisting. Nothing by default.
    fn update(&mut self, _sigma: T, _h: f64) {}

    /// Resets internal states.
    fn reset(&mut self) {}

    /// The half-width `eps` of the law's boundary layer, where its rate is
    /// linear (or smooth) in `sigma` about 0: `Some(eps)` for a law with a
    /// layer, `None` (the default) for one without. Outside it the law
    /// switches (its rate is constant there), so the linearisation of its
    /// loop about such a state is that of another loop (the open one), and
    /// [`crate::frozen::linearize_in_layer`] refuses it.
    fn layer_width(&self) -> Option<f64> {
        None
    }
}

impl<T: Real, L: ReachingLaw<T> + ?Sized> ReachingLaw<T> for &mut L {
    fn rate(&self, sigma: T) -> T {
        (**self).rate(sigma)
    }
    fn layer_width(&self) -> Option<f64> {
        (**self).layer_width()
    }
    fn update(&mut self, sigma: T, h: f64) {
        (**self).update(sigma, h)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
}

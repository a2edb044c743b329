//! The reaching-law contract.
//!
//! A reaching law prescribes the sliding variable's rate,
//! `sigma' = r(sigma)`, channel by channel; for the Lyapunov function
//! `V = sigma^2 / 2` (paper eq. 9) it must satisfy `sigma r(sigma) < 0` for
//! `sigma != 0` outside its boundary layer (paper eq. 10).

/// A reaching law `sigma' = r(sigma)` for one channel.
pub trait ReachingLaw {
    /// The prescribed rate `r(sigma)`.
    fn rate(&self, sigma: f64) -> f64;

    /// Advances internal states over one control step `h` (s), for laws
    /// with memory such as super-twisting. Nothing by default.
    fn update(&mut self, _sigma: f64, _h: f64) {}

    /// Resets internal states.
    fn reset(&mut self) {}
}

impl<T: ReachingLaw + ?Sized> ReachingLaw for &mut T {
    fn rate(&self, sigma: f64) -> f64 {
        (**self).rate(sigma)
    }
    fn update(&mut self, sigma: f64, h: f64) {
        (**self).update(sigma, h)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
}

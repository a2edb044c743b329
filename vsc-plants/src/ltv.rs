//! Linear time-varying regular-form plants from a coefficient schedule.
//!
//! [`ScheduledPlant`] wraps any closure `t -> RegularModel` (a table lookup
//! such as [`crate::table::UniformSeries::eval`], an analytic law, ...) and a
//! disturbance closure into a [`RegularForm`] plant. What happens outside a
//! table's range is the table's business: the tables of this crate clamp
//! (hold their end values).

use nalgebra::SVector;
use vsc_core::plant::{RegularForm, RegularModel};

/// A regular-form plant whose model is a function of time.
#[derive(Clone, Debug)]
pub struct ScheduledPlant<F, D> {
    /// `t -> model`.
    pub schedule: F,
    /// `t -> (F1, F2)`.
    pub disturbance: D,
}

/// The disturbance closure type of an undisturbed plant.
pub type NoDisturbance<const N1: usize, const M: usize> = fn(f64) -> (SVector<f64, N1>, SVector<f64, M>);

impl<F, const N1: usize, const M: usize> ScheduledPlant<F, NoDisturbance<N1, M>>
where
    F: Fn(f64) -> RegularModel<N1, M>,
{
    /// An undisturbed scheduled plant.
    pub fn undisturbed(schedule: F) -> Self {
        Self {
            schedule,
            disturbance: |_| (SVector::zeros(), SVector::zeros()),
        }
    }
}

impl<F, D, const N1: usize, const M: usize> RegularForm<N1, M> for ScheduledPlant<F, D>
where
    F: Fn(f64) -> RegularModel<N1, M>,
    D: Fn(f64) -> (SVector<f64, N1>, SVector<f64, M>),
{
    #[inline]
    fn model(&self, t: f64) -> RegularModel<N1, M> {
        (self.schedule)(t)
    }
    #[inline]
    fn disturbance(&self, t: f64) -> (SVector<f64, N1>, SVector<f64, M>) {
        (self.disturbance)(t)
    }
}

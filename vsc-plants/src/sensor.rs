//! Sensors: a second-order measurement lag (the rate gyro of the paper's
//! eq. 17), and a full-state sensor that reads one channel through it.
//!
//! ```text
//!     y / u = wn^2 / (s^2 + 2 zeta wn s + wn^2),   state [y, y']
//! ```
//!
//! with unit steady-state gain; `wn` in rad/s. [`ChannelSensor`] measures a
//! whole plant state, perfectly except channel `K`, which it reads through a
//! scalar sensor: the launch vehicle's autopilot reads `v_z` and `theta`
//! directly and `q` through the gyro.

use vsc_core::blocks::Sensor;
use vsc_core::nalgebra::SVector;

use crate::PlantError;

/// A second-order sensor `y / u = wn^2 / (s^2 + 2 zeta wn s + wn^2)` (the
/// rate gyro of the paper's eq. 17 has `wn = 80 pi rad/s`, `zeta = 0.25`),
/// with state `[y, y']`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderSensor {
    wn: f64,
    zeta: f64,
    wn2: f64,
    two_zeta_wn: f64,
}

impl SecondOrderSensor {
    /// A sensor of natural frequency `wn` (rad/s) and damping `zeta`.
    ///
    /// # Errors
    /// [`PlantError::Field`] for `wn` or `zeta` not finite and > 0.
    pub fn new(wn: f64, zeta: f64) -> Result<Self, PlantError> {
        for (field, v) in [("wn", wn), ("zeta", zeta)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlantError::Field {
                    field,
                    value: v,
                    allowed: "a finite number > 0",
                });
            }
        }
        Ok(Self {
            wn,
            zeta,
            wn2: wn * wn,
            two_zeta_wn: 2.0 * zeta * wn,
        })
    }

    /// The rate gyro of the paper's eq. 17: `(80 pi)^2 / (s^2 + 40 pi s + (80 pi)^2)`.
    pub fn paper_gyro() -> Self {
        let wn = 80.0 * core::f64::consts::PI;
        Self {
            wn,
            zeta: 0.25,
            wn2: wn * wn,
            two_zeta_wn: 0.5 * wn,
        }
    }

    /// Natural frequency, rad/s.
    pub fn wn(&self) -> f64 {
        self.wn
    }

    /// Damping ratio.
    pub fn zeta(&self) -> f64 {
        self.zeta
    }

    /// `[y', y'']` for state `[y, y']` and measured input `u`.
    #[inline(always)]
    pub fn derivative(&self, y: f64, ydot: f64, u: f64) -> [f64; 2] {
        [ydot, self.wn2 * (u - y) - self.two_zeta_wn * ydot]
    }
}

impl Sensor for SecondOrderSensor {
    type State = SVector<f64, 2>;
    type Input = SVector<f64, 1>;
    type Output = SVector<f64, 1>;

    #[inline(always)]
    fn output(&self, x: &SVector<f64, 2>, _input: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(x[0])
    }

    #[inline(always)]
    fn derivative(&self, x: &SVector<f64, 2>, input: &SVector<f64, 1>) -> SVector<f64, 2> {
        SVector::<f64, 2>::from(SecondOrderSensor::derivative(self, x[0], x[1], input[0]))
    }
}

/// Measures an `N`-state plant perfectly except channel `K`, which it reads
/// through the scalar sensor `S` (whose states are this sensor's).
/// `K >= N` does not compile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelSensor<S, const N: usize, const K: usize> {
    /// The sensor of channel `K`.
    pub sensor: S,
}

impl<S, const N: usize, const K: usize> ChannelSensor<S, N, K> {
    const IN_RANGE: () = assert!(K < N, "ChannelSensor: channel K must be below the plant's size N");

    /// Channel `K` of an `N`-state plant through `sensor`.
    pub fn new(sensor: S) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::IN_RANGE;
        Self { sensor }
    }
}

impl<S, const N: usize, const K: usize> Sensor for ChannelSensor<S, N, K>
where
    S: Sensor<Input = SVector<f64, 1>, Output = SVector<f64, 1>>,
{
    type State = S::State;
    type Input = SVector<f64, N>;
    type Output = SVector<f64, N>;

    #[inline(always)]
    fn output(&self, x: &S::State, input: &SVector<f64, N>) -> SVector<f64, N> {
        let mut y = *input;
        y[K] = self.sensor.output(x, &SVector::<f64, 1>::new(input[K]))[0];
        y
    }

    #[inline(always)]
    fn derivative(&self, x: &S::State, input: &SVector<f64, N>) -> S::State {
        self.sensor.derivative(x, &SVector::<f64, 1>::new(input[K]))
    }
}

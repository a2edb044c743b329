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
//!
//! Both are generic over the scalar `T` of the loop (`f64` by default; the
//! gyros of several runs go into [`Lanes`] with [`SecondOrderSensor::pack`]).

use vsc_core::blocks::Sensor;
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::{convert, Lanes, Real};

use crate::PlantError;

/// A second-order sensor `y / u = wn^2 / (s^2 + 2 zeta wn s + wn^2)` (the
/// rate gyro of the paper's eq. 17 has `wn = 80 pi rad/s`, `zeta = 0.25`),
/// with state `[y, y']`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderSensor<T = f64> {
    wn: T,
    zeta: T,
    wn2: T,
    two_zeta_wn: T,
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

    /// The modulus of its fastest mode, rad/s ([`fastest_rate`]): what an
    /// explicit integrator's step must resolve.
    pub fn fastest_rate(&self) -> f64 {
        fastest_rate(self.wn, self.zeta)
    }

    /// The sensors of `L` runs in the lanes of one (lane `i` is `each[i]`,
    /// bit for bit).
    pub fn pack<const L: usize>(each: [&Self; L]) -> SecondOrderSensor<Lanes<L>> {
        let lanes = |f: fn(&Self) -> f64| Lanes::from_lanes(|i| f(each[i]));
        SecondOrderSensor {
            wn: lanes(|s| s.wn),
            zeta: lanes(|s| s.zeta),
            wn2: lanes(|s| s.wn2),
            two_zeta_wn: lanes(|s| s.two_zeta_wn),
        }
    }
}

impl<T: Real> SecondOrderSensor<T> {
    /// The same sensor in another scalar (`f32`, say), each parameter
    /// rounded once.
    pub fn to_scalar<U: Real>(&self) -> SecondOrderSensor<U> {
        let c = convert::<T, U>;
        SecondOrderSensor {
            wn: c(self.wn),
            zeta: c(self.zeta),
            wn2: c(self.wn2),
            two_zeta_wn: c(self.two_zeta_wn),
        }
    }

    /// `[y', y'']` for state `[y, y']` and measured input `u`.
    #[inline(always)]
    pub fn derivative(&self, y: T, ydot: T, u: T) -> [T; 2] {
        [ydot, self.wn2 * (u - y) - self.two_zeta_wn * ydot]
    }
}

impl<T: Real> Sensor for SecondOrderSensor<T> {
    type State = SVector<T, 2>;
    type Input = SVector<T, 1>;
    type Output = SVector<T, 1>;

    #[inline(always)]
    fn output(&self, x: &SVector<T, 2>, _input: &SVector<T, 1>) -> SVector<T, 1> {
        SVector::<T, 1>::new(x[0])
    }

    #[inline(always)]
    fn derivative(&self, x: &SVector<T, 2>, input: &SVector<T, 1>) -> SVector<T, 2> {
        SVector::<T, 2>::from(SecondOrderSensor::derivative(self, x[0], x[1], input[0]))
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

impl<S, T: Real, const N: usize, const K: usize> Sensor for ChannelSensor<S, N, K>
where
    S: Sensor<Input = SVector<T, 1>, Output = SVector<T, 1>>,
{
    type State = S::State;
    type Input = SVector<T, N>;
    type Output = SVector<T, N>;

    #[inline(always)]
    fn output(&self, x: &S::State, input: &SVector<T, N>) -> SVector<T, N> {
        let mut y = *input;
        y[K] = self.sensor.output(x, &SVector::<T, 1>::new(input[K]))[0];
        y
    }

    #[inline(always)]
    fn derivative(&self, x: &S::State, input: &SVector<T, N>) -> S::State {
        self.sensor.derivative(x, &SVector::<T, 1>::new(input[K]))
    }
}

/// The modulus of the fastest mode of `s^2 + 2 zeta wn s + wn^2`, rad/s:
/// `wn` when underdamped or critically damped (`zeta <= 1`), else the fast
/// real root `wn (zeta + sqrt(zeta^2 - 1))` (`9.9 wn` at `zeta = 5`).
pub fn fastest_rate(wn: f64, zeta: f64) -> f64 {
    if zeta <= 1.0 {
        wn
    } else {
        wn * (zeta + (zeta * zeta - 1.0).sqrt())
    }
}

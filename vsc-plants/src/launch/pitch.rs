//! The pitch plane: the truth plant, and the design models of the two
//! autopilots with the reference in their coordinates.
//!
//! # Truth (spec section 5)
//! ```text
//!     v_z'   = Z_v v_z + Z_q q + Z_theta theta + Z_delta delta + c + f11
//!     q'     = M_vz v_z + M_q q + M_delta delta + f12
//!     theta' = q
//! ```
//! state `(v_z, q, theta)` (m/s, rad/s, rad), input `delta` (rad), the
//! coefficients of a (possibly dispersed) flight and the unmatched
//! disturbances `f11` (m/s^2) and `f12` (rad/s^2): [`PitchPlane`], a
//! [`Plant`] whose servo and gyro are separate blocks of the loop.
//!
//! # Design models
//! - [`PitchModel`]: the same equations without disturbances as a
//!   [`LinearPlant`], from the flight the autopilot knows (the nominal);
//!   behind the servo model it gives the dynamic manifold's servo-augmented
//!   regular form [`ServoAugmented`](vsc_core::plant::ServoAugmented),
//!   `x1 = (v_z, q, theta)`, `x2 = delta`, `u = delta_c`, read in
//!   [`ServoAttitude`] coordinates. [`PitchRateModel`] (without `theta`) is
//!   the plant of the rejected rate reading ([`ServoRate`] coordinates).
//! - [`AttitudeRateModel`]: the conventional manifold's regular form
//!   `x1 = (v_z, theta)`, `x2 = q`, `u = delta` (the servo ignored), read in
//!   [`AttitudeRate`] coordinates. Regular form has no input in the `x1`
//!   equation, so the `Z_delta delta` term of `v_z'` is left out of this
//!   model; the conventional manifold `q_e + K theta_e` does not contain
//!   `v_z`, so its law does not depend on that term.
//!
//! [`PitchReference`] gives the pitch program as the [`Setpoint`] of a
//! design model in its coordinates. The measurement `y = (v_z, q_m, theta)`
//! is the gyro's [`ChannelSensor`](crate::sensor::ChannelSensor) on `q`.

use vsc_core::controller::Coordinates;
use vsc_core::manifold::{Reference, Setpoint};
use vsc_core::nalgebra::{Matrix1, Matrix2, Matrix3, SVector, Vector1, Vector2, Vector3};
use vsc_core::plant::{LinearModel, LinearPlant, Plant, RegularForm, RegularModel};
use vsc_core::scalar::{each, Element, Lanes, Real};
use vsc_core::table::UniformSeries;

use super::nominal::{Command, Nominal, PitchCoefficients};
use crate::signal::{Signal, SignalLanes};

/// The pitch equations without disturbances in matrix form: the blocks
/// `(A, B, c)` of `x' = A x + B delta + c` for the state `(v_z, q, theta)`
/// and frozen coefficients, in any scalar. Every design model below is read
/// from these blocks; the truth's [`pitch_rates`] are the same sums in the
/// order that keeps a short chain of dependent additions (a test holds
/// them equal).
#[inline(always)]
pub fn pitch_blocks<T: Real>(c: &PitchCoefficients<T>) -> (Matrix3<T>, Vector3<T>, Vector3<T>) {
    let (zero, one) = (T::zero(), T::one());
    (
        Matrix3::new(c.zv, c.zq, c.ztheta, c.mvz, c.mq, zero, zero, one, zero),
        Vector3::new(c.zdelta, c.mdelta, zero),
        Vector3::new(c.c, zero, zero),
    )
}

/// The entries of [`pitch_blocks`]' `A` and `B` that are zero by
/// construction (`A[1][2]`, `A[2][0]`, `A[2][2]`, `B[2]`): declared to a
/// closed-form designer of the servo-augmented [`PitchModel`], whose `A11`
/// and `A12` these are, so that its design plant's transfer function leaves
/// their products out
/// ([`siso_transfer3_zeros`](vsc_core::linalg::siso_transfer3_zeros)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PitchZeros;

impl vsc_core::linalg::Zeros3 for PitchZeros {
    const A: [[bool; 3]; 3] = [[false, false, false], [false, false, true], [true, false, true]];
    const B: [bool; 3] = [false, false, true];
}

/// The truth pitch plane at one instant, in the scalar `T` (`f64` by
/// default; [`Lanes`] for the truths of several runs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PitchSample<T = f64> {
    /// The truth coefficients.
    pub coeffs: PitchCoefficients<T>,
    /// `f11`, m/s^2.
    pub f11: T,
    /// `f12`, rad/s^2.
    pub f12: T,
}

/// The truth equations (see the module docs), written once for every
/// scalar: the rates of `(v_z, q, theta)` at state `x` and servo angle
/// `delta` under the sample `s`.
#[inline(always)]
pub fn pitch_rates<T: Real>(s: &PitchSample<T>, x: &SVector<T, 3>, delta: T) -> SVector<T, 3> {
    let c = &s.coeffs;
    let (vz, q, th) = (x[0], x[1], x[2]);
    // Sums in pairs: a short chain of dependent additions per stage.
    SVector::<T, 3>::new(
        (c.zv * vz + c.zq * q) + (c.ztheta * th + c.zdelta * delta) + (c.c + s.f11),
        (c.mvz * vz + c.mq * q) + (c.mdelta * delta + s.f12),
        q,
    )
}

/// The truth pitch plane of a flight with unmatched disturbances (see the
/// module docs).
#[derive(Clone, Copy, Debug)]
pub struct PitchPlane<'a> {
    /// The flight whose coefficients drive the plant.
    pub flight: &'a Nominal,
    /// The disturbance of the `v_z` equation, m/s^2.
    pub f11: Signal,
    /// The disturbance of the `q` equation, rad/s^2.
    pub f12: Signal,
}

impl Plant for PitchPlane<'_> {
    type State = SVector<f64, 3>;
    type Input = SVector<f64, 1>;
    type Sample = PitchSample;

    #[inline(always)]
    fn sample(&self, t: f64) -> PitchSample {
        PitchSample {
            coeffs: self.flight.coefficients(t),
            f11: self.f11.at(t),
            f12: self.f12.at(t),
        }
    }

    #[inline(always)]
    fn derivative(&self, s: &PitchSample, x: &SVector<f64, 3>, u: &SVector<f64, 1>) -> SVector<f64, 3> {
        pitch_rates(s, x, u[0])
    }
}

impl<'a> PitchPlane<'a> {
    /// The same plane with its state and input in the scalar `T` (dual
    /// numbers for exact frozen Jacobians, say): its sample is this plane's
    /// in `f64`, each value taken into `T` once ([`Real::from_f64`]).
    pub fn to_scalar<T: Real>(self) -> PitchPlaneIn<'a, T> {
        PitchPlaneIn {
            plane: self,
            scalar: core::marker::PhantomData,
        }
    }
}

/// A [`PitchPlane`] whose state and input are in the scalar `T`
/// ([`PitchPlane::to_scalar`]); its derivative is [`pitch_rates`] in `T`.
#[derive(Clone, Copy, Debug)]
pub struct PitchPlaneIn<'a, T> {
    /// The plane in `f64`.
    pub plane: PitchPlane<'a>,
    scalar: core::marker::PhantomData<fn() -> T>,
}

impl<T: Real> Plant for PitchPlaneIn<'_, T> {
    type State = SVector<T, 3>;
    type Input = SVector<T, 1>;
    type Sample = PitchSample<T>;

    #[inline(always)]
    fn sample(&self, t: f64) -> PitchSample<T> {
        let s = self.plane.sample(t);
        PitchSample {
            coeffs: s.coeffs.cast(),
            f11: T::from_f64(s.f11),
            f12: T::from_f64(s.f12),
        }
    }

    #[inline(always)]
    fn derivative(&self, s: &PitchSample<T>, x: &SVector<T, 3>, u: &SVector<T, 1>) -> SVector<T, 3> {
        pitch_rates(s, x, u[0])
    }
}

/// The truth pitch planes of `L` runs in the lanes of one state: lane `i`
/// flies `flights()[i]` with the disturbances `f11()[i]`, `f12()[i]`, bit
/// for bit as a [`PitchPlane`] of those would. When the flights share one
/// coefficient grid (a campaign's truths do), their tables are packed into
/// one of lanes, looked up once for all; otherwise each lane looks up its
/// own. The disturbances are packed too ([`SignalLanes`]). All is packed
/// once, by [`PitchPlanes::pack`], so the fields are read-only.
#[derive(Clone, Debug)]
pub struct PitchPlanes<'a, const L: usize> {
    /// The flight of each lane ([`PitchPlanes::flights`]).
    flights: [&'a Nominal; L],
    /// The `v_z` disturbances of the lanes, m/s^2, packed
    /// ([`PitchPlanes::f11`]).
    f11: SignalLanes<L>,
    /// The `q` disturbances of the lanes, rad/s^2, packed.
    f12: SignalLanes<L>,
    /// The flights' coefficient tables in lanes, when they share a grid.
    table: Option<UniformSeries<PitchCoefficients<Lanes<L>>>>,
}

impl<'a, const L: usize> PitchPlanes<'a, L> {
    /// The planes of `each` run in the lanes (allocates the packed table).
    pub fn pack(each: [&PitchPlane<'a>; L]) -> Self {
        let flights = each.map(|p| p.flight);
        let first = flights[0].coefficient_table();
        let shared = flights.iter().all(|f| {
            let t = f.coefficient_table();
            t.t0() == first.t0() && t.dt() == first.dt() && t.samples().len() == first.samples().len()
        });
        let table = shared
            .then(|| {
                let samples = (0..first.samples().len())
                    .map(|k| {
                        PitchCoefficients::gather(&core::array::from_fn(|i| {
                            flights[i].coefficient_table().samples()[k]
                        }))
                    })
                    .collect();
                UniformSeries::new(first.t0(), first.dt(), samples).ok()
            })
            .flatten();
        Self {
            flights,
            f11: SignalLanes::pack(each.map(|p| p.f11)),
            f12: SignalLanes::pack(each.map(|p| p.f12)),
            table,
        }
    }

    /// The flight of each lane.
    pub fn flights(&self) -> &[&'a Nominal; L] {
        &self.flights
    }

    /// The `v_z` disturbance of each lane, m/s^2.
    pub fn f11(&self) -> &[Signal; L] {
        self.f11.signals()
    }

    /// The `q` disturbance of each lane, rad/s^2.
    pub fn f12(&self) -> &[Signal; L] {
        self.f12.signals()
    }

    /// Whether the lanes look their coefficients up in one packed table.
    pub fn is_packed(&self) -> bool {
        self.table.is_some()
    }
}

impl<const L: usize> Plant for PitchPlanes<'_, L> {
    type State = SVector<Lanes<L>, 3>;
    type Input = SVector<Lanes<L>, 1>;
    type Sample = PitchSample<Lanes<L>>;

    #[inline(always)]
    fn sample(&self, t: f64) -> PitchSample<Lanes<L>> {
        let coeffs = match &self.table {
            Some(table) => table.eval(t),
            None => PitchCoefficients::gather(&each(|i| self.flights[i].coefficients(t))),
        };
        PitchSample {
            coeffs,
            f11: Lanes(self.f11.at(t)),
            f12: Lanes(self.f12.at(t)),
        }
    }

    #[inline(always)]
    fn derivative(
        &self,
        s: &PitchSample<Lanes<L>>,
        x: &SVector<Lanes<L>, 3>,
        u: &SVector<Lanes<L>, 1>,
    ) -> SVector<Lanes<L>, 3> {
        pitch_rates(s, x, u[0])
    }
}

/// The pitch plane of a flight as a linear model, `x = (v_z, q, theta)`,
/// input `delta` (no disturbances: what the autopilot knows).
#[derive(Clone, Copy, Debug)]
pub struct PitchModel<'a> {
    /// The flight whose coefficients the model uses.
    pub flight: &'a Nominal,
}

/// In any element scalar: the nominal's coefficients are looked up in
/// `f64` and rounded once into `E` (`f32` on an on-board computer).
impl<E: Element> LinearPlant<3, 1, E> for PitchModel<'_> {
    #[inline(always)]
    fn linear(&self, t: f64) -> LinearModel<3, 1, E> {
        let (a, b, c) = pitch_blocks(&self.flight.coefficients(t).cast::<E>());
        LinearModel { a, b, c }
    }
}

/// The pitch plane without the attitude, `x = (v_z, q)`, input `delta`: the
/// plant `q/delta` of the rejected rate reading of the dynamic manifold
/// (the `Z_theta theta + c` terms of `v_z'` are left out with `theta`).
#[derive(Clone, Copy, Debug)]
pub struct PitchRateModel<'a> {
    /// The flight whose coefficients the model uses.
    pub flight: &'a Nominal,
}

impl<E: Element> LinearPlant<2, 1, E> for PitchRateModel<'_> {
    #[inline(always)]
    fn linear(&self, t: f64) -> LinearModel<2, 1, E> {
        // The (v_z, q) rows and columns of the pitch blocks.
        let (a, b, _) = pitch_blocks(&self.flight.coefficients(t).cast::<E>());
        LinearModel {
            a: a.fixed_view::<2, 2>(0, 0).into_owned(),
            b: b.fixed_rows::<2>(0).into_owned(),
            c: Vector2::zeros(),
        }
    }
}

/// The attitude-rate regular form of the pitch plane, `x1 = (v_z, theta)`,
/// `x2 = q`, `u = delta` (see the module docs for the term left out).
#[derive(Clone, Copy, Debug)]
pub struct AttitudeRateModel<'a> {
    /// The flight whose coefficients the model uses.
    pub flight: &'a Nominal,
}

impl<E: Element> RegularForm<2, 1, E> for AttitudeRateModel<'_> {
    #[inline(always)]
    fn model(&self, t: f64) -> RegularModel<2, 1, E> {
        // The pitch blocks with the states reordered to x1 = (v_z, theta),
        // x2 = q (index 0, 2 and 1 of (v_z, q, theta)); the q row's input
        // M_delta is the regular form's B2, the v_z row's Z_delta left out.
        let (a, b, c) = pitch_blocks(&self.flight.coefficients(t).cast::<E>());
        let x1 = [0, 2];
        RegularModel {
            a11: Matrix2::from_fn(|i, j| a[(x1[i], x1[j])]),
            a12: Vector2::from_fn(|i, _| a[(x1[i], 1)]),
            a21: Vector2::from_fn(|j, _| a[(1, x1[j])]).transpose(),
            a22: Matrix1::new(a[(1, 1)]),
            b2: Matrix1::new(b[1]),
            c1: Vector2::from_fn(|i, _| c[x1[i]]),
            c2: Vector1::new(c[1]),
        }
    }
}

/// The dynamic manifold's servo-augmented coordinates of the measured
/// `y = (v_z, q_m, theta)`: `x1 = y`, `x2 = delta` (the servo position).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServoAttitude;

impl<T: Real> Coordinates<3, 1, T> for ServoAttitude {
    type Measurement = SVector<T, 3>;
    type Applied = SVector<T, 1>;
    #[inline(always)]
    fn regular(&self, y: &SVector<T, 3>, applied: &SVector<T, 1>) -> (SVector<T, 3>, SVector<T, 1>) {
        (*y, *applied)
    }
}

/// The rejected rate reading's coordinates: `x1 = (v_z, q_m)`, `x2 = delta`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServoRate;

impl<T: Real> Coordinates<2, 1, T> for ServoRate {
    type Measurement = SVector<T, 3>;
    type Applied = SVector<T, 1>;
    #[inline(always)]
    fn regular(&self, y: &SVector<T, 3>, applied: &SVector<T, 1>) -> (SVector<T, 2>, SVector<T, 1>) {
        (Vector2::new(y[0], y[1]), *applied)
    }
}

/// The conventional manifold's attitude-rate coordinates: `x1 = (v_z,
/// theta)`, `x2 = q_m`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AttitudeRate;

impl<T: Real> Coordinates<2, 1, T> for AttitudeRate {
    type Measurement = SVector<T, 3>;
    type Applied = SVector<T, 1>;
    #[inline(always)]
    fn regular(&self, y: &SVector<T, 3>, _applied: &SVector<T, 1>) -> (SVector<T, 2>, SVector<T, 1>) {
        (Vector2::new(y[0], y[2]), Vector1::new(y[1]))
    }
}

/// The pitch program of a flight (`theta_c`, `q_c`, `q_c'`) as the reference
/// of a design model in coordinates `K` ([`ServoAttitude`], [`ServoRate`]
/// or [`AttitudeRate`]); `v_z` and `delta` have no reference (zero). Its
/// sample is the [`Command`] at the instant.
#[derive(Clone, Copy, Debug)]
pub struct PitchReference<'a, K> {
    /// The flight whose program is tracked.
    pub flight: &'a Nominal,
    /// The coordinates of the design model.
    pub coordinates: K,
}

impl<'a, K> PitchReference<'a, K> {
    /// The program of `flight` in coordinates `coordinates`.
    pub fn new(flight: &'a Nominal, coordinates: K) -> Self {
        Self { flight, coordinates }
    }
}

impl<T: Real> Reference<3, 1, T> for PitchReference<'_, ServoAttitude> {
    type Sample = Command;
    #[inline(always)]
    fn sample(&self, t: f64) -> Command {
        self.flight.command(t)
    }
    #[inline(always)]
    fn setpoint(&self, c: &Command) -> Setpoint<3, 1, T> {
        let (zero, v) = (T::zero(), T::from_f64);
        Setpoint {
            x1: Vector3::new(zero, v(c.q), v(c.theta)),
            x1_dot: Vector3::new(zero, v(c.qdot), v(c.q)),
            x2: Vector1::zeros(),
            x2_dot: Vector1::zeros(),
        }
    }
}

impl<T: Real> Reference<2, 1, T> for PitchReference<'_, ServoRate> {
    type Sample = Command;
    #[inline(always)]
    fn sample(&self, t: f64) -> Command {
        self.flight.command(t)
    }
    #[inline(always)]
    fn setpoint(&self, c: &Command) -> Setpoint<2, 1, T> {
        let (zero, v) = (T::zero(), T::from_f64);
        Setpoint {
            x1: Vector2::new(zero, v(c.q)),
            x1_dot: Vector2::new(zero, v(c.qdot)),
            x2: Vector1::zeros(),
            x2_dot: Vector1::zeros(),
        }
    }
}

impl<T: Real> Reference<2, 1, T> for PitchReference<'_, AttitudeRate> {
    type Sample = Command;
    #[inline(always)]
    fn sample(&self, t: f64) -> Command {
        self.flight.command(t)
    }
    #[inline(always)]
    fn setpoint(&self, c: &Command) -> Setpoint<2, 1, T> {
        let (zero, v) = (T::zero(), T::from_f64);
        Setpoint {
            x1: Vector2::new(zero, v(c.theta)),
            x1_dot: Vector2::new(zero, v(c.q)),
            x2: Vector1::new(v(c.q)),
            x2_dot: Vector1::new(v(c.qdot)),
        }
    }
}

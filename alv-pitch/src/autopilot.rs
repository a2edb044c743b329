//! The two autopilots of the study, composed from the framework: a design
//! model, a manifold and a reaching law in a
//! [`SmcController`].
//!
//! # CSM (the paper's eq. 18-20)
//!
//! ```text
//!     theta_e = theta_c - theta,   q_e = q_c - q_m,   S = q_e + K theta_e          (eq. 18)
//!     delta_c = (1/M_delta) [ q_c' + K q_e - M_vz v_z - M_q q_m + rho sat(S/eps) ]  (eq. 20)
//! ```
//!
//! `K` in 1/s, `rho` in rad/s^2, `eps` in rad/s, angles in rad. `q_m` is the
//! gyro's measurement. With the servo ignored, `S' = -rho sat(S/eps) - f12`:
//! `f12` enters the same equation as `delta`, so a CSM whose `rho` exceeds
//! `|f12|` rejects it; `f11` is cancelled in `S` through the measured `v_z`
//! but drives `v_z` (the angle of attack), which no manifold of this form
//! contains.
//!
//! In the framework: the design model [`AttitudeRateModel`] (`x1 = (v_z,
//! theta)`, `x2 = q`, `u = delta`), the [`RegularManifold`]
//! `sigma = S1 (x1 - x1d) + (x2 - x2d)` with `S1 = [0, K]` (so
//! `sigma = -S`: the framework's errors are state minus reference, the
//! paper's reference minus state; the outputs report the paper's `S`), and
//! [`Saturation`] with `rho`, `eps`: `u = G^{-1} (r(sigma) - drift)` with
//! `G = M_delta` is eq. 20.
//!
//! # DSM (the paper's eq. 21-25)
//!
//! ```text
//!     Im = delta + W(s) e,   W(s) = (a1 s^2 + a2 s + a3) / (s^2 + b2 s)          (eq. 21, 22)
//! ```
//!
//! with `e = theta_c - theta` (reading "attitude"). `W` is redesigned at
//! every control step by pole placement on the frozen plant
//! `G = theta/delta = N/D` of the three-state model, so that
//! `D (s^2 + b2 s) - N (a1 s^2 + a2 s + a3) = ITAE_4(wn) (s + p)` (eq. 23-24,
//! with the free pole `p`). `W e` is realised in controllable canonical
//! form with states `z1' = z2`, `z2' = -b2 z2 + e`,
//! `W e = a1 e + a3 z1 + (a2 - a1 b2) z2`. The control is
//!
//! ```text
//!     (a) delta_c = -rho sat(Im/eps)                                              (eq. 25)
//!     (b) delta_c = delta - tau_s d(W e)/dt - rho sat(Im/eps)                     (eq. 13)
//! ```
//!
//! `rho`, `eps` in rad, `tau_s` the servo time constant in s; in (b)
//! `d(W e)/dt = a1 e' + a3 z2 + (a2 - a1 b2)(e - b2 z2)`, `e' = q_c - q_m`.
//! The rejected reading "rate_all_poles" uses `e = q_c - q_m`, the two-state
//! plant `q/delta` and all four poles at ITAE-4.
//!
//! In the framework: the design model is the servo-augmented pitch plane
//! ([`ServoAugmented`] of [`PitchModel`] with the nominal `tau_s`: `x1 = (v_z,
//! q, theta)`, `x2 = delta`, `u = delta_c`), the [`DynamicManifold`] with
//! output `h = (0, 0, 1)` and the [`ClosedFormDesigner`] (conditioning
//! tabulated every [`COND_TABLE_DT`] s), and [`Saturation`] with
//! `rho / tau_s`: since `G = d sigma'/du = 1/tau_s`, `u_disc = G^{-1} r =
//! -rho sat(Im/eps)` is the paper's switching term, and `u_eq = -G^{-1}
//! drift = delta - tau_s d(W e)/dt` the equivalent control of (b). Variant
//! (a) is the same controller without the equivalent control. The rejected
//! reading flies [`PitchRateModel`] with the general
//! [`PolePlacementDesigner`]; its `e'` comes from the design model,
//! `q_c' - (M_vz v_z + M_q q_m + M_delta delta)`.

use nalgebra::{Matrix1x2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use vsc_core::controller::SmcController;
use vsc_core::design::{DesignError, Prototype};
use vsc_core::linalg::{Output, OutputRow, StateOutput};
use vsc_core::onboard::OnBoard;
use vsc_core::plant::ServoAugmented;
use vsc_core::scalar::{Element, Real};
use vsc_laws::csm::RegularManifold;
use vsc_laws::dsm::{
    ClosedFormDesigner, DynamicManifold, ExactCondition, OnlineDesign, PolePlacementDesigner,
    TabulatedCondition,
};
use vsc_laws::reaching::Saturation;
use vsc_plants::launch::{
    AttitudeRate, AttitudeRateModel, Command, Nominal, PitchModel, PitchRateModel, PitchReference,
    PitchZeros, ServoAttitude, ServoRate,
};
use vsc_plants::sensor::{ChannelSensor, SecondOrderSensor};

use crate::error::InputError;
use crate::scenario::{Csm, Dsm, DsmVariant};

/// Which autopilot flies: the CSM or the DSM (`"csm"` or `"dsm"` in every
/// output and manifest, `--law` on the command line and `law` in Python,
/// the names the tool has always used). A *reaching law* is something else:
/// the framework's [`vsc_core::reaching::ReachingLaw`], one part of either
/// autopilot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Autopilot {
    /// Conventional sliding manifold.
    Csm,
    /// Dynamic sliding manifold.
    Dsm,
}

impl Autopilot {
    /// `"csm"` or `"dsm"`.
    pub fn name(&self) -> &'static str {
        match self {
            Autopilot::Csm => "csm",
            Autopilot::Dsm => "dsm",
        }
    }
}

/// The autopilot's former name: "law" named both the autopilot and its
/// reaching law.
#[deprecated(note = "renamed `Autopilot`: \"law\" named both the autopilot and its reaching law")]
pub type Law = Autopilot;

impl std::fmt::Display for Autopilot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The autopilots' measurement: `v_z` and `theta` directly, `q` through the
/// rate gyro (state index 1 of the pitch plane).
pub type Gyro = ChannelSensor<SecondOrderSensor, 3, 1>;

/// The CSM autopilot (eq. 18-20) designing in the element scalar `E`, its
/// signals in `T` (lanes of `E`, or `E` itself).
pub type CsmControllerOf<'a, E, T> = SmcController<
    AttitudeRateModel<'a>,
    AttitudeRate,
    RegularManifold<PitchReference<'a, AttitudeRate>, 2, 1, E>,
    Saturation<T>,
    2,
    1,
    T,
>;

/// The CSM autopilot (eq. 18-20), its signals in the scalar `T` (`f64`;
/// [`Lanes`](vsc_core::scalar::Lanes) in a campaign).
pub type CsmController<'a, T = f64> = CsmControllerOf<'a, f64, T>;

/// The DSM autopilot (eq. 21-25, attitude reading) designing in the
/// element scalar `E`, its signals in `T`.
pub type DsmControllerOf<'a, E, T> = SmcController<
    ServoAugmented<PitchModel<'a>, 1, E>,
    ServoAttitude,
    DynamicManifold<
        PitchReference<'a, ServoAttitude>,
        ClosedFormDesigner<TabulatedCondition, E, PitchZeros>,
        3,
        2,
        E,
        <T as AttitudeOutput<E>>::Output,
    >,
    Saturation<T>,
    3,
    1,
    T,
>;

/// The DSM autopilot (eq. 21-25), attitude reading.
pub type DsmController<'a, T = f64> = DsmControllerOf<'a, f64, T>;

/// The DSM of the rejected rate reading (rate error, all four poles at
/// ITAE-4, the general solver).
pub type RateDsmController<'a, T = f64> = SmcController<
    ServoAugmented<PitchRateModel<'a>, 1>,
    ServoRate,
    DynamicManifold<PitchReference<'a, ServoRate>, PolePlacementDesigner<2, 2>, 2, 2>,
    Saturation<T>,
    2,
    1,
    T,
>;

/// Spacing of the condition-number table of the closed-form design, s.
pub const COND_TABLE_DT: f64 = 1.0;

/// The CSM autopilot of `p`, designing on `nominal`.
pub fn csm<'a>(p: &Csm, nominal: &'a Nominal) -> CsmController<'a> {
    csm_in(p, nominal)
}

/// [`csm`] in the element scalar `E` (its gains rounded once).
fn csm_in<'a, E: Element>(p: &Csm, nominal: &'a Nominal) -> CsmControllerOf<'a, E, E> {
    let e = <E as Real>::from_f64;
    let manifold = RegularManifold::new(
        Matrix1x2::new(E::zero(), e(p.k)),
        PitchReference::new(nominal, AttitudeRate),
    );
    let law = Saturation {
        rho: e(p.rho),
        eps: e(p.eps),
    };
    SmcController::new(AttitudeRateModel { flight: nominal }, manifold, law).with_coordinates(AttitudeRate)
}

/// A prototype that cannot be built at `dsm.wn`, as bad input of that field.
pub(crate) fn bad_wn(p: &Dsm) -> impl Fn(DesignError) -> InputError + '_ {
    move |source| InputError::Design {
        context: format!("dsm.wn = {:?} gives no design prototype", p.wn),
        source,
    }
}

fn no_design(p: &Dsm) -> impl Fn(DesignError) -> InputError + '_ {
    move |source| InputError::Design {
        context: format!(
            "dsm: no instant of the flight gives a good design with dsm.wn = {:?} and dsm.max_cond = {:?}",
            p.wn, p.max_cond
        ),
        source,
    }
}

/// A servo time constant the design model refuses, as bad input of `servo.tau`.
fn bad_servo(tau: f64) -> impl Fn(vsc_core::plant::BadTimeConstant) -> InputError {
    move |_| InputError::field("servo.tau", tau, "a finite number > 0")
}

/// The design model of the DSM: the nominal pitch plane behind the servo
/// model of time constant `servo_tau`.
fn servo_augmented<P>(plant: P, servo_tau: f64) -> Result<ServoAugmented<P, 1>, InputError> {
    ServoAugmented::new(plant, [servo_tau]).map_err(bad_servo(servo_tau))
}

/// The design model of the attitude reading: the nominal pitch plane
/// behind the servo model.
///
/// # Errors
/// [`InputError`] for a servo time constant that is not valid.
pub fn attitude_model(
    nominal: &Nominal,
    servo_tau: f64,
) -> Result<ServoAugmented<PitchModel<'_>, 1>, InputError> {
    servo_augmented(PitchModel { flight: nominal }, servo_tau)
}

/// The design model of the rejected rate reading.
///
/// # Errors
/// As [`attitude_model`].
pub fn rate_model(
    nominal: &Nominal,
    servo_tau: f64,
) -> Result<ServoAugmented<PitchRateModel<'_>, 1>, InputError> {
    servo_augmented(PitchRateModel { flight: nominal }, servo_tau)
}

/// The attitude reading's designer with the exact condition number (the
/// flight tabulates it, see [`dsm`]).
///
/// # Errors
/// [`InputError`] for a bad `wn`.
pub fn attitude_designer(p: &Dsm) -> Result<ClosedFormDesigner<ExactCondition>, InputError> {
    ClosedFormDesigner::itae(Vector3::new(0.0, 0.0, 1.0), p.wn, p.max_cond).map_err(bad_wn(p))
}

/// The rejected rate reading's designer: all four poles at ITAE-4 by the
/// general Sylvester solver.
///
/// # Errors
/// [`InputError`] for a bad `wn`.
pub fn rate_designer(p: &Dsm) -> Result<PolePlacementDesigner<2, 2>, InputError> {
    let t4 = Prototype::Itae(4).polynomial(p.wn).map_err(bad_wn(p))?;
    PolePlacementDesigner::new(Vector2::new(0.0, 1.0), [0.0], t4.coeffs(), p.wn, p.max_cond)
        .map_err(bad_wn(p))
}

/// The reaching law of both DSM variants: `rho` (rad) acts through `G^{-1} = tau_s`.
fn dsm_law(p: &Dsm, servo_tau: f64) -> Saturation {
    Saturation {
        rho: p.rho / servo_tau,
        eps: p.eps,
    }
}

/// The DSM autopilot of `p` (attitude reading), designing on `nominal` with
/// the servo time constant `servo_tau`; the first design is the first good
/// one on the nominal grid.
///
/// # Errors
/// [`InputError`] for a bad `wn` or when no instant gives a good design.
pub fn dsm<'a>(p: &Dsm, servo_tau: f64, nominal: &'a Nominal) -> Result<DsmController<'a>, InputError> {
    dsm_in(p, servo_tau, nominal)
}

/// [`dsm`] in the element scalar `E`: the condition table is computed in
/// `f64` (on the ground), the design model, the designer's constants and
/// the reaching law rounded once into `E`, and the first design is the first good
/// one in `E` (for `f64` every rounding is the identity).
fn dsm_in<'a, E: Element + AttitudeOutput<E>>(
    p: &Dsm,
    servo_tau: f64,
    nominal: &'a Nominal,
) -> Result<DsmControllerOf<'a, E, E>, InputError> {
    let ground = attitude_model(nominal, servo_tau)?;
    let exact = attitude_designer(p)?;
    let table = exact
        .tabulate(&ground, 0.0, nominal.horizon(), COND_TABLE_DT)
        .map_err(bad_wn(p))?;
    let designer = exact
        .with_conditioning(table)
        .with_zeros::<PitchZeros>()
        .cast::<E>();
    let model = ground.cast::<E>();
    let manifold = DynamicManifold::first_good(
        Vector3::new(0.0, 0.0, 1.0).map(<E as Real>::from_f64),
        PitchReference::new(nominal, ServoAttitude),
        designer,
        &model,
        nominal.points().iter().map(|pt| pt.t),
    )
    .map_err(no_design(p))?
    // The attitude, theta = x1[2], known at compile time (the same row).
    .with_output(E::attitude())
    .map_err(|source| InputError::Design {
        context: "dsm: the attitude output".to_string(),
        source,
    })?;
    let law = dsm_law(p, servo_tau);
    let law = Saturation {
        rho: <E as Real>::from_f64(law.rho),
        eps: <E as Real>::from_f64(law.eps),
    };
    let c = SmcController::new(model, manifold, law).with_coordinates(ServoAttitude);
    Ok(match p.variant {
        DsmVariant::A => c.without_equivalent(),
        DsmVariant::B => c,
    })
}

/// The DSM of the rejected rate reading.
///
/// # Errors
/// As [`dsm`].
pub fn rate_dsm<'a>(
    p: &Dsm,
    servo_tau: f64,
    nominal: &'a Nominal,
) -> Result<RateDsmController<'a>, InputError> {
    let model = rate_model(nominal, servo_tau)?;
    let designer = rate_designer(p)?;
    let manifold = DynamicManifold::first_good(
        Vector2::new(0.0, 1.0),
        PitchReference::new(nominal, ServoRate),
        designer,
        &model,
        nominal.points().iter().map(|pt| pt.t),
    )
    .map_err(no_design(p))?;
    let c = SmcController::new(model, manifold, dsm_law(p, servo_tau)).with_coordinates(ServoRate);
    Ok(match p.variant {
        DsmVariant::A => c.without_equivalent(),
        DsmVariant::B => c,
    })
}

/// What the study reads from an autopilot for its outputs, beside the
/// framework's [`Controller`](vsc_core::controller::Controller) contract;
/// its signals in the scalar `T` (`f64`, or the lanes of a campaign).
pub trait PitchAutopilot<T: Real<Elem = f64> = f64>:
    vsc_core::controller::Controller<State: vsc_core::state::StateVector<Scalar = T>>
{
    /// The sliding variable of the last command, with the paper's sign
    /// (`S` of eq. 18 for the CSM, `Im` of eq. 21 for the DSM).
    fn sigma(&self) -> T;
    /// The half-width of the autopilot's boundary layer, in the units of sigma.
    fn boundary_layer(&self) -> f64;
    /// The design in force (in `f64`), if the autopilot has one.
    fn design(&self) -> Option<OnlineDesign<2>>;
    /// The pitch program in the controller's sample.
    fn command(sample: &Self::Sample) -> &Command;
}

/// An autopilot that can fly in the lanes of a campaign.
pub trait InLanes: PitchAutopilot {
    /// The same autopilot with its signals in the scalar `U`: its design
    /// model, manifold and the design in force are kept.
    type In<U: Real<Elem = f64> + AttitudeOutput<f64>>: PitchAutopilot<U, Sample = Self::Sample>;
    /// This autopilot with its signals in `U` (every lane the same gains).
    fn in_scalar<U: Real<Elem = f64> + AttitudeOutput<f64>>(self) -> Self::In<U>;
}

/// How the DSM reads its attitude output `theta = x1[2]` with its signals
/// in the scalar `Self`: as [`StateOutput<2>`], known at compile time, in
/// one lane (`f64`, the on-board `f32`, the dual numbers of the exact
/// Jacobians), and as the run-time row [`OutputRow`] `e_3` in a campaign's
/// lanes. Both give the same bits; the choice is the code's. The scalar
/// flight is 43 instructions a step cheaper with the constant row, but the
/// 8-lane loop 70 a flight-step dearer, its register allocation tipped
/// into spills (docs/performance.md).
pub trait AttitudeOutput<E: Element> {
    /// The output's representation.
    type Output: Output<3, E> + core::fmt::Debug + Clone;
    /// The attitude as that output.
    fn attitude() -> Self::Output;
}

macro_rules! state_attitude {
    ($($t:ty => $e:ty),*) => {$(
        impl AttitudeOutput<$e> for $t {
            type Output = StateOutput<2>;
            fn attitude() -> StateOutput<2> {
                StateOutput
            }
        }
    )*};
}
state_attitude!(f64 => f64, f32 => f32);

impl<const K: usize> AttitudeOutput<f64> for vsc_core::dual::Dual<K> {
    type Output = StateOutput<2>;
    fn attitude() -> StateOutput<2> {
        StateOutput
    }
}

impl<const L: usize> AttitudeOutput<f64> for vsc_core::scalar::Lanes<L> {
    type Output = OutputRow<3>;
    fn attitude() -> OutputRow<3> {
        OutputRow::new(Vector3::new(0.0, 0.0, 1.0))
    }
}

/// The one reaching law of the study's autopilots, in `U`.
fn law_in<T: Real<Elem = f64>, U: Real<Elem = f64>>(l: Saturation<T>) -> Saturation<U> {
    Saturation {
        rho: l.rho.lane(0),
        eps: l.eps.lane(0),
    }
    .splat()
}

macro_rules! pitch_law {
    ($ty:ident, $sign:expr, |$c:ident| $design:expr, |$s:ident| $lanes:expr) => {
        impl<'a, T: Real<Elem = f64> + AttitudeOutput<f64>> PitchAutopilot<T> for $ty<'a, T> {
            #[inline(always)]
            fn sigma(&self) -> T {
                self.last()
                    .map_or(T::zero(), |p| T::splat($sign) * p.sigma[0])
            }
            fn boundary_layer(&self) -> f64 {
                self.laws()[0].eps.lane(0)
            }
            fn design(&self) -> Option<OnlineDesign<2>> {
                let $c = self;
                $design
            }
            #[inline(always)]
            fn command(sample: &Self::Sample) -> &Command {
                sample
            }
        }

        impl<'a> InLanes for $ty<'a> {
            type In<U: Real<Elem = f64> + AttitudeOutput<f64>> = $ty<'a, U>;
            fn in_scalar<U: Real<Elem = f64> + AttitudeOutput<f64>>(self) -> $ty<'a, U> {
                let $s = self.with_laws(law_in);
                $lanes
            }
        }
    };
}

pitch_law!(CsmController, -1.0, |_c| None, |c| c);
pitch_law!(DsmController, 1.0, |c| Some(c.manifold.design), |c| {
    // The same row e_3, in the representation of U.
    c.map_manifold(|m| DynamicManifold {
        output: U::attitude(),
        reference: m.reference,
        designer: m.designer,
        design: m.design,
    })
});
pitch_law!(RateDsmController, 1.0, |c| Some(c.manifold.design), |c| c);

/// The CSM autopilot computing in `f32` on an on-board computer (see
/// [`OnBoard`]): the same autopilot as [`CsmController`], its gains and signals
/// rounded to `f32`.
pub type CsmOnBoard<'a> = OnBoard<CsmControllerOf<'a, f32, f32>>;

/// The DSM autopilot (attitude reading) computing in `f32` on an on-board
/// computer: its design model, on-line redesign, compensator and reaching law in
/// `f32`.
pub type DsmOnBoard<'a> = OnBoard<DsmControllerOf<'a, f32, f32>>;

/// [`csm`] on an `f32` on-board computer.
pub fn csm_on_board<'a>(p: &Csm, nominal: &'a Nominal) -> CsmOnBoard<'a> {
    OnBoard::new(csm_in(p, nominal))
}

/// [`dsm`] on an `f32` on-board computer: the condition table is computed
/// on the ground in `f64` (as the flight's is), everything of the flight in
/// `f32`; the first design is the first good one in `f32`.
///
/// # Errors
/// As [`dsm`].
pub fn dsm_on_board<'a>(p: &Dsm, servo_tau: f64, nominal: &'a Nominal) -> Result<DsmOnBoard<'a>, InputError> {
    dsm_in(p, servo_tau, nominal).map(OnBoard::new)
}

impl PitchAutopilot for CsmOnBoard<'_> {
    fn sigma(&self) -> f64 {
        self.inner.last().map_or(0.0, |p| -p.sigma[0].to_f64())
    }
    fn boundary_layer(&self) -> f64 {
        self.inner.laws()[0].eps.to_f64()
    }
    fn design(&self) -> Option<OnlineDesign<2>> {
        None
    }
    fn command(sample: &Command) -> &Command {
        sample
    }
}

impl PitchAutopilot for DsmOnBoard<'_> {
    fn sigma(&self) -> f64 {
        self.inner.last().map_or(0.0, |p| p.sigma[0].to_f64())
    }
    fn boundary_layer(&self) -> f64 {
        self.inner.laws()[0].eps.to_f64()
    }
    fn design(&self) -> Option<OnlineDesign<2>> {
        Some(self.inner.manifold.design.cast())
    }
    fn command(sample: &Command) -> &Command {
        sample
    }
}

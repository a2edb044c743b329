//! Frozen-time linear analysis of the autopilots along the flight: the
//! closed-loop poles and the stability margins of the loop broken at the
//! servo command, at each instant, with the framework's
//! [`vsc_core::frozen`] and [`vsc_core::margins`].
//!
//! # The frozen loop
//! At an instant `t` the truth pitch plane (the nominal vehicle), the servo
//! `1 / (tau s + 1)` without its rate limit, the rate gyro, the
//! compensator states `z` of the DSM and the law's boundary-layer gain are
//! frozen at `t` and linearised about the state on the reference: `v_z = 0`,
//! `q = q_c(t)`, `theta = theta_c(t)`, `delta = 0`, the gyro reading `q_c`
//! at rest, `z = 0`. There `theta_e = q_e = 0` and `sigma = 0` for both
//! laws, inside the boundary layer, where both laws are linear:
//!
//! ```text
//!     CSM:  delta_c = (1/M_delta) [ q_c' + K q_e - M_vz v_z - M_q q_m + (rho/eps) S ]
//!     DSM:  delta_c = delta - tau_s d(W e)/dt - (rho/eps) Im          (variant b)
//! ```
//!
//! (`rho/eps` in rad/s^2 per rad/s for the CSM, rad per rad for the DSM).
//! The disturbances and the reference are offsets of the affine loop and do
//! not change it. States, in order: `v_z` (m/s), `q` (rad/s), `theta` (rad),
//! `delta` (rad), the gyro's `q_m` (rad/s) and `q_m'` (rad/s^2), and for
//! the DSM `z1` (rad s^2), `z2` (rad s).
//!
//! # The broken loop
//! `L(s)` is the loop broken at the servo command `delta_c`: from the
//! command the servo receives back to the command the autopilot forms, with
//! the sign that makes the closed loop `1 / (1 + L)`
//! ([`FrozenLoop::loop_at_input`]). Its margins are those of python-control's
//! `stability_margins` and MATLAB's `margin`.
//!
//! # Honest limits
//! - Frozen-time analysis of a time-varying loop is a heuristic: it holds
//!   when the coefficients vary slowly against the loop's bandwidth.
//!   [`Frozen::slowness`] measures it: the larger relative rate of the
//!   plant's equations and of the control gains, over the crossover.
//! - Outside the boundary layer (`|sigma| >= eps`) the laws switch and are
//!   not linear; the servo's rate limit is left out.
//! - The loop is sampled (zero-order hold every `h` = 1 ms): the hold adds
//!   a delay of about `h / 2` that the continuous analysis does not hold;
//!   read it against the delay margin.

use nalgebra::SVector;
use vsc_core::dual::Dual;
use vsc_core::eigen::{eigenvector_condition, poles, Pole};
use vsc_core::feedback::FeedbackLoop;
use vsc_core::feedback::{LoopSample, LoopState};
use vsc_core::frozen::{linearize_exact, linearize_loop, FrozenLoop};
use vsc_core::margins::{margins, Margins};
use vsc_core::sim::ClosedLoop;
use vsc_core::state::StateVector;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::launch::{PitchPlaneIn, PitchSample};
use vsc_plants::sensor::ChannelSensor;

use crate::autopilot::{InLanes, PitchAutopilot};
use crate::error::{Allowed, InputError, Param, Refusal};
use crate::study::{Autopilot, Flight, PitchLoop, Study};
use crate::trace::Channel;

mod text;
pub use text::{csv, csv_header, csv_row, loop_json, CSV_COLUMNS, LOOP_JSON_KEYS};

/// Half the interval over which the coefficients' rate of change is
/// measured, s.
const RATE_DT: f64 = 0.5;

/// How the frozen matrices `A`, `B`, `K` are taken.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Jacobians {
    /// Central differences with their kink and jump checks
    /// ([`vsc_core::frozen::linearize`]): what the figures use.
    #[default]
    Differences,
    /// Dual numbers ([`vsc_core::frozen::linearize_exact`]): the loop flown
    /// once in `Dual<N + 1>`, exact to rounding.
    Exact,
}

/// The analysis at one instant.
#[derive(Clone, Debug)]
pub struct Frozen {
    /// The instant, s.
    pub t: f64,
    /// The law.
    pub law: Autopilot,
    /// The linear loop.
    pub frozen: FrozenLoop,
    /// The margins of the loop broken at the servo command.
    pub margins: Margins,
    /// The frozen closed-loop poles, by increasing natural frequency.
    pub poles: Vec<Pole>,
    /// The larger relative rate of change of the plant's equations, 1/s:
    /// the rows of `v_z'` and `q'` in `A`, the only rows whose coefficients
    /// vary with time (`theta' = q`, the servo's and the gyro's rows are
    /// constant, so the servo is not covered by this rate).
    pub plant_rate: f64,
    /// The relative rate of change of the control gains `K`, 1/s.
    pub gain_rate: f64,
    /// Whether the DSM's on-line design held (the design in force is not
    /// the one of this instant).
    pub design_held: bool,
    /// The condition number of the closed loop's eigenvector matrix: the
    /// poles move by at most this times `||dA||_2` (Bauer-Fike).
    pub eig_cond: f64,
}

impl Frozen {
    /// The slowness ratio: the larger of the two rates over the crossover
    /// frequency of the smallest phase margin (dimensionless; frozen-time
    /// analysis is meaningful for values well below 1). NaN without a gain
    /// crossover.
    pub fn slowness(&self) -> f64 {
        self.margins
            .phase_margin()
            .map_or(f64::NAN, |g| self.plant_rate.max(self.gain_rate) / g.w)
    }

    /// The least-damped pole (NaN damping counts as none).
    pub fn least_damped(&self) -> Option<&Pole> {
        self.poles
            .iter()
            .filter(|p| p.zeta.is_finite())
            .min_by(|a, b| a.zeta.total_cmp(&b.zeta))
    }
}

/// The names of the loop states of a law, with units, in the loop's order
/// (plant, servo, gyro, compensator). Those that are trace channels are
/// named by the trace's columns ([`Channel::column`]).
pub fn state_names(law: Autopilot) -> &'static [&'static str] {
    const fn col(c: Channel) -> &'static str {
        c.column(Autopilot::Csm)
    }
    const CSM: [&str; 6] = [
        col(Channel::Vz),
        col(Channel::Q),
        col(Channel::Theta),
        col(Channel::Delta),
        col(Channel::QM),
        "q_m_dot_rad_s2",
    ];
    const DSM: [&str; 8] = [
        CSM[0],
        CSM[1],
        CSM[2],
        CSM[3],
        CSM[4],
        CSM[5],
        "z1_rad_s2",
        "z2_rad_s",
    ];
    match law {
        Autopilot::Csm => &CSM,
        Autopilot::Dsm => &DSM,
    }
}

/// Relative rate of change of the rows `rows` of `m`, between the loops at
/// `t - dt` and `t + dt`: the largest `|row(t+dt) - row(t-dt)| / (2 dt |row(t)|)`.
fn row_rate(
    m: impl Fn(&FrozenLoop) -> &nalgebra::DMatrix<f64>,
    at: &FrozenLoop,
    before: &FrozenLoop,
    after: &FrozenLoop,
    rows: std::ops::Range<usize>,
) -> f64 {
    let dt = after.t - before.t;
    let (m0, m1, m2) = (m(at), m(before), m(after));
    rows.filter_map(|i| {
        let n = m0.row(i).norm();
        (n > 0.0 && dt > 0.0).then(|| (m2.row(i) - m1.row(i)).norm() / (dt * n))
    })
    .fold(0.0, f64::max)
}

/// The pitch loops of a law `C` with `N` states, as this module analyses
/// them.
trait Analysed<C: PitchAutopilot, const N: usize>:
    ClosedLoop<
        State = SVector<f64, N>,
        Control = SVector<f64, 1>,
        Sample = LoopSample<PitchSample, C::Sample>,
    > + Clone
{
}

impl<T, C: PitchAutopilot, const N: usize> Analysed<C, N> for T where
    T: ClosedLoop<
            State = SVector<f64, N>,
            Control = SVector<f64, 1>,
            Sample = LoopSample<PitchSample, C::Sample>,
        > + Clone
{
}

/// The pitch loop of a law `C` with `N` states in dual numbers of `K = N + 1`
/// partials, as [`Jacobians::Exact`] linearises it.
type DualLoop<'a, C, const K: usize> =
    crate::flight::LanesLoop<PitchPlaneIn<'a, Dual<K>>, Dual<K>, <C as InLanes>::In<Dual<K>>>;

/// The loops [`Jacobians::Exact`] linearises: `PitchLoop<C>` in `Dual<K>`.
trait DualAnalysed<const N: usize, const K: usize>:
    ClosedLoop<State = SVector<Dual<K>, N>, Control = SVector<Dual<K>, 1>> + Clone
{
}

impl<T, const N: usize, const K: usize> DualAnalysed<N, K> for T where
    T: ClosedLoop<State = SVector<Dual<K>, N>, Control = SVector<Dual<K>, 1>> + Clone
{
}

/// `sys` with its signals in `Dual<K>` (the design in force kept).
fn in_duals<'a, C, const K: usize>(sys: &PitchLoop<'a, C>) -> DualLoop<'a, C, K>
where
    C: InLanes + Clone,
{
    FeedbackLoop::new(sys.plant.to_scalar(), sys.controller.clone().in_scalar())
        .with_actuator(sys.actuator.to_scalar())
        .with_sensor(ChannelSensor::new(sys.sensor.sensor.to_scalar()))
}

/// The linear loop of `sys` at `t` about the state on the reference.
fn frozen_loop<'a, C, const N: usize, const K: usize>(
    sys: &PitchLoop<'a, C>,
    t: f64,
    h: f64,
    law: Autopilot,
    jacobians: Jacobians,
) -> Result<(FrozenLoop, bool), InputError>
where
    C: PitchAutopilot + InLanes + Clone,
    PitchLoop<'a, C>: Analysed<C, N>,
    DualLoop<'a, C, K>: DualAnalysed<N, K>,
{
    let context = || format!("{} at t = {t:?} s", law.name());
    let s = sys.sample(t);
    let cmd = C::command(&s.controller);
    // On the reference: v_z = 0, q = q_c, theta = theta_c, the servo at
    // rest and the gyro reading q_c, the compensator at rest.
    let on_reference = LoopState {
        plant: SVector::<f64, 3>::new(0.0, cmd.q, cmd.theta),
        actuator: StateVector::zeros(),
        sensor: SVector::<f64, 2>::new(cmd.q, 0.0),
        controller: StateVector::zeros(),
    };
    let mut x0 = SVector::<f64, N>::zeros();
    sys.write_parts(&on_reference, x0.as_mut_slice());
    let held_before = sys.controller.design().map_or(0, |d| d.held_steps);
    let failed = |source| InputError::Linearize {
        context: format!("no linear loop for {}", context()),
        source,
    };
    // The law at the base state (the loop after forming its command there):
    // the held steps of its design and its sliding variable.
    let (f, design, sigma) = match jacobians {
        Jacobians::Differences => {
            let (f, at) = linearize_loop(sys, t, h, &x0).map_err(failed)?;
            (f, at.controller.design(), at.controller.sigma())
        }
        Jacobians::Exact => {
            let (f, at) = linearize_exact(&in_duals::<C, K>(sys), t, h, &x0).map_err(failed)?;
            (f, at.controller.design(), at.controller.sigma().re)
        }
    };
    let held_at = design.map_or(0, |d| d.held_steps);
    // Inside its boundary layer, and whether the design in force is this
    // instant's.
    let design_held = held_at > held_before;
    let eps = sys.controller.boundary_layer();
    if !(sigma.abs() < 0.5 * eps) {
        return Err(InputError::option(
            Param::At,
            Refusal::OutsideLayer { law, t, sigma, eps },
        ));
    }
    Ok((f, design_held))
}

/// The analysis of `sys` at `t` (see the module docs).
fn analyse_loop<'a, C, const N: usize, const K: usize>(
    study: &Study,
    sys: &PitchLoop<'a, C>,
    t: f64,
    law: Autopilot,
    jacobians: Jacobians,
) -> Result<Frozen, InputError>
where
    C: PitchAutopilot + InLanes + Clone,
    PitchLoop<'a, C>: Analysed<C, N>,
    DualLoop<'a, C, K>: DualAnalysed<N, K>,
{
    let h = study.scenario().integrator.dt;
    let horizon = study.nominal().horizon();
    let (frozen, design_held) = frozen_loop::<C, N, K>(sys, t, h, law, jacobians)?;
    // The rates of change, from the loops a little before and after (one
    // side only at the ends of the flight, or where the other side has no
    // linear loop, as at lift-off).
    let side = |t: f64| {
        (0.0..=horizon)
            .contains(&t)
            .then(|| {
                frozen_loop::<C, N, K>(sys, t, h, law, jacobians)
                    .ok()
                    .map(|f| f.0)
            })
            .flatten()
    };
    let before = side(t - RATE_DT).unwrap_or_else(|| frozen.clone());
    let after = side(t + RATE_DT).unwrap_or_else(|| frozen.clone());
    let plant_rate = row_rate(|f| &f.a, &frozen, &before, &after, 0..2);
    let gain_rate = row_rate(|f| &f.k, &frozen, &before, &after, 0..1);
    let context = || format!("{} at t = {t:?} s", law.name());
    let l = frozen
        .loop_at_input(0)
        .expect("the pitch loop has one command channel");
    let margins = margins(&l).map_err(|source| InputError::Margins {
        context: format!("no margins for {}", context()),
        source,
    })?;
    let closed = frozen.closed();
    let no_poles = |e: vsc_core::CoreError| InputError::Margins {
        context: format!("no closed-loop poles for {}", context()),
        source: e.into(),
    };
    let poles = poles(&closed).map_err(no_poles)?;
    let eig_cond = eigenvector_condition(&closed).map_err(no_poles)?;
    Ok(Frozen {
        t,
        law,
        frozen,
        margins,
        poles,
        plant_rate,
        gain_rate,
        design_held,
        eig_cond,
    })
}

/// The analysis of a law at several instants.
#[derive(Debug)]
pub struct Analysis {
    /// The instants analysed.
    pub rows: Vec<Frozen>,
    /// The instants with no linear loop, and why (lift-off, where the
    /// control has no authority, for instance).
    pub skipped: Vec<(f64, InputError)>,
}

/// The frozen-time analysis of `law` at each instant of `times` (s).
///
/// # Errors
/// [`InputError`] for an instant outside the flight or a law without a good
/// design; an instant with no linear loop is [`Analysis::skipped`].
pub fn analyse(study: &Study, law: Autopilot, times: &[f64]) -> Result<Analysis, InputError> {
    analyse_with(study, law, times, Jacobians::Differences)
}

/// [`analyse`] with the frozen matrices taken as `jacobians` says.
///
/// # Errors
/// As [`analyse`].
pub fn analyse_with(
    study: &Study,
    law: Autopilot,
    times: &[f64],
    jacobians: Jacobians,
) -> Result<Analysis, InputError> {
    analyse_against(study, &study.autopilots(&[law])?, law, None, times, jacobians)
}

/// [`analyse_with`] of the loop of `autopilots` (designed on the nominal,
/// as every flight's) against `truth`: a dispersed run's vehicle and servo
/// (the nominal's when `None`), as a campaign of analyses
/// ([`crate::campaign::margins`]) and `analyze --run` take it.
///
/// # Errors
/// As [`analyse`].
pub fn analyse_against(
    study: &Study,
    autopilots: &crate::study::Autopilots<'_>,
    law: Autopilot,
    truth: Option<&crate::study::Truth>,
    times: &[f64],
    jacobians: Jacobians,
) -> Result<Analysis, InputError> {
    let horizon = study.nominal().horizon();
    for &t in times {
        if !(t >= 0.0 && t <= horizon) {
            return Err(InputError::field(
                Param::At,
                t,
                Allowed::bound("an instant of the flight, in [0, ", horizon, "] s"),
            ));
        }
    }
    let mut flight = autopilots.flight(study, law, truth)?;
    let tau = truth.map_or(study.scenario().servo.tau, |t| t.servo.tau);
    let servo = FirstOrderActuator::new(tau, f64::INFINITY)
        .map_err(|e| InputError::plant("servo.", "the servo cannot be built", e))?;
    match &mut flight {
        Flight::Csm(l) => l.actuator = servo,
        Flight::Dsm(l) => l.actuator = servo,
        Flight::RateDsm(l) => l.actuator = servo,
    }
    let mut out = Analysis {
        rows: Vec::with_capacity(times.len()),
        skipped: Vec::new(),
    };
    for &t in times {
        // Inside a cancelled scope (Ctrl-C in the Python module) the
        // analysis ends here; its caller drops what it holds.
        if vsc_core::sim::cancel::cancelled() {
            break;
        }
        let r = match &flight {
            Flight::Csm(l) => analyse_loop::<_, 6, 7>(study, l, t, law, jacobians),
            Flight::Dsm(l) => analyse_loop::<_, 8, 9>(study, l, t, law, jacobians),
            Flight::RateDsm(l) => analyse_loop::<_, 8, 9>(study, l, t, law, jacobians),
        };
        match r {
            Ok(f) => out.rows.push(f),
            Err(e) => out.skipped.push((t, e)),
        }
    }
    Ok(out)
}

/// The instants `first, first + every, ...` up to the horizon.
pub fn instants(study: &Study, first: f64, every: f64) -> Vec<f64> {
    let horizon = study.nominal().horizon();
    let n = ((horizon - first) / every + 1e-9).floor().max(0.0) as usize;
    (0..=n).map(|k| first + k as f64 * every).collect()
}

/// The most instants one analysis may hold.
pub const MAX_INSTANTS: usize = 100_000;

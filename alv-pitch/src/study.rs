//! The closed loop of the study, its runs and their metrics.
//!
//! A flight is the framework's [`FeedbackLoop`]: the truth [`PitchPlane`]
//! (spec section 5, the coefficients of a possibly dispersed flight and the
//! unmatched disturbances), the servo ([`FirstOrderActuator`], eq. 16, with
//! its rate limit), the rate gyro on `q` ([`Gyro`], eq. 17) and one of the
//! autopilots of [`crate::autopilot`], which design on the nominal flight.
//! [`vsc_core::sim::simulate`] flies it with RK4 at step `h`, the command held
//! over each step; the state is `[v_z, q, theta, delta, q_m, q_m', z]`. An
//! observer takes the metrics (spec section 8) and, if asked, a trace, and
//! stops a run that loses control.

use std::time::{Duration, Instant};

use serde::Serialize;
use vsc_core::feedback::{FeedbackLoop, LoopSample};
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::{Lanes, Mask, Real};
use vsc_core::sim::{simulate, simulate_inlined, ClosedLoop, Flow, Recorder, Rk4, Span, Step};
use vsc_core::state::StateVector;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::launch::{Nominal, PitchPlane, PitchPlanes, PitchSample};
use vsc_plants::sensor::{ChannelSensor, SecondOrderSensor};

use crate::autopilot::{self, CsmController, DsmController, InLanes, PitchLaw, RateDsmController};
use crate::error::InputError;
use crate::scenario::{Disturbances, DsmReading, Loss, Scenario, Servo};

/// Which autopilot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// Conventional sliding manifold.
    Csm,
    /// Dynamic sliding manifold.
    Dsm,
}

impl Law {
    /// `"csm"` or `"dsm"`.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Csm => "csm",
            Law::Dsm => "dsm",
        }
    }
}

/// A validated scenario with its nominal flight.
#[derive(Clone, Debug)]
pub struct Study {
    /// The scenario.
    pub scenario: Scenario,
    /// The nominal flight and coefficient schedule.
    pub nominal: Nominal,
}

/// A truth model: its own flight and coefficients, servo and disturbances.
#[derive(Clone, Debug)]
pub struct Truth {
    /// The truth vehicle's flight and coefficients.
    pub nominal: Nominal,
    /// The truth servo.
    pub servo: Servo,
    /// The truth disturbances.
    pub disturbances: Disturbances,
}

/// The DSM of the scenario's reading.
#[derive(Clone, Debug)]
enum DsmAutopilot<'a> {
    Attitude(DsmController<'a>),
    Rate(RateDsmController<'a>),
}

/// The autopilots of a study, designed once on its nominal flight; each
/// [`Autopilots::flight`] clones one into a loop against a truth.
#[derive(Clone, Debug)]
pub struct Autopilots<'a> {
    csm: CsmController<'a>,
    dsm: Option<DsmAutopilot<'a>>,
}

impl<'a> Autopilots<'a> {
    /// The flight of `law` against `truth` (the nominal when `None`).
    ///
    /// # Errors
    /// [`InputError`] for a servo that is not valid, or a law these
    /// autopilots were not built for.
    pub fn flight(
        &self,
        study: &'a Study,
        law: Law,
        truth: Option<&'a Truth>,
    ) -> Result<Flight<'a>, InputError> {
        Ok(match (law, &self.dsm) {
            (Law::Csm, _) => Flight::Csm(study.closed_loop(self.csm.clone(), truth)?),
            (Law::Dsm, Some(DsmAutopilot::Attitude(c))) => Flight::Dsm(study.closed_loop(c.clone(), truth)?),
            (Law::Dsm, Some(DsmAutopilot::Rate(c))) => Flight::RateDsm(study.closed_loop(c.clone(), truth)?),
            (Law::Dsm, None) => {
                return Err(InputError::option(
                    "--law",
                    "these autopilots were built without the DSM",
                ))
            }
        })
    }

    /// Flies `law` against `L` truths in the lanes of one register (lane
    /// `i` against `truths[i]`) from rest on the pad, the metrics of each
    /// bit for bit those of its own scalar flight; `traces[i]` gets lane
    /// `i`'s theta_e (rad) every `every`-th step while it flies (nothing
    /// for `every = 0`).
    ///
    /// # Errors
    /// [`InputError`] for a servo that is not valid, or a law these
    /// autopilots were not built for.
    #[inline(always)]
    pub fn fly_lanes<const L: usize>(
        &self,
        study: &'a Study,
        law: Law,
        truths: [&'a Truth; L],
        every: usize,
        traces: &mut LaneTraces<L>,
    ) -> Result<[Metrics; L], InputError> {
        let s = &study.scenario;
        let span = study.span();
        let theta0 = s.program.theta0_deg.to_radians();
        let x0 = [SVector::<f64, 3>::new(0.0, 0.0, theta0); L];
        let record = |i: usize, row: &[f64]| traces[i].push(row[THETA_E]);
        Ok(match (law, &self.dsm) {
            (Law::Csm, _) => {
                let mut l = study.lanes_loop(self.csm.clone().in_scalar::<Lanes<L>>(), truths)?;
                fly_lanes(&mut l, &span, x0, law, &s.loss, every, record)
            }
            (Law::Dsm, Some(DsmAutopilot::Attitude(c))) => {
                let mut l = study.lanes_loop(c.clone().in_scalar::<Lanes<L>>(), truths)?;
                fly_lanes(&mut l, &span, x0, law, &s.loss, every, record)
            }
            (Law::Dsm, Some(DsmAutopilot::Rate(c))) => {
                let mut l = study.lanes_loop(c.clone().in_scalar::<Lanes<L>>(), truths)?;
                fly_lanes(&mut l, &span, x0, law, &s.loss, every, record)
            }
            (Law::Dsm, None) => {
                return Err(InputError::option(
                    "--law",
                    "these autopilots were built without the DSM",
                ))
            }
        })
    }
}

/// The theta_e samples of `L` flights in lanes (see
/// [`Autopilots::fly_lanes`]).
pub type LaneTraces<const L: usize> = [Vec<f64>; L];

/// The column of theta_e in a trace row (see [`trace_columns`]).
const THETA_E: usize = 10;

/// The closed loop of the study with autopilot `C`.
pub type PitchLoop<'a, C> = LanesLoop<PitchPlane<'a>, f64, C>;

/// A flight ready to fly: the loop of one law, built against one truth.
#[derive(Clone, Debug)]
pub enum Flight<'a> {
    /// The CSM autopilot.
    Csm(PitchLoop<'a, CsmController<'a>>),
    /// The DSM autopilot.
    Dsm(PitchLoop<'a, DsmController<'a>>),
    /// The DSM of the rejected rate reading.
    RateDsm(PitchLoop<'a, RateDsmController<'a>>),
}

impl Study {
    /// Validates the scenario and computes the nominal flight.
    ///
    /// # Errors
    /// [`InputError`] for a bad scenario.
    pub fn new(scenario: Scenario) -> Result<Self, InputError> {
        scenario.validate()?;
        let nominal = Nominal::compute(&scenario.vehicle, &scenario.program)
            .map_err(|e| InputError::plant("vehicle.", "the nominal flight cannot be computed", e))?;
        Ok(Self { scenario, nominal })
    }

    /// The CSM autopilot of the scenario.
    pub fn csm(&self) -> CsmController<'_> {
        autopilot::csm(&self.scenario.csm, &self.nominal)
    }

    /// The DSM autopilot of the scenario (attitude reading).
    ///
    /// # Errors
    /// [`InputError`] when no good design exists.
    pub fn dsm(&self) -> Result<DsmController<'_>, InputError> {
        autopilot::dsm(&self.scenario.dsm, self.scenario.servo.tau, &self.nominal)
    }

    /// The truth model of a (dispersed) scenario, against which this
    /// study's autopilots can fly.
    ///
    /// # Errors
    /// [`InputError`] when the truth scenario is not valid.
    pub fn truth(&self, truth: &Scenario) -> Result<Truth, InputError> {
        truth.validate()?;
        let nominal = Nominal::compute(&truth.vehicle, &truth.program).map_err(|e| {
            InputError::plant(
                "vehicle.",
                "the nominal flight of the truth cannot be computed",
                e,
            )
        })?;
        Ok(Truth {
            nominal,
            servo: truth.servo,
            disturbances: truth.disturbances,
        })
    }

    /// The loop of autopilot `controller` against `truth` (the nominal when
    /// `None`).
    ///
    /// # Errors
    /// [`InputError`] for a servo that is not valid.
    pub fn closed_loop<'a, C>(
        &'a self,
        controller: C,
        truth: Option<&'a Truth>,
    ) -> Result<PitchLoop<'a, C>, InputError>
    where
        C: vsc_core::controller::Controller,
    {
        let (plant, servo, gyro) = self.blocks(truth)?;
        Ok(FeedbackLoop::new(plant, controller)
            .with_actuator(servo)
            .with_sensor(ChannelSensor::new(gyro)))
    }

    /// The truth plant, servo and gyro of a flight against `truth` (the
    /// nominal when `None`).
    fn blocks<'a>(
        &'a self,
        truth: Option<&'a Truth>,
    ) -> Result<(PitchPlane<'a>, FirstOrderActuator, SecondOrderSensor), InputError> {
        let s = &self.scenario;
        let (flight, servo, disturbances) = match truth {
            Some(t) => (&t.nominal, t.servo, t.disturbances),
            None => (&self.nominal, s.servo, s.disturbances),
        };
        let (f11, f12) = disturbances.signals();
        let servo = FirstOrderActuator::new(servo.tau, servo.rate_limit_deg_s.to_radians())
            .map_err(|e| InputError::plant("servo.", "the servo cannot be built", e))?;
        let plant = PitchPlane { flight, f11, f12 };
        let gyro = SecondOrderSensor::new(s.gyro.wn, s.gyro.zeta)
            .map_err(|e| InputError::plant("gyro.", "the rate gyro cannot be built", e))?;
        Ok((plant, servo, gyro))
    }

    /// The loop of autopilot `controller` (in lanes) against `L` truths,
    /// lane `i` against `truths[i]`.
    ///
    /// # Errors
    /// [`InputError`] for a servo that is not valid.
    pub fn lanes_loop<'a, C, const L: usize>(
        &'a self,
        controller: C,
        truths: [&'a Truth; L],
    ) -> Result<LanesLoop<PitchPlanes<'a, L>, Lanes<L>, C>, InputError>
    where
        C: vsc_core::controller::Controller,
    {
        let mut each = Vec::with_capacity(L);
        for t in truths {
            each.push(self.blocks(Some(t))?);
        }
        let plants: [&PitchPlane<'a>; L] = core::array::from_fn(|i| &each[i].0);
        let servos: [&FirstOrderActuator; L] = core::array::from_fn(|i| &each[i].1);
        let gyros: [&SecondOrderSensor; L] = core::array::from_fn(|i| &each[i].2);
        Ok(FeedbackLoop::new(PitchPlanes::pack(plants), controller)
            .with_actuator(FirstOrderActuator::pack(servos))
            .with_sensor(ChannelSensor::new(SecondOrderSensor::pack(gyros))))
    }

    /// The flight of `law` against `truth` (the nominal when `None`), ready
    /// to fly: everything that allocates is done here.
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn prepare<'a>(&'a self, law: Law, truth: Option<&'a Truth>) -> Result<Flight<'a>, InputError> {
        self.autopilots(&[law])?.flight(self, law, truth)
    }

    /// The autopilots of `laws`, built once to fly against many truths (a
    /// campaign): what they design depends on the nominal only.
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn autopilots(&self, laws: &[Law]) -> Result<Autopilots<'_>, InputError> {
        let s = &self.scenario;
        let dsm = if laws.contains(&Law::Dsm) {
            Some(match s.dsm.reading {
                DsmReading::Attitude => DsmAutopilot::Attitude(self.dsm()?),
                DsmReading::RateAllPoles => {
                    DsmAutopilot::Rate(autopilot::rate_dsm(&s.dsm, s.servo.tau, &self.nominal)?)
                }
            })
        } else {
            None
        };
        Ok(Autopilots { csm: self.csm(), dsm })
    }

    /// Runs one law over the horizon against the nominal truth, recording
    /// every `every`-th step (`0` records nothing).
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn simulate(&self, law: Law, every: usize) -> Result<Run, InputError> {
        Ok(self.prepare(law, None)?.fly(self, every))
    }

    /// Runs one law against a truth model.
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn simulate_against(&self, law: Law, every: usize, truth: &Truth) -> Result<Run, InputError> {
        Ok(self.prepare(law, Some(truth))?.fly(self, every))
    }

    /// The time grid of a flight: `0` to the horizon at the integrator step.
    pub fn span(&self) -> Span {
        let h = self.scenario.integrator.dt;
        Span {
            t0: 0.0,
            h,
            steps: (self.scenario.program.horizon / h).round() as usize,
        }
    }
}

impl Flight<'_> {
    /// The law flown.
    pub fn law(&self) -> Law {
        match self {
            Flight::Csm(_) => Law::Csm,
            Flight::Dsm(_) | Flight::RateDsm(_) => Law::Dsm,
        }
    }

    /// Flies the flight over the study's span from rest on the pad,
    /// recording every `every`-th step (`0` records nothing).
    pub fn fly(&mut self, study: &Study, every: usize) -> Run {
        let theta0 = study.scenario.program.theta0_deg.to_radians();
        self.fly_from(study, every, SVector::<f64, 3>::new(0.0, 0.0, theta0))
    }

    /// [`Flight::fly`] from the pitch-plane state `(v_z, q, theta)` (servo,
    /// gyro and compensator at rest), for off-nominal starts.
    pub fn fly_from(&mut self, study: &Study, every: usize, plant0: SVector<f64, 3>) -> Run {
        let law = self.law();
        match self {
            Flight::Csm(l) => study.run(l, law, every, plant0),
            Flight::Dsm(l) => study.run(l, law, every, plant0),
            Flight::RateDsm(l) => study.run(l, law, every, plant0),
        }
    }
}

impl Study {
    /// Flies the loop `sys` of `law` over the study's span from `plant0`,
    /// recording every `every`-th step (`0` records nothing).
    fn run<'a, C: PitchLaw>(
        &self,
        sys: &mut PitchLoop<'a, C>,
        law: Law,
        every: usize,
        plant0: SVector<f64, 3>,
    ) -> Run
    where
        PitchLoop<'a, C>: ClosedLoop<
            State: StateVector<Scalar = f64>,
            Control = SVector<f64, 1>,
            Sample = LoopSample<PitchSample, C::Sample>,
        >,
    {
        let span = self.span();
        let mut trace = (every > 0).then(|| Recorder::new(trace_columns(law), span.steps / every + 2));
        let start = Instant::now();
        let metrics = fly(
            sys,
            &span,
            plant0,
            law,
            &self.scenario.loss,
            every,
            trace.as_mut(),
        );
        Run {
            metrics,
            trace,
            flight_time: start.elapsed(),
        }
    }

    /// Runs one law with its autopilot on an `f32` on-board computer
    /// ([`autopilot::csm_on_board`], [`autopilot::dsm_on_board`]) against
    /// `truth` (the nominal when `None`), from rest on the pad: the truth,
    /// servo and gyro in `f64`, the conversion at the computer's interface
    /// (see [`vsc_core::onboard`]).
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design, or for the rejected
    /// rate reading (its general designer is `f64` only).
    pub fn simulate_on_board(
        &self,
        law: Law,
        every: usize,
        truth: Option<&Truth>,
    ) -> Result<Run, InputError> {
        let s = &self.scenario;
        let plant0 = SVector::<f64, 3>::new(0.0, 0.0, s.program.theta0_deg.to_radians());
        match law {
            Law::Csm => {
                let mut l = self.closed_loop(autopilot::csm_on_board(&s.csm, &self.nominal), truth)?;
                Ok(self.run(&mut l, law, every, plant0))
            }
            Law::Dsm => {
                if s.dsm.reading != DsmReading::Attitude {
                    return Err(InputError::text_field(
                        "dsm.reading",
                        "rate_all_poles",
                        "\"attitude\" on the f32 on-board computer (the rate reading's general designer is f64 only)",
                    ));
                }
                let c = autopilot::dsm_on_board(&s.dsm, s.servo.tau, &self.nominal)?;
                let mut l = self.closed_loop(c, truth)?;
                Ok(self.run(&mut l, law, every, plant0))
            }
        }
    }
}

/// Flies `sys` over `span` from the pitch-plane state `plant0 = (v_z, q,
/// theta)` (servo, gyro and compensator at rest), taking the metrics and,
/// when given, a trace of every `every`-th step; a loss of control (a
/// non-finite state or command, or `loss` exceeded) ends the run there.
/// Allocates nothing unless it records.
pub fn fly<'a, C>(
    sys: &mut PitchLoop<'a, C>,
    span: &Span,
    plant0: SVector<f64, 3>,
    law: Law,
    loss: &Loss,
    every: usize,
    mut trace: Option<&mut Recorder>,
) -> Metrics
where
    C: PitchLaw,
    PitchLoop<'a, C>: ClosedLoop<
        State: StateVector<Scalar = f64>,
        Control = SVector<f64, 1>,
        Sample = LoopSample<PitchSample, C::Sample>,
    >,
{
    let every = if trace.is_some() { every } else { 0 };
    let record = |_lane: usize, row: &[f64]| {
        if let Some(tr) = trace.as_deref_mut() {
            tr.push(row);
        }
    };
    let [m] = fly_lanes::<1, f64, _, C, _>(sys, span, [plant0], law, loss, every, record);
    m
}

/// The loop of an autopilot `C` in the scalar `T` against the truth `P`
/// ([`PitchPlane`] in `f64`, [`PitchPlanes`] in lanes).
pub type LanesLoop<P, T, C> =
    FeedbackLoop<P, FirstOrderActuator<T>, ChannelSensor<SecondOrderSensor<T>, 3, 1>, C>;

/// [`fly`] for the `L` runs in the lanes of `T` (`L = T::LANES`; `f64` is
/// one lane): lane `i` starts from `plant0[i]` and gets the metrics its own
/// scalar flight would get, bit for bit. A lane that is lost keeps the
/// metrics of the steps before (its state flies on, unobserved); the
/// flight ends when every lane is lost or at the end of the span. Every
/// `every`-th step of each live lane (`0`: none) goes to `record` as the
/// trace row of [`trace_columns`].
#[inline(always)]
pub fn fly_lanes<const L: usize, T, P, C, F>(
    sys: &mut LanesLoop<P, T, C>,
    span: &Span,
    plant0: [SVector<f64, 3>; L],
    law: Law,
    loss: &Loss,
    every: usize,
    record: F,
) -> [Metrics; L]
where
    T: Real<Elem = f64>,
    P: vsc_core::plant::Plant<State = SVector<T, 3>, Input = SVector<T, 1>, Sample = PitchSample<T>>,
    C: PitchLaw<T>,
    LanesLoop<P, T, C>: ClosedLoop<
        State: StateVector<Scalar = T>,
        Control = SVector<T, 1>,
        Sample = LoopSample<PitchSample<T>, C::Sample>,
    >,
    F: FnMut(usize, &[f64]),
{
    assert_eq!(T::LANES, L, "fly_lanes: L must be the lanes of the scalar");
    // The plant's states come first in the loop state.
    let mut x0 = <LanesLoop<P, T, C> as ClosedLoop>::State::zeros();
    for (k, x) in x0.as_mut_slice()[..3].iter_mut().enumerate() {
        *x = T::from_lanes(|i| plant0[i][k]);
    }
    let layer = sys.controller.boundary_layer();
    let mut o = Observer {
        acc: Accumulator::<T>::new(loss, layer),
        lost: [None; L],
        live: T::Mask::splat(true),
        row: [0.0; 20],
        every,
        h: span.h,
        record,
    };
    // One flight: `simulate` (a function of its own, which the profiles
    // name); lanes: inlined into the caller, which run-time dispatch
    // compiles for the vector unit.
    if L == 1 {
        simulate(sys, &Rk4, x0, span, |st| o.step::<P, C>(st));
    } else {
        simulate_inlined(
            sys,
            &Rk4,
            x0,
            span,
            #[inline(always)]
            |st| o.step::<P, C>(st),
        );
    }
    let held = sys.controller.design().map_or(0, |d| d.held_steps);
    let commands = sys.held_steps();
    core::array::from_fn(|i| {
        let a = o.acc.lane(i);
        match o.lost[i] {
            Some((t, r, held, commands)) => a.finish(law, Some((t, r)), held, commands),
            None => a.finish(law, None, held, commands),
        }
    })
}

/// The observer of [`fly_lanes`]: the running metrics and which lanes
/// still fly.
struct Observer<T: Real, F, const L: usize> {
    acc: Accumulator<T>,
    /// Per lane: when and why it was lost, and the hold counts then.
    lost: [Option<(f64, LostReason, u64, u64)>; L],
    live: T::Mask,
    row: [f64; 20],
    every: usize,
    h: f64,
    record: F,
}

impl<T: Real<Elem = f64>, F: FnMut(usize, &[f64]), const L: usize> Observer<T, F, L> {
    /// Observes one step (inlined into the flight, so that it compiles for
    /// the flight's vector unit).
    #[inline(always)]
    fn step<P, C>(&mut self, st: &Step<'_, LanesLoop<P, T, C>>) -> Flow
    where
        P: vsc_core::plant::Plant<State = SVector<T, 3>, Input = SVector<T, 1>, Sample = PitchSample<T>>,
        C: PitchLaw<T>,
        LanesLoop<P, T, C>: ClosedLoop<
            State: StateVector<Scalar = T>,
            Control = SVector<T, 1>,
            Sample = LoopSample<PitchSample<T>, C::Sample>,
        >,
    {
        let zero = T::zero();
        let p = st.system.parts(st.x.as_slice());
        let cmd = C::command(&st.sample.controller);
        let pl = &st.sample.plant;
        let delta_c = st.u[0];
        let (vz, q, theta) = (p.plant[0], p.plant[1], p.plant[2]);
        let (delta, q_m) = (p.actuator[0], p.sensor[0]);
        let v = pl.coeffs.zq;
        let obs = Observation {
            t: st.t,
            theta_e: T::splat(cmd.theta) - theta,
            q_e: T::splat(cmd.q) - q_m,
            delta,
            delta_c,
            alpha: T::select(v.gt(zero), vz / v, zero),
            speed: v,
            sigma: st.system.controller.sigma(),
            rate_limited: st.system.actuator.is_rate_limited(delta, delta_c),
        };
        // The sum is finite when every state, the command and the running
        // sums of the metrics after this step are (a value beyond 1e308
        // would overflow it and count as lost too): one test for all.
        let sum =
            st.x.as_slice()
                .iter()
                .fold(delta_c + self.acc.sums_after(delta_c), |a, x| a + *x);
        let finite = (sum * zero).le(zero);
        let (theta_out, alpha_out) = self.acc.beyond(&obs);
        let newly = self.live.and(finite.not().or(theta_out).or(alpha_out));
        if newly.any() {
            let held = st.system.controller.design().map_or(0, |d| d.held_steps);
            for (i, l) in self.lost.iter_mut().enumerate() {
                if newly.lane(i) {
                    let reason = if !finite.lane(i) {
                        LostReason::NonFinite
                    } else if theta_out.lane(i) {
                        LostReason::ThetaE
                    } else {
                        LostReason::Alpha
                    };
                    *l = Some((st.t, reason, held, st.system.held_steps()));
                }
            }
            self.live = self.live.and(newly.not());
        }
        if !self.live.any() {
            return Flow::Stop;
        }
        self.acc.add(&obs, self.h, self.live);
        if self.every > 0 && st.k.is_multiple_of(self.every) {
            for i in (0..L).filter(|&i| self.live.lane(i)) {
                let vals = [
                    st.t,
                    cmd.theta,
                    theta.lane(i),
                    cmd.q,
                    q.lane(i),
                    q_m.lane(i),
                    vz.lane(i),
                    obs.alpha.lane(i),
                    delta.lane(i),
                    delta_c.lane(i),
                    obs.theta_e.lane(i),
                    obs.q_e.lane(i),
                    obs.sigma.lane(i),
                    pl.f11.lane(i),
                    pl.f12.lane(i),
                ];
                self.row[..15].copy_from_slice(&vals);
                let mut w = 15;
                if let Some(d) = st.system.controller.design() {
                    let [a1, a2, a3, b2] = d.current.w.indices();
                    self.row[15..20].copy_from_slice(&[a1, a2, a3, b2, d.current.free[0]]);
                    w = 20;
                }
                (self.record)(i, &self.row[..w]);
            }
        }
        Flow::Continue
    }
}

/// The names of the trace columns of a law.
pub fn trace_columns(law: Law) -> Vec<&'static str> {
    let mut v = vec![
        "t", "theta_c", "theta", "q_c", "q", "q_m", "vz", "alpha", "delta", "delta_c", "theta_e", "q_e",
        "sigma", "f11", "f12",
    ];
    if law == Law::Dsm {
        v.extend(["a1", "a2", "a3", "b2", "p"]);
    }
    v
}

/// What the metrics see of one step, in the scalar of the flight.
#[derive(Clone, Copy, Debug)]
struct Observation<T: Real> {
    t: f64,
    theta_e: T,
    q_e: T,
    delta: T,
    delta_c: T,
    alpha: T,
    speed: T,
    sigma: T,
    rate_limited: T::Mask,
}

/// Why a run was lost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum LostReason {
    /// A state, the command or a metric left the finite numbers.
    #[serde(rename = "non-finite")]
    NonFinite,
    /// `|theta_e|` exceeded `loss.theta_e_max_deg`.
    #[serde(rename = "theta_e")]
    ThetaE,
    /// `|alpha|` exceeded `loss.alpha_max_deg` above `loss.alpha_min_speed`.
    #[serde(rename = "alpha")]
    Alpha,
}

impl LostReason {
    /// The reason's name in the outputs: `non-finite`, `theta_e` or `alpha`.
    pub fn name(self) -> &'static str {
        match self {
            LostReason::NonFinite => "non-finite",
            LostReason::ThetaE => "theta_e",
            LostReason::Alpha => "alpha",
        }
    }
}

/// The metrics of one run (spec section 8 and 9). Every number is finite:
/// a run whose state, command or metrics leave the finite numbers is lost
/// with [`LostReason::NonFinite`], and its metrics are those of the steps
/// before.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// `"csm"` or `"dsm"`.
    pub law: &'static str,
    /// Whether the run reached the horizon.
    pub completed: bool,
    /// When control was lost, s.
    pub lost_at: Option<f64>,
    /// max |theta_e|, deg.
    pub max_abs_theta_e_deg: f64,
    /// RMS of theta_e, deg.
    pub rms_theta_e_deg: f64,
    /// max |q_e|, deg/s.
    pub max_abs_q_e_deg_s: f64,
    /// Integral of t |theta_e| dt, rad s^2.
    pub itae_theta_e: f64,
    /// max |delta|, deg.
    pub max_abs_delta_deg: f64,
    /// max |alpha| = max |v_z / V| where V > the loss speed, deg.
    pub max_abs_alpha_deg: f64,
    /// Total variation of delta_c, deg.
    pub tv_delta_c_deg: f64,
    /// Control steps at which the DSM held its design.
    pub held_steps: u64,
    /// Steps taken.
    pub steps: u64,
    /// Switchings of the sliding variable: sign changes counted with a
    /// hysteresis of 1 % of the boundary layer (`sigma` going from above
    /// `+eps/100` to below `-eps/100` or back), so that rounding-level
    /// wiggles around zero do not count (without it the count moved by 6 %
    /// when the design changed by one ulp).
    pub sigma_sign_changes: u64,
    /// Steps at which the servo ran at its rate limit.
    pub rate_limited_steps: u64,
    /// Control steps at which the loop held the last command because the
    /// autopilot could not form one (a singular input gain).
    pub held_commands: u64,
    /// Why the run was lost (`None` for a completed run).
    pub lost_reason: Option<LostReason>,
}

impl Metrics {
    /// The CSV columns of [`Metrics::csv_fields`].
    pub const CSV_COLUMNS: [&'static str; 11] = [
        "completed",
        "lost_at_s",
        "max_abs_theta_e_deg",
        "rms_theta_e_deg",
        "max_abs_q_e_deg_s",
        "itae_theta_e_rad_s2",
        "max_abs_delta_deg",
        "max_abs_alpha_deg",
        "tv_delta_c_deg",
        "held_steps",
        "lost_reason",
    ];

    /// The float metrics, in the order of [`Metrics::CSV_COLUMNS`] (the
    /// third to the ninth column).
    pub fn floats(&self) -> [f64; 7] {
        [
            self.max_abs_theta_e_deg,
            self.rms_theta_e_deg,
            self.max_abs_q_e_deg_s,
            self.itae_theta_e,
            self.max_abs_delta_deg,
            self.max_abs_alpha_deg,
            self.tv_delta_c_deg,
        ]
    }

    /// The metrics as CSV fields (no newline), floats in shortest round-trip form, and
    /// empty `lost_at` and `lost_reason` for a completed run.
    pub fn csv_fields(&self) -> String {
        let lost = self.lost_at.map(|t| format!("{t:?}")).unwrap_or_default();
        let mut s = format!("{},{lost},", self.completed);
        crate::output::push_row(&mut s, &self.floats());
        s.pop();
        // A count is written as an integer.
        s.push_str(&format!(",{},", self.held_steps));
        s.push_str(self.lost_reason.map_or("", LostReason::name));
        s
    }
}

/// The running metrics of the runs in the lanes of `T`, each lane its own
/// run's, bit for bit (every branch of the scalar bookkeeping is a select;
/// counts are whole numbers in `T`, exact below 2^53).
#[derive(Clone, Copy, Debug)]
struct Accumulator<T: Real> {
    max_te: T,
    sum_te2: T,
    max_qe: T,
    itae: T,
    max_delta: T,
    max_alpha: T,
    tv: T,
    last_dc: T,
    last_side: T,
    band: T,
    sign_changes: T,
    steps: T,
    rate_limited: T,
    theta_e_max: T,
    alpha_max: T,
    alpha_speed: T,
    last_t: T,
}

impl<T: Real> Accumulator<T> {
    fn new(loss: &Loss, layer: f64) -> Self {
        let z = T::zero();
        let c = T::from_f64;
        Self {
            max_te: z,
            sum_te2: z,
            max_qe: z,
            itae: z,
            max_delta: z,
            max_alpha: z,
            tv: z,
            last_dc: z,
            last_side: z,
            band: c(0.01 * layer),
            sign_changes: z,
            steps: z,
            rate_limited: z,
            theta_e_max: c(loss.theta_e_max_deg.to_radians()),
            alpha_max: c(loss.alpha_max_deg.to_radians()),
            alpha_speed: c(loss.alpha_min_speed),
            last_t: z,
        }
    }

    /// Lane `i`'s accumulator.
    fn lane(&self, i: usize) -> Accumulator<f64> {
        let l = |v: T| v.lane(i);
        Accumulator {
            max_te: l(self.max_te),
            sum_te2: l(self.sum_te2),
            max_qe: l(self.max_qe),
            itae: l(self.itae),
            max_delta: l(self.max_delta),
            max_alpha: l(self.max_alpha),
            tv: l(self.tv),
            last_dc: l(self.last_dc),
            last_side: l(self.last_side),
            band: l(self.band),
            sign_changes: l(self.sign_changes),
            steps: l(self.steps),
            rate_limited: l(self.rate_limited),
            theta_e_max: l(self.theta_e_max),
            alpha_max: l(self.alpha_max),
            alpha_speed: l(self.alpha_speed),
            last_t: l(self.last_t),
        }
    }

    /// Where the observation is beyond the loss thresholds: `(|theta_e|,
    /// |alpha| above the loss speed)`; `theta_e` is tested first.
    #[inline(always)]
    fn beyond(&self, o: &Observation<T>) -> (T::Mask, T::Mask) {
        let theta = o.theta_e.abs().gt(self.theta_e_max);
        let alpha = o.speed.gt(self.alpha_speed).and(o.alpha.abs().gt(self.alpha_max));
        (theta, alpha)
    }

    /// A bound of the running sums after a step with command `delta_c`
    /// (finite when each of them will be): the total variation's increment
    /// is `|delta_c - last|`; those of the other sums are bounded by the
    /// loss thresholds, checked before they are added.
    #[inline(always)]
    fn sums_after(&self, delta_c: T) -> T {
        self.tv + (delta_c - self.last_dc).abs() + self.itae + self.sum_te2
    }

    /// Adds the observation to the lanes of `live`.
    #[inline(always)]
    fn add(&mut self, o: &Observation<T>, h: f64, live: T::Mask) {
        let zero = T::zero();
        let one = T::one();
        // The values are finite here (checked before): a plain compare is
        // the maximum, without f64::max's NaN handling.
        let up = |m: &mut T, v: T, when: T::Mask| *m = T::select(when.and(v.gt(*m)), v, *m);
        let keep = |m: &mut T, v: T| *m = T::select(live, v, *m);
        up(&mut self.max_te, o.theta_e.abs(), live);
        let v = self.sum_te2 + o.theta_e * o.theta_e;
        keep(&mut self.sum_te2, v);
        up(&mut self.max_qe, o.q_e.abs(), live);
        let v = self.itae + T::from_f64(o.t) * o.theta_e.abs() * T::from_f64(h);
        keep(&mut self.itae, v);
        up(&mut self.max_delta, o.delta.abs(), live);
        up(
            &mut self.max_alpha,
            o.alpha.abs(),
            live.and(o.speed.gt(self.alpha_speed)),
        );
        // The first step has no predecessor: its increment is zero.
        let last = T::select(self.steps.le(zero), o.delta_c, self.last_dc);
        let v = self.tv + (o.delta_c - last).abs();
        keep(&mut self.tv, v);
        keep(&mut self.last_dc, o.delta_c);
        let outside = live.and(o.sigma.abs().gt(self.band));
        let side = T::select(o.sigma.gt(zero), one, -one);
        let switched = outside
            .and(self.last_side.lt(zero).or(self.last_side.gt(zero)))
            .and(side.lt(self.last_side).or(self.last_side.lt(side)));
        self.sign_changes = T::select(switched, self.sign_changes + one, self.sign_changes);
        self.last_side = T::select(outside, side, self.last_side);
        self.rate_limited = T::select(
            live.and(o.rate_limited),
            self.rate_limited + one,
            self.rate_limited,
        );
        let v = self.steps + one;
        keep(&mut self.steps, v);
        keep(&mut self.last_t, T::from_f64(o.t));
    }
}

impl Accumulator<f64> {
    fn finish(&self, law: Law, lost: Option<(f64, LostReason)>, held: u64, held_commands: u64) -> Metrics {
        let n = self.steps.max(1.0);
        let mut m = Metrics {
            law: law.name(),
            completed: lost.is_none(),
            lost_at: lost.map(|l| l.0),
            lost_reason: lost.map(|l| l.1),
            max_abs_theta_e_deg: self.max_te.to_degrees(),
            rms_theta_e_deg: (self.sum_te2 / n).sqrt().to_degrees(),
            max_abs_q_e_deg_s: self.max_qe.to_degrees(),
            itae_theta_e: self.itae,
            max_abs_delta_deg: self.max_delta.to_degrees(),
            max_abs_alpha_deg: self.max_alpha.to_degrees(),
            tv_delta_c_deg: self.tv.to_degrees(),
            held_steps: held,
            held_commands,
            steps: self.steps as u64,
            sigma_sign_changes: self.sign_changes as u64,
            rate_limited_steps: self.rate_limited as u64,
        };
        // The per-step test keeps the sums finite; a metric can still
        // overflow in its conversion to degrees: then the run is lost too.
        if m.completed && !m.floats().iter().all(|v| v.is_finite()) {
            m.completed = false;
            m.lost_at = Some(self.last_t);
            m.lost_reason = Some(LostReason::NonFinite);
        }
        m
    }
}

/// The result of one run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Its metrics.
    pub metrics: Metrics,
    /// Its trace, if recorded.
    pub trace: Option<Recorder>,
    /// Wall time of the flight itself (not of its preparation).
    pub flight_time: Duration,
}

//! The closed loop of the study, its runs and their metrics.
//!
//! A flight is the framework's [`FeedbackLoop`]: the truth [`PitchPlane`]
//! (spec section 5, the coefficients of a possibly dispersed flight and the
//! unmatched disturbances), the servo ([`FirstOrderActuator`], eq. 16, with
//! its rate limit), the rate gyro on `q` ([`Gyro`](crate::autopilot::Gyro), eq. 17) and one of the
//! autopilots of [`crate::autopilot`], which design on the nominal flight.
//! [`vsc_core::sim::simulate`] flies it with RK4 at step `h`, the command held
//! over each step; the state is `[v_z, q, theta, delta, q_m, q_m', z]`. An
//! observer takes the metrics (spec section 8) and, if asked, a trace, and
//! stops a run that loses control.

use std::time::{Duration, Instant};

use vsc_core::feedback::{FeedbackLoop, LoopSample};
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::Lanes;
use vsc_core::sim::{ClosedLoop, Recorder, Span};
use vsc_core::state::StateVector;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::launch::{Nominal, PitchPlane, PitchPlanes, PitchSample};
use vsc_plants::sensor::{ChannelSensor, SecondOrderSensor};

use crate::autopilot::{self, CsmController, DsmController, InLanes, PitchAutopilot, RateDsmController};
use crate::error::{Allowed, InputError, Param};
use crate::scenario::{Disturbances, DsmReading, Scenario, Servo};

#[allow(deprecated)]
pub use crate::autopilot::{Autopilot, Law};
pub use crate::flight::{fly, fly_lanes, LanesLoop};
pub use crate::metrics::{LostReason, Metrics};
pub use crate::trace::{trace_columns, Channel};

/// A validated scenario with its nominal flight.
#[derive(Clone, Debug)]
pub struct Study {
    /// The scenario, validated by [`Study::new`] (private, so that it stays
    /// the scenario the nominal flight and the time grid were made from).
    scenario: Scenario,
    /// The nominal flight and coefficient schedule.
    nominal: Nominal,
    /// The time grid of every flight, built once by [`Span::new`]'s checks.
    span: Span,
}

/// A truth model: its own flight and coefficients, servo and disturbances.
#[derive(Clone, Debug)]
pub struct Truth {
    /// The truth vehicle's flight and coefficient schedule (computed by
    /// [`Nominal::compute`] from the dispersed vehicle: the truth's own
    /// "nominal" flight, not the study's).
    pub flight: Nominal,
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
        law: Autopilot,
        truth: Option<&'a Truth>,
    ) -> Result<Flight<'a>, InputError> {
        Ok(match (law, &self.dsm) {
            (Autopilot::Csm, _) => Flight::Csm(study.closed_loop(self.csm.clone(), truth)?),
            (Autopilot::Dsm, Some(DsmAutopilot::Attitude(c))) => {
                Flight::Dsm(study.closed_loop(c.clone(), truth)?)
            }
            (Autopilot::Dsm, Some(DsmAutopilot::Rate(c))) => {
                Flight::RateDsm(study.closed_loop(c.clone(), truth)?)
            }
            (Autopilot::Dsm, None) => return Err(no_dsm()),
        })
    }

    /// Flies `law` against `truths` (1 to [`LANES`](vsc_core::sim::LANES))
    /// in the lanes of one register (lane `i` against `truths[i]`) from
    /// rest on the pad, the metrics of each bit for bit those of its own
    /// scalar flight, in the framework's one flight in lanes on the widest
    /// unit of this CPU ([`vsc_core::sim::on_lanes_unit`]); fewer truths
    /// than lanes fill the spare lanes with copies of the last, whose
    /// results are dropped. `traces[i]` (for the first `traces.len()`
    /// truths) gets lane `i`'s theta_e (rad) every `every`-th step while it
    /// flies (nothing for `every = 0`).
    ///
    /// This is the only call of the flight in lanes: the campaign's groups
    /// and the sweeps both fly through it, so that the build compiles each
    /// autopilot's lanes once for each vector unit. Two flights are not
    /// compiled in lanes, and fly one by one in the scalar flight with the
    /// same bytes: every flight of a release build on a CPU (or under a
    /// `VSC_DISPATCH` cap) below AVX2, which has no copy of the lanes
    /// ([`vsc_core::sim::on_lanes_unit`] returns `None`), and the DSM of the
    /// rejected rate reading (`dsm.reading = "rate_all_poles"`), the study's
    /// counter-example, which no campaign flies by default: its two copies
    /// of the lanes would cost the release build about 20 CPU-seconds.
    ///
    /// # Errors
    /// [`InputError`] for a servo that is not valid, a law these autopilots
    /// were not built for, or no truths or more than the lanes.
    #[inline(never)]
    pub fn fly_group(
        &self,
        study: &'a Study,
        law: Autopilot,
        truths: &[&'a Truth],
        every: usize,
        traces: &mut [Vec<f64>],
    ) -> Result<Vec<Metrics>, InputError> {
        use vsc_core::sim::LANES;
        let n = truths.len();
        if !(1..=LANES).contains(&n) {
            return Err(InputError::count(
                Param::Lanes,
                n as u64,
                "1 to 8 truths in one group of lanes",
            ));
        }
        let refs: [&Truth; LANES] = core::array::from_fn(|k| truths[k.min(n - 1)]);
        let record = |i: usize, row: &[f64]| {
            if let Some(t) = traces.get_mut(i) {
                t.push(row[Channel::ThetaE.index()]);
            }
        };
        let in_lanes = if study.flies_in_lanes(law) {
            vsc_core::sim::on_lanes_unit(
                #[inline(always)]
                || self.fly_lanes::<LANES, _>(study, law, refs, every, record),
            )
            .flatten()
        } else {
            None
        };
        match in_lanes {
            Some(m) => Ok(m?[..n].to_vec()),
            None => self.fly_one_by_one(study, law, truths, every, traces),
        }
    }

    /// [`Autopilots::fly_group`] of `L` truths, inlined into its caller;
    /// `None` for the flight that is not compiled in lanes (the DSM of the
    /// rate reading).
    #[inline(always)]
    fn fly_lanes<const L: usize, F: FnMut(usize, &[f64])>(
        &self,
        study: &'a Study,
        law: Autopilot,
        truths: [&'a Truth; L],
        every: usize,
        record: F,
    ) -> Option<Result<[Metrics; L], InputError>> {
        let s = study.scenario();
        let span = study.span();
        let x0 = [study.on_the_pad(); L];
        // No closure around the flight (`Result::map`): a closure is not
        // inlined into the vector unit's copy of the caller, and would fly
        // in the baseline code.
        Some(match (law, &self.dsm) {
            (Autopilot::Csm, _) => match study.lanes_loop(self.csm.clone().in_scalar::<Lanes<L>>(), truths) {
                Ok(mut l) => Ok(fly_lanes(&mut l, &span, x0, law, &s.loss, every, record)),
                Err(e) => Err(e),
            },
            (Autopilot::Dsm, Some(DsmAutopilot::Attitude(c))) => {
                match study.lanes_loop(c.clone().in_scalar::<Lanes<L>>(), truths) {
                    Ok(mut l) => Ok(fly_lanes(&mut l, &span, x0, law, &s.loss, every, record)),
                    Err(e) => Err(e),
                }
            }
            (Autopilot::Dsm, Some(DsmAutopilot::Rate(_))) => return None,
            (Autopilot::Dsm, None) => Err(no_dsm()),
        })
    }

    /// [`Autopilots::fly_group`] in the scalar flight, one truth after the
    /// other: the same metrics and traces, bit for bit.
    fn fly_one_by_one(
        &self,
        study: &'a Study,
        law: Autopilot,
        truths: &[&'a Truth],
        every: usize,
        traces: &mut [Vec<f64>],
    ) -> Result<Vec<Metrics>, InputError> {
        let mut metrics = Vec::with_capacity(truths.len());
        for (i, t) in truths.iter().enumerate() {
            let r = self.flight(study, law, Some(t))?.fly(study, every);
            if let Some(tr) = traces.get_mut(i) {
                tr.extend(r.channel(Channel::ThetaE).unwrap_or_default());
            }
            metrics.push(r.metrics);
        }
        Ok(metrics)
    }
}

/// The error of a DSM flight asked of autopilots built without it.
fn no_dsm() -> InputError {
    InputError::option(Param::Autopilot, "these autopilots were built without the DSM")
}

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
        let h = scenario.integrator.dt;
        // The validation above bounds the step and the horizon, so the
        // framework's checks pass; their error would name the step.
        let span = Span::new(0.0, scenario.program.horizon, h).map_err(|_| {
            InputError::field(
                "integrator.dt",
                h,
                Allowed::Text("a step that divides the horizon into a time grid"),
            )
        })?;
        Ok(Self {
            scenario,
            nominal,
            span,
        })
    }

    /// The scenario, as validated.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The nominal flight and coefficient schedule of the scenario's
    /// vehicle and pitch program.
    pub fn nominal(&self) -> &Nominal {
        &self.nominal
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
        let flight = Nominal::compute(&truth.vehicle, &truth.program).map_err(|e| {
            InputError::plant(
                "vehicle.",
                "the nominal flight of the truth cannot be computed",
                e,
            )
        })?;
        Ok(Truth {
            flight,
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
            Some(t) => (&t.flight, t.servo, t.disturbances),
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
    pub fn prepare<'a>(&'a self, law: Autopilot, truth: Option<&'a Truth>) -> Result<Flight<'a>, InputError> {
        self.autopilots(&[law])?.flight(self, law, truth)
    }

    /// The autopilots of `laws`, built once to fly against many truths (a
    /// campaign): what they design depends on the nominal only.
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn autopilots(&self, laws: &[Autopilot]) -> Result<Autopilots<'_>, InputError> {
        let s = &self.scenario;
        let dsm = if laws.contains(&Autopilot::Dsm) {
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
    pub fn simulate(&self, law: Autopilot, every: usize) -> Result<Run, InputError> {
        Ok(self.prepare(law, None)?.fly(self, every))
    }

    /// Runs one law against a truth model.
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn simulate_against(&self, law: Autopilot, every: usize, truth: &Truth) -> Result<Run, InputError> {
        Ok(self.prepare(law, Some(truth))?.fly(self, every))
    }

    /// Whether `law` has a copy of the flight in lanes
    /// ([`Autopilots::fly_group`]): every law but the DSM of the rejected
    /// rate reading, whose groups fly one by one.
    pub fn flies_in_lanes(&self, law: Autopilot) -> bool {
        !(law == Autopilot::Dsm && self.scenario.dsm.reading == DsmReading::RateAllPoles)
    }

    /// The pitch-plane state `(v_z, q, theta)` at rest on the pad: every
    /// flight starts there (servo, gyro and compensator at rest too).
    pub fn on_the_pad(&self) -> SVector<f64, 3> {
        SVector::<f64, 3>::new(0.0, 0.0, self.scenario.program.theta0_deg.to_radians())
    }

    /// The time grid of a flight: `0` to the horizon at the integrator step.
    pub fn span(&self) -> Span {
        self.span
    }
}

impl Flight<'_> {
    /// The law flown.
    pub fn law(&self) -> Autopilot {
        match self {
            Flight::Csm(_) => Autopilot::Csm,
            Flight::Dsm(_) | Flight::RateDsm(_) => Autopilot::Dsm,
        }
    }

    /// Flies the flight over the study's span from rest on the pad,
    /// recording every `every`-th step (`0` records nothing).
    pub fn fly(&mut self, study: &Study, every: usize) -> Run {
        self.fly_from(study, every, study.on_the_pad())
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
    fn run<'a, C: PitchAutopilot>(
        &self,
        sys: &mut PitchLoop<'a, C>,
        law: Autopilot,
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
        law: Autopilot,
        every: usize,
        truth: Option<&Truth>,
    ) -> Result<Run, InputError> {
        let s = &self.scenario;
        let plant0 = self.on_the_pad();
        match law {
            Autopilot::Csm => {
                let mut l = self.closed_loop(autopilot::csm_on_board(&s.csm, &self.nominal), truth)?;
                Ok(self.run(&mut l, law, every, plant0))
            }
            Autopilot::Dsm => {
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

/// The result of one run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Its metrics.
    pub metrics: Metrics,
    /// Its trace, if recorded: the columns of [`trace_columns`] for
    /// `metrics.law`, in the order of [`Channel`].
    pub trace: Option<Recorder>,
    /// Wall time of the flight itself (not of its preparation).
    pub flight_time: Duration,
}

impl Run {
    /// The values of `channel` in its trace (`None` without a trace, or
    /// for a channel its law does not record).
    pub fn channel(&self, channel: Channel) -> Option<Vec<f64>> {
        channel.read(self.trace.as_ref()?, self.metrics.law)
    }
}

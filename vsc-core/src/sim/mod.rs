//! Fixed-step integrators, the zero-order-hold loop, and the simulation
//! driver.
//!
//! # Stage samples
//! A time-varying vector field splits into what depends on time alone (a
//! coefficient schedule, a disturbance, a reference), its
//! [`Dynamics::Sample`], and the derivative given that sample. The
//! integrators take each sample once per distinct stage time (RK4: the
//! start, the midpoint for both middle stages, and the end) and return the
//! end sample, which the next step starts from: a schedule is looked up
//! twice per RK4 step, not four times.
//!
//! # Time grid
//! A [`Span`] is the grid `t_k = t0 + k h`, computed from `k` (never
//! accumulated), and each step integrates from `t_k` to `t_{k+1}` with
//! the step length `t_{k+1} - t_k`.
//!
//! # Zero-order hold
//! A [`ClosedLoop`] computes its control once per step from the state at its
//! start and holds it while the state is integrated, as a sampled autopilot
//! does. The part of the control that depends on time alone (a design model
//! at `t`, an on-line redesign) is its [`ClosedLoop::Preview`], which
//! [`simulate`] computes at each control instant. [`simulate`] drives it over a span and shows every step to an
//! observer (which may stop the run); [`record`] keeps a trace. The
//! integrators advance a whole closed loop (plant, actuator, sensor and
//! compensator states) as one state vector on the stack: a step allocates
//! nothing. A flight can be cancelled from another thread ([`cancel`]) with
//! no check on the per-step path.

pub mod cancel;
pub mod dispatch;
mod drive;
mod integrate;
mod record;

#[cfg(feature = "std")]
pub use dispatch::check_dispatch_env;
pub use dispatch::{
    best_lanes, lanes_unit, on_lanes_unit, simulate_unit, vector_unit, EnvValueError, FlightCode, VectorUnit,
    DISPATCH_ENV, DISPATCH_VALUES, LANES, VECTOR_CLONES,
};
pub use drive::{
    check_rk4_step, nearest_steps, simulate, simulate_inlined, whole_steps, zoh_step, ClosedLoop, Flow, Held,
    Outcome, Span, SpanError, Step, StepBoundError, RK4_STEP_BOUND,
};
pub use integrate::{Dynamics, Euler, FnDynamics, FnDynamicsOf, Integrator, Rk4};
pub(crate) use record::lane_channel;
pub use record::{record, record_with, ChannelCount, MissingChannel, Recorder, SnapshotText};

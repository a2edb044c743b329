//! The framework for a plant of the user's own: a single-input plant in
//! regular form from numpy matrices, the conventional and dynamic
//! manifolds, the reaching laws, the servo and gyro blocks and the
//! disturbances, flown by the framework's loop and integrator with no
//! Python callback per step.
//!
//! The framework's blocks have their sizes in their types; this module
//! builds each loop for `N1 = 1 ..= MAX_N1` (the plant order `n = N1 + 1`)
//! and dispatches on the size of the matrices given. Everything here is
//! written against the public API of `vsc-core`, `vsc-laws` and
//! `vsc-plants`, as a user crate would be: the gyro on a run-time channel
//! ([`Gyro`]) and the sampled disturbance are blocks of this crate.

mod campaign;
mod control;
mod dispersion;
mod frozen;
mod inputs;
mod plant;
mod signals;

pub use control::*;
pub use frozen::abcd;
pub(crate) use inputs::*;
pub use plant::*;
pub use signals::*;

use nalgebra::{SMatrix, SVector};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vsc_core::controller::{ControlParts, ReportsParts, SmcController};
use vsc_core::feedback::FeedbackLoop;
use vsc_core::frozen::FrozenLoop;
use vsc_core::manifold::GridReference;
use vsc_core::plant::{RegularForm, RegularPlant};
use vsc_core::sim::{record_with, ClosedLoop, Recorder, Rk4, Span};
use vsc_core::state::StateVector;
use vsc_laws::csm::RegularManifold;
use vsc_laws::dsm::{DynamicManifold, PolePlacementDesigner};

use crate::convert;
use crate::errors;
use crate::interrupt;

/// The largest `N1` (so plant order `N1 + 1`) the module builds loops for.
pub const MAX_N1: usize = 4;

/// What to do with a loop.
#[derive(Clone, Debug)]
enum Op {
    Fly {
        span: Span,
        every: usize,
        start: std::sync::Arc<Start>,
    },
    Linearize {
        t: f64,
        h: f64,
        start: std::sync::Arc<Start>,
    },
}

/// What a flight starts from besides the plant's state: the reference it
/// tracks (none: regulation) and the compensator's initial state (none: at
/// rest).
#[derive(Clone, Debug, Default)]
pub(crate) struct Start {
    /// `x1d`, `x2d` on a uniform grid.
    pub reference: Option<RawReference>,
    /// The compensator's states `z(0)`.
    pub z0: Option<Vec<f64>>,
}

/// A reference's samples before the loop's size is known.
#[derive(Clone, Debug)]
pub(crate) struct RawReference {
    pub t0: f64,
    pub dt: f64,
    /// `len x n1`, row by row.
    pub x1: Vec<f64>,
    pub n1: usize,
    pub x2: Vec<f64>,
}

impl Start {
    /// The arguments `reference` and `z0` of a flight over `span` of a
    /// plant of `n1` unmatched states.
    fn of(
        reference: Option<&Bound<'_, PyAny>>,
        z0: Option<&Bound<'_, PyAny>>,
        n1: usize,
        span: &Span,
    ) -> PyResult<Self> {
        Ok(Self {
            reference: reference.map(|r| reference_arg(r, n1, span)).transpose()?,
            z0: z0
                .map(|z| matrix_arg(z, "z0", None, Some(1)).map(|m| m.iter().copied().collect()))
                .transpose()?,
        })
    }

    /// The reference as the loop of `N1` unmatched states takes it.
    fn reference<const N1: usize>(&self) -> PyResult<GridReference<N1, 1>> {
        let Some(r) = &self.reference else {
            return Ok(GridReference::regulation());
        };
        if r.n1 != N1 {
            return Err(errors::field(
                "reference.x1",
                r.n1 as f64,
                vsc_core::input::Allowed::count("", N1 as u64, " columns, one per state of x1"),
            ));
        }
        let x1 =
            r.x1.chunks(N1)
                .map(SVector::<f64, N1>::from_column_slice)
                .collect();
        let x2 = r.x2.iter().map(|&v| SVector::<f64, 1>::new(v)).collect();
        GridReference::new(r.t0, r.dt, x1, x2).map_err(|e| {
            errors::text_field(
                "reference",
                &e.to_string(),
                "samples of x1 and x2 on a uniform grid",
            )
        })
    }

    /// `x0` with its last `nq` entries (the compensator's) set to `z0`.
    fn with_z<S: StateVector<Scalar = f64>>(&self, mut x0: S, nq: usize) -> PyResult<S> {
        let Some(z) = &self.z0 else {
            return Ok(x0);
        };
        if z.len() != nq {
            return Err(errors::field(
                "z0",
                z.len() as f64,
                vsc_core::input::Allowed::count(
                    "",
                    nq as u64,
                    " entries, one per compensator state (a dynamic manifold has n1, a conventional one none)",
                ),
            ));
        }
        let v = x0.as_mut_slice();
        let n = v.len();
        v[n - nq..].copy_from_slice(z);
        Ok(x0)
    }
}

/// What it gave.
enum Done {
    Flown(Recorder, Vec<String>),
    Frozen(FrozenLoop),
}

/// The names of the loop's states: plant, servo, gyro, compensator.
fn state_names(n1: usize, servo: bool, gyro: bool, nq: usize) -> Vec<String> {
    let mut v: Vec<String> = (0..n1).map(|i| format!("x1[{i}]")).collect();
    v.push("x2".into());
    if servo {
        v.push("servo".into());
    }
    if gyro {
        v.push("gyro".into());
        v.push("gyro_rate".into());
    }
    v.extend((0..nq).map(|i| format!("z[{i}]")));
    v
}

/// Flies `sys` from `x0` over `span`, recording every `every`-th step.
/// Each loop it flies is its own type, the blocks given and no others: a
/// block left out as an idle `Option` would cost every step (measured:
/// docs/performance.md, "Options at run time").
fn fly<L>(mut sys: L, x0: L::State, span: Span, every: usize, names: Vec<String>) -> Done
where
    L: ClosedLoop + ReportsParts<1>,
    L::State: StateVector<Scalar = f64>,
    L::Control: StateVector<Scalar = f64>,
{
    let (_, r) = record_with(
        &mut sys,
        &Rk4,
        x0,
        &span,
        every,
        ControlParts::<1>::channels(),
        |st, row| ControlParts::append(st.system.last_parts().as_ref(), row),
    );
    Done::Flown(r, names)
}

/// Linearises `sys` about `x0` at `t` and drops the states `idle`: the
/// loop holds the servo and the gyro as `Option` blocks
/// (`vsc_core::blocks`), so that one loop of each size and manifold
/// serves every choice of blocks (the linearisation is the largest code of
/// this module, and runs once a call, not once a step); the idle states
/// of a block left out are exactly decoupled, so the matrices are those of
/// the loop built without it, bit for bit (vsc-laws' tests/suite/frozen.rs).
fn freeze<L>(sys: L, x0: L::State, t: f64, h: f64, idle: &[usize]) -> Result<Done, String>
where
    L: ClosedLoop + Clone + vsc_core::frozen::InLayer,
    L::State: StateVector<Scalar = f64>,
    L::Control: StateVector<Scalar = f64>,
{
    // Refused outside the boundary layer: the loop linearised there would
    // be another loop (the law's rate is constant), its margins another's.
    vsc_core::frozen::linearize_in_layer(&sys, t, h, &x0)
        .and_then(|f| f.without_states(idle))
        .map(Done::Frozen)
        .map_err(|e| e.to_string())
}

/// Builds and runs the loop of one size.
macro_rules! sized {
    ($name:ident, $n1:literal) => {
        mod $name {
            use super::*;
            const N1: usize = $n1;
            const N: usize = $n1 + 1;

            pub(super) fn run(
                plant: &PyPlant,
                c: &PyController,
                servo: Option<PyServo>,
                gyro: Option<PyGyro>,
                x: &[f64],
                op: Op,
            ) -> PyResult<Result<Done, String>> {
                let model = UserPlant::<N1>::of(c.model.as_ref().unwrap_or(plant), false);
                let truth = RegularPlant::new(UserPlant::<N1>::of(plant, true));
                let x = SVector::<f64, N>::from_column_slice(x);
                let gyro = gyro.map(|g| Gyro::<N> {
                    sensor: g.sensor,
                    k: g.channel,
                });
                let servo = servo.map(|s| s.inner);
                // The reference tracked: a grid of samples, or none (one
                // type for both, so that tracking adds no loop type).
                let reference = match &op {
                    Op::Fly { start, .. } | Op::Linearize { start, .. } => start.reference::<N1>()?,
                };
                // The flight: one loop type for each choice of blocks (the
                // flight's speed). The linearisation: one loop for all,
                // the blocks as `Option`s, whose idle states the loop names
                // and the result drops.
                macro_rules! blocks {
                    ($ctl:expr, $nq:expr) => {{
                        let l = FeedbackLoop::new(truth, $ctl);
                        let names = state_names(N1, servo.is_some(), gyro.is_some(), $nq);
                        Ok(match (op.clone(), servo, gyro) {
                            (Op::Linearize { t, h, start }, _, _) => {
                                let l = l.with_actuator(servo).with_sensor(gyro);
                                let (x0, idle) = (start.with_z(l.state(x), $nq)?, l.idle_states());
                                freeze(l, x0, t, h, &idle)
                            }
                            (Op::Fly { span, every, start }, None, None) => {
                                let x0 = start.with_z(l.state(x), $nq)?;
                                Ok(fly(l, x0, span, every, names))
                            }
                            (Op::Fly { span, every, start }, Some(a), None) => {
                                let l = l.with_actuator(a);
                                let x0 = start.with_z(l.state(x), $nq)?;
                                Ok(fly(l, x0, span, every, names))
                            }
                            (Op::Fly { span, every, start }, None, Some(g)) => {
                                let l = l.with_sensor(g);
                                let x0 = start.with_z(l.state(x), $nq)?;
                                Ok(fly(l, x0, span, every, names))
                            }
                            (Op::Fly { span, every, start }, Some(a), Some(g)) => {
                                let l = l.with_actuator(a).with_sensor(g);
                                let x0 = start.with_z(l.state(x), $nq)?;
                                Ok(fly(l, x0, span, every, names))
                            }
                        })
                    }};
                }
                match &c.manifold {
                    Manifold::Conventional(m) => {
                        if m.s1.len() != N1 {
                            return Err(errors::field(
                                "s1",
                                m.s1.len() as f64,
                                vsc_core::input::Allowed::count(
                                    "",
                                    N1 as u64,
                                    " entries, one per state of x1",
                                ),
                            ));
                        }
                        let s1 = SMatrix::<f64, 1, N1>::from_row_slice(&m.s1);
                        let ctl = SmcController::new(model, RegularManifold::new(s1, reference), c.law);
                        blocks!(ctl, 0)
                    }
                    Manifold::Dynamic(d) => {
                        if d.output.len() != N1 {
                            return Err(errors::field(
                                "output",
                                d.output.len() as f64,
                                vsc_core::input::Allowed::count(
                                    "",
                                    N1 as u64,
                                    " entries, one per state of x1",
                                ),
                            ));
                        }
                        let h = SVector::<f64, N1>::from_column_slice(&d.output);
                        let target = d.target(2 * N1)?;
                        let designer = PolePlacementDesigner::<N1, N1>::builder(h)
                            .integral_action()
                            .target(&target, d.wn)
                            .max_cond(d.max_cond)
                            .build()
                            .map_err(|e| errors::design("DynamicManifold", e))?;
                        let manifold = DynamicManifold::new(h, reference, designer, &model.model(0.0))
                            .map_err(|e| errors::design("DynamicManifold: the design on the model", e))?;
                        let ctl = SmcController::new(model, manifold, c.law);
                        blocks!(ctl, N1)
                    }
                }
            }
        }
    };
}

sized!(n1_1, 1);
sized!(n1_2, 2);
sized!(n1_3, 3);
sized!(n1_4, 4);

/// Checks the common arguments and runs `op` on the loop of the right size.
fn dispatch(
    plant: &PyPlant,
    c: &PyController,
    servo: Option<PyServo>,
    gyro: Option<PyGyro>,
    x: &[f64],
    op: Op,
) -> PyResult<Result<Done, String>> {
    let n = plant.n1 + 1;
    if let Some(m) = &c.model {
        if m.n1 != plant.n1 {
            return Err(errors::field(
                "Controller.model",
                m.n1 as f64,
                vsc_core::input::Allowed::count("a model of the plant's n1 = ", plant.n1 as u64, ""),
            ));
        }
    }
    if let Some(g) = &gyro {
        if g.channel >= n {
            return Err(errors::field(
                "Gyro.channel",
                g.channel as f64,
                vsc_core::input::Allowed::count("a state of the plant, 0 to ", (n - 1) as u64, ""),
            ));
        }
    }
    match plant.n1 {
        1 => n1_1::run(plant, c, servo, gyro, x, op),
        2 => n1_2::run(plant, c, servo, gyro, x, op),
        3 => n1_3::run(plant, c, servo, gyro, x, op),
        _ => n1_4::run(plant, c, servo, gyro, x, op),
    }
}

/// The `reference` argument of `simulate` as samples: a dict
/// `{"t", "x1", "x2"}` on a uniform grid, or a callable of the flight's
/// time grid (`span`'s instants) returning `x1` or `(x1, x2)`.
fn reference_arg(r: &Bound<'_, PyAny>, n1: usize, span: &Span) -> PyResult<RawReference> {
    let py = r.py();
    let np = py.import("numpy")?;
    let (t, x1, x2) = if r.is_callable() {
        let grid: Vec<f64> = (0..=span.steps).map(|k| span.t0 + k as f64 * span.h).collect();
        let t = numpy::PyArray1::from_vec(py, grid.clone());
        let out = r.call1((t,))?;
        let (x1, x2) = match out.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>() {
            Ok((a, b)) if !out.is_instance_of::<numpy::PyUntypedArray>() => (a, Some(b)),
            _ => (out, None),
        };
        (np.call_method1("asarray", (grid,))?, x1, x2)
    } else if let Ok(d) = r.cast::<PyDict>() {
        let get = |k: &str| d.get_item(k);
        let t = get("t")?.ok_or_else(|| {
            errors::text_field(
                "reference",
                "a dict without \"t\"",
                "{\"t\": grid, \"x1\": samples, \"x2\": samples}",
            )
        })?;
        let x1 = get("x1")?.ok_or_else(|| {
            errors::text_field(
                "reference",
                "a dict without \"x1\"",
                "{\"t\": grid, \"x1\": samples, \"x2\": samples}",
            )
        })?;
        (t, x1, get("x2")?)
    } else {
        return Err(errors::text_field(
            "reference",
            &shown(r),
            "a dict {\"t\", \"x1\", \"x2\"} of samples, or a callable of the time grid",
        ));
    };
    let t = matrix_arg(&t, "reference.t", None, Some(1))?;
    let len = t.len();
    let x1 = if n1 == 1 {
        matrix_arg(&x1, "reference.x1", Some(len), Some(1))?
    } else {
        matrix_arg(&x1, "reference.x1", Some(len), Some(n1))?
    };
    let x2: Vec<f64> = match x2 {
        Some(x2) => matrix_arg(&x2, "reference.x2", Some(len), Some(1))?
            .iter()
            .copied()
            .collect(),
        None => vec![0.0; len],
    };
    let times: Vec<f64> = t.iter().copied().collect();
    let (t0, dt) = plant::uniform_grid("reference.t", &times)?;
    // Row by row: sample k's n1 entries together.
    let mut flat = Vec::with_capacity(len * n1);
    for k in 0..len {
        for j in 0..n1 {
            flat.push(x1[(k, j)]);
        }
    }
    Ok(RawReference {
        t0,
        dt,
        x1: flat,
        n1,
        x2,
    })
}

/// Flies ``plant`` under ``controller`` from ``x0`` over ``[0, t_end]``,
/// RK4 with the command held over each step ``dt`` (no Python callback per
/// step).
///
/// Parameters
/// ----------
/// plant : RegularPlant
/// controller : Controller
/// x0 : array_like, (n1 + 1,)
///     The plant's initial state (servo, gyro and compensator at rest).
/// t_end : float
///     The end, s.
/// dt : float
///     The integration and control step, s.
/// servo : Servo, optional
/// gyro : Gyro, optional
/// every : int, default 1
///     Record every ``every``-th step (and the last).
/// reference : dict or callable, optional
///     The reference of the regular-form state the manifold tracks
///     (``vsc_core::manifold::GridReference``, the Rust API's ``Setpoint``
///     ``(x1d, x1d', x2d, x2d')`` at each instant): a dict
///     ``{"t": grid, "x1": (len, n1) or (len,), "x2": (len,)}`` (``x2``
///     zero when absent; ``t`` uniform), or a callable ``f(t)`` called once
///     with the flight's time grid (a numpy array) that returns ``x1`` or
///     ``(x1, x2)`` there. Linearly interpolated between the samples, its
///     derivatives the slope of each interval, held after the last. The
///     sliding variable is that of the error ``x - x_d``: a conventional
///     manifold's ``sigma = s1 (x1 - x1d) + (x2 - x2d)``. Absent: regulation
///     to the origin.
/// z0 : array_like, optional
///     The compensator's initial state (a dynamic manifold's ``n1``
///     states; at rest when absent), as the Rust API's loop state holds it
///     after the plant's, servo's and gyro's.
///
/// Raises
/// ------
/// FieldError
///     A ``t_end`` that ``dt`` does not divide into whole steps (the flight
///     would end elsewhere than asked), a ``dt`` past RK4's stability for
///     the servo's or gyro's fastest mode (``1.4 / rate``), a bad
///     ``every``, or a dispatch variable (``VSC_DISPATCH``) the module does
///     not take: the command line's checks.
/// KeyboardInterrupt
///     Ctrl-C: the flight stops within about half a second.
///
/// Returns
/// -------
/// dict of str to numpy.ndarray
///     ``t``, the plant's ``x1[0] ... x1[n1-1]``, ``x2``, then ``servo``,
///     ``gyro``, ``gyro_rate`` and the compensator's ``z[i]`` where present,
///     the command ``u``, and what the controller computed it from: the
///     sliding variable ``sigma``, the equivalent control ``u_eq`` and the
///     reaching (switching) part ``u_disc`` (``u = u_eq + u_disc``).
#[pyfunction]
#[pyo3(signature = (plant, controller, x0, t_end, dt, servo = None, gyro = None, every = None, reference = None, z0 = None))]
#[allow(clippy::too_many_arguments)] // the loop's blocks and the span
fn simulate<'py>(
    py: Python<'py>,
    plant: &PyPlant,
    controller: &PyController,
    x0: &Bound<'py, PyAny>,
    t_end: f64,
    dt: f64,
    servo: Option<PyServo>,
    gyro: Option<PyGyro>,
    every: Option<&Bound<'py, PyAny>>,
    reference: Option<&Bound<'py, PyAny>>,
    z0: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let every = match every {
        Some(e) => whole("every", e, 1, u64::MAX, "a whole number of at least 1")?,
        None => 1,
    };
    environment()?;
    // The checks of the command-line tool, from the framework: a step that
    // divides the span, and one within RK4's stability for the blocks'
    // fastest modes.
    let span = Span::exact(0.0, t_end, dt).map_err(|e| span_error(e, t_end, dt))?;
    step_bound(dt, servo.as_ref(), gyro.as_ref())?;
    relay_warning(py, controller, dt)?;
    if span.steps / every as usize > 10_000_000 {
        return Err(errors::field(
            "every",
            every as f64,
            "large enough for at most 1e7 recorded rows",
        ));
    }
    let op = Op::Fly {
        span,
        every: every as usize,
        start: std::sync::Arc::new(Start::of(reference, z0, plant.n1, &span)?),
    };
    let n = plant.n1 + 1;
    let x = matrix_arg(x0, "x0", Some(n), Some(1))?;
    let x: Vec<f64> = x.iter().copied().collect();
    // The flight holds no Python object: it runs without the GIL, and
    // Ctrl-C stops it.
    let done = interrupt::call(py, || dispatch(plant, controller, servo, gyro, &x, op))??;
    match done {
        Ok(Done::Flown(r, names)) => convert::recorder(py, &named(r, names)?),
        Ok(Done::Frozen(_)) => unreachable!("a flight records"),
        Err(e) => Err(errors::text_field("simulate", &e, "a loop that can be flown")),
    }
}

/// A flight's trace with the channels `simulate` returns: `t`, the
/// loop's states `names`, the command `u` and its parts.
fn named(r: Recorder, names: Vec<String>) -> PyResult<Recorder> {
    let n = names.len();
    let mut all = vec!["t".to_string()];
    all.extend(names);
    all.extend(["u", "sigma", "u_eq", "u_disc"].map(String::from));
    r.renamed(all).map_err(|e| {
        errors::text_field(
            "trace",
            &e.to_string(),
            vsc_core::input::Allowed::count("", (n + 5) as u64, " channels"),
        )
    })
}

/// Refuses a dispatch variable the flights would not understand.
fn environment() -> PyResult<()> {
    vsc_core::sim::check_dispatch_env()
        .map_err(|e| errors::text_field(e.var, &e.value, vsc_core::sim::DISPATCH_VALUES))
}

/// Refuses a step past RK4's stability for the fastest modes of the servo
/// and the gyro (the framework's [`vsc_core::sim::check_rk4_step`], the
/// command line's check).
/// Warns ([`errors::RelayWarning`]) of a boundary-layer law whose sampled
/// layer is a relay at the control period `dt`: inside the layer the law's
/// rate is `-(rho/eps) sigma`, held over a step, so `s(k+1) = (1 - q) s(k)`
/// with `q = rho dt / eps`, which does not decay for `q >= 2` (Gao, Wang and
/// Homaifa's condition; docs/reproduction.md, "Where the relay begins").
/// A warning, not a refusal: a relay is a regime a study may want.
fn relay_warning(py: Python<'_>, controller: &PyController, dt: f64) -> PyResult<()> {
    use control::AnyLaw;
    let (rho, eps, name) = match controller.law {
        AnyLaw::Saturation(l) => (l.rho, l.eps, "saturation"),
        AnyLaw::Smooth(l) => (l.rho, l.eps, "smooth"),
        _ => return Ok(()),
    };
    let q = rho * dt / eps;
    if q >= 2.0 {
        let msg = std::ffi::CString::new(format!(
            "the {name} law's sampled boundary layer is a relay: rho dt / eps = {rho:?} * {dt:?} / {eps:?} = {q:?} >= 2, \
             so s(k+1) = (1 - {q:?}) s(k) does not decay in the layer and the flight chatters instead of sliding \
             (a smaller dt or rho, or a wider eps, keeps rho dt / eps < 2)"
        ))
        .unwrap_or_default();
        PyErr::warn(py, &py.get_type::<errors::RelayWarning>(), &msg, 1)?;
    }
    Ok(())
}

fn step_bound(dt: f64, servo: Option<&PyServo>, gyro: Option<&PyGyro>) -> PyResult<()> {
    let rates: Vec<f64> = servo
        .map(|s| 1.0 / s.inner.tau())
        .into_iter()
        .chain(gyro.map(|g| g.sensor.fastest_rate()))
        .collect();
    vsc_core::sim::check_rk4_step(dt, &rates).map_err(|e| {
        errors::field(
            "dt",
            dt,
            vsc_core::input::Allowed::bound(
                "at most ",
                e.bound,
                " s, 1.4 over the fastest mode of the servo and gyro (RK4's stability with a margin of two)",
            ),
        )
    })
}

fn span_error(e: vsc_core::sim::SpanError, t_end: f64, dt: f64) -> PyErr {
    use vsc_core::sim::SpanError as E;
    match e {
        E::NotWhole { span, nearest, .. } if nearest[0] > 0.0 => errors::field(
            "dt",
            dt,
            vsc_core::input::Allowed::WholeFraction {
                of: "t_end",
                span,
                nearest,
            },
        ),
        E::NotWhole { .. } => errors::field("t_end", t_end, "an end > 0 s (at least one step)"),
        E::Step { .. } => errors::field("dt", dt, "a finite step > 0 s"),
        E::TooLong { .. } => errors::field(
            "dt",
            dt,
            vsc_core::input::Allowed::count(
                "a step that fits the span (at most ",
                vsc_core::sim::Span::MAX_STEPS as u64,
                " steps)",
            ),
        ),
        E::Interval { .. } => errors::field("t_end", t_end, "a finite end >= 0 s"),
    }
}

/// Registers the framework's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPulse>()?;
    m.add_class::<PySampled>()?;
    m.add_class::<PyPlant>()?;
    m.add_class::<PyConventional>()?;
    m.add_class::<PyDynamic>()?;
    m.add_class::<PyLaw>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyServo>()?;
    m.add_class::<PyGyro>()?;
    m.add_function(wrap_pyfunction!(step, m)?)?;
    m.add_function(wrap_pyfunction!(gust, m)?)?;
    m.add_function(wrap_pyfunction!(sine, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(frozen::linearize_loop, m)?)?;
    m.add_function(wrap_pyfunction!(frozen::margins, m)?)?;
    Ok(())
}

//! The manifolds, the reaching laws, the controller, the servo and the gyro.

use nalgebra::SVector;
use pyo3::prelude::*;
use vsc_core::blocks::Sensor;
use vsc_core::design::Prototype;
use vsc_core::reaching::ReachingLaw;
use vsc_laws::reaching as laws;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::sensor::SecondOrderSensor;

use crate::errors;

use super::*;

/// The conventional sliding manifold ``sigma = s1 x1 + x2`` (paper eq. 9),
/// regulating the plant to the origin.
///
/// Parameters
/// ----------
/// s1 : array_like, (n1,)
///     The row ``S1``: the sliding mode is ``x1' = (A11 - A12 S1) x1``.
#[pyclass(module = "vsc._vsc", name = "ConventionalManifold", frozen)]
#[derive(Clone, Debug)]
pub struct PyConventional {
    pub(crate) s1: Vec<f64>,
}

#[pymethods]
impl PyConventional {
    #[new]
    fn new(s1: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = matrix_arg(s1, "s1", Some(1), None)?;
        Ok(Self {
            s1: m.iter().copied().collect(),
        })
    }

    fn __repr__(&self) -> String {
        format!("ConventionalManifold(s1={:?})", self.s1)
    }
}

/// The dynamic sliding manifold ``sigma = x2 + W(s) e``, ``e = -h^T x1``,
/// with ``W = P(s)/(s Q'(s))`` (integral action) redesigned by pole
/// placement on the design model (paper eqs. 15-20, Sylvester form): the
/// closed loop's ``2 n1`` poles are those of the prototype (or ``poles``).
///
/// Parameters
/// ----------
/// output : array_like, (n1,)
///     The output row ``h`` (``y = h^T x1``).
/// wn : float
///     The natural frequency, rad/s (> 0); it also scales the design's
///     conditioning.
/// prototype : {"itae", "butterworth", "binomial"}, default "itae"
///     The closed loop's characteristic polynomial, of order ``2 n1``.
/// poles : sequence of complex, optional
///     The ``2 n1`` closed-loop poles instead of a prototype (conjugate
///     pairs).
/// max_cond : float, default 1e8
///     Designs with a larger condition number are refused.
#[pyclass(module = "vsc._vsc", name = "DynamicManifold", frozen)]
#[derive(Clone, Debug)]
pub struct PyDynamic {
    pub(crate) output: Vec<f64>,
    pub(crate) wn: f64,
    pub(crate) prototype: String,
    pub(crate) poles: Option<Vec<num_complex::Complex<f64>>>,
    pub(crate) max_cond: f64,
}

#[pymethods]
impl PyDynamic {
    #[new]
    #[pyo3(signature = (output, wn, prototype = "itae", poles = None, max_cond = 1e8))]
    fn new(
        output: &Bound<'_, PyAny>,
        wn: f64,
        prototype: &str,
        poles: Option<Vec<num_complex::Complex<f64>>>,
        max_cond: f64,
    ) -> PyResult<Self> {
        let h = matrix_arg(output, "output", Some(1), None)?;
        positive("wn", wn)?;
        if !(max_cond > 1.0) {
            return Err(errors::field("max_cond", max_cond, "a number > 1"));
        }
        if !["itae", "butterworth", "binomial"].contains(&prototype) {
            return Err(errors::text_field(
                "prototype",
                prototype,
                "\"itae\", \"butterworth\" or \"binomial\"",
            ));
        }
        if let Some(p) = &poles {
            if let Some(bad) = p.iter().find(|s| !(s.re.is_finite() && s.im.is_finite())) {
                return Err(errors::text_field(
                    "poles",
                    &format!("{bad}"),
                    "finite complex numbers",
                ));
            }
            vsc_core::design::real_polynomial(p).map_err(|e| errors::design("DynamicManifold.poles", e))?;
        }
        Ok(Self {
            output: h.iter().copied().collect(),
            wn,
            prototype: prototype.to_string(),
            poles,
            max_cond,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "DynamicManifold(output={:?}, wn={:?}, prototype={:?})",
            self.output, self.wn, self.prototype
        )
    }
}

impl PyDynamic {
    /// The target polynomial of order `order`, ascending and monic.
    pub(crate) fn target(&self, order: usize) -> PyResult<Vec<f64>> {
        let poly = match &self.poles {
            Some(p) => {
                if p.len() != order {
                    return Err(errors::field(
                        "poles",
                        p.len() as f64,
                        vsc_core::input::Allowed::count("", order as u64, " poles (2 n1)"),
                    ));
                }
                // Complex poles in conjugate pairs, or the target would not
                // be the polynomial of these poles.
                let poly = vsc_core::design::real_polynomial(p)
                    .map_err(|e| errors::design("DynamicManifold.poles", e))?;
                if poly.coeffs().iter().any(|c| !c.is_finite()) {
                    return Err(errors::text_field(
                        "poles",
                        "",
                        "poles whose polynomial is finite",
                    ));
                }
                poly
            }
            None => {
                let proto = match self.prototype.as_str() {
                    "itae" => Prototype::Itae(order),
                    "butterworth" => Prototype::Butterworth(order),
                    _ => Prototype::Binomial(order),
                };
                proto.polynomial(self.wn).map_err(|e| {
                    errors::design(&format!("the {} prototype of order {order}", self.prototype), e)
                })?
            }
        };
        Ok(poly.coeffs().to_vec())
    }
}

/// A reaching law ``sigma' = r(sigma)`` of `vsc-laws`, chosen at run time.
#[derive(Clone, Copy, Debug)]
pub enum AnyLaw {
    /// The relay.
    Sign(laws::Sign),
    /// The boundary layer.
    Saturation(laws::Saturation),
    /// The smooth sigmoid.
    Smooth(laws::Smooth),
    /// Constant plus proportional rate.
    ConstantProportional(laws::ConstantProportional),
    /// Fallaha et al.'s exponential law.
    Exponential(laws::Exponential),
    /// Gao and Hung's power rate.
    PowerRate(laws::PowerRate),
    /// The super-twisting algorithm.
    SuperTwisting(laws::SuperTwisting),
    /// Levant's twisting algorithm.
    Twisting(laws::Twisting),
}

impl ReachingLaw for AnyLaw {
    #[inline]
    fn rate(&self, sigma: f64) -> f64 {
        match self {
            AnyLaw::Sign(l) => l.rate(sigma),
            AnyLaw::Saturation(l) => l.rate(sigma),
            AnyLaw::Smooth(l) => l.rate(sigma),
            AnyLaw::ConstantProportional(l) => l.rate(sigma),
            AnyLaw::Exponential(l) => l.rate(sigma),
            AnyLaw::PowerRate(l) => l.rate(sigma),
            AnyLaw::SuperTwisting(l) => l.rate(sigma),
            AnyLaw::Twisting(l) => l.rate(sigma),
        }
    }

    fn update(&mut self, sigma: f64, h: f64) {
        match self {
            AnyLaw::SuperTwisting(l) => l.update(sigma, h),
            AnyLaw::Twisting(l) => l.update(sigma, h),
            _ => {}
        }
    }

    fn reset(&mut self) {
        match self {
            AnyLaw::SuperTwisting(l) => l.reset(),
            AnyLaw::Twisting(l) => l.reset(),
            _ => {}
        }
    }

    fn layer_width(&self) -> Option<f64> {
        match self {
            AnyLaw::Saturation(l) => l.layer_width(),
            AnyLaw::Smooth(l) => l.layer_width(),
            _ => None,
        }
    }
}

/// A reaching law of the framework: ``sigma' = r(sigma)``.
///
/// Build one with :meth:`sign`, :meth:`saturation`, :meth:`smooth`,
/// :meth:`constant_proportional`, :meth:`exponential`, :meth:`power_rate`,
/// :meth:`super_twisting` or :meth:`twisting`; the parameters and names are those of
/// ``vsc_laws::reaching``.
#[pyclass(module = "vsc._vsc", name = "ReachingLaw", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyLaw {
    pub(crate) inner: AnyLaw,
}

#[pymethods]
impl PyLaw {
    /// ``r = -rho sign(sigma)`` (the relay).
    #[staticmethod]
    fn sign(rho: f64) -> PyResult<Self> {
        Ok(Self {
            inner: AnyLaw::Sign(laws::Sign {
                rho: positive("rho", rho)?,
            }),
        })
    }

    /// ``r = -rho sat(sigma / eps)`` (a boundary layer of width ``eps``).
    #[staticmethod]
    fn saturation(rho: f64, eps: f64) -> PyResult<Self> {
        Ok(Self {
            inner: AnyLaw::Saturation(laws::Saturation {
                rho: positive("rho", rho)?,
                eps: positive("eps", eps)?,
            }),
        })
    }

    /// ``r = -rho tanh(sigma / eps)`` (a smooth boundary layer of width ``eps``).
    #[staticmethod]
    fn smooth(rho: f64, eps: f64) -> PyResult<Self> {
        Ok(Self {
            inner: AnyLaw::Smooth(laws::Smooth {
                rho: positive("rho", rho)?,
                eps: positive("eps", eps)?,
            }),
        })
    }

    /// ``r = -rho sign(sigma) - k sigma``.
    #[staticmethod]
    fn constant_proportional(rho: f64, k: f64) -> PyResult<Self> {
        Ok(Self {
            inner: AnyLaw::ConstantProportional(laws::ConstantProportional {
                rho: positive("rho", rho)?,
                k: positive("k", k)?,
            }),
        })
    }

    /// ``r = -k sign(sigma) / N(sigma)``, ``N = d0 + (1 - d0) exp(-a |sigma|^p)``,
    /// ``0 < d0 < 1`` (Fallaha et al.'s exponential reaching law).
    #[staticmethod]
    fn exponential(k: f64, d0: f64, a: f64, p: f64) -> PyResult<Self> {
        if !(d0 > 0.0 && d0 < 1.0) {
            return Err(errors::field("d0", d0, "in (0, 1)"));
        }
        Ok(Self {
            inner: AnyLaw::Exponential(laws::Exponential {
                k: positive("k", k)?,
                d0,
                a: positive("a", a)?,
                p: positive("p", p)?,
            }),
        })
    }

    /// ``r = -k |sigma|^alpha sign(sigma)``, ``0 < alpha < 1``.
    #[staticmethod]
    fn power_rate(k: f64, alpha: f64) -> PyResult<Self> {
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(errors::field("alpha", alpha, "in (0, 1)"));
        }
        Ok(Self {
            inner: AnyLaw::PowerRate(laws::PowerRate {
                k: positive("k", k)?,
                alpha,
            }),
        })
    }

    /// The super-twisting algorithm ``r = -k1 |sigma|^(1/2) sign(sigma) + v``,
    /// ``v' = -k2 sign(sigma)``.
    #[staticmethod]
    fn super_twisting(k1: f64, k2: f64) -> PyResult<Self> {
        Ok(Self {
            inner: AnyLaw::SuperTwisting(laws::SuperTwisting::new(positive("k1", k1)?, positive("k2", k2)?)),
        })
    }

    /// Levant's twisting algorithm on the rate of sigma: ``r = v``,
    /// ``v' = -r1 sign(sigma) - r2 sign(sigma')``, ``r1 > r2 > 0``; the sign
    /// of ``sigma'`` is that of the last control step's change of sigma.
    #[staticmethod]
    fn twisting(r1: f64, r2: f64) -> PyResult<Self> {
        let r2 = positive("r2", r2)?;
        if !(r1.is_finite() && r1 > r2) {
            return Err(errors::field("r1", r1, "finite and > r2"));
        }
        Ok(Self {
            inner: AnyLaw::Twisting(laws::Twisting::new(r1, r2)),
        })
    }

    /// The prescribed rate ``r(sigma)``.
    fn rate(&self, sigma: f64) -> f64 {
        self.inner.rate(sigma)
    }

    fn __repr__(&self) -> String {
        format!("ReachingLaw({:?})", self.inner)
    }
}

/// A sliding-mode controller: a manifold and a reaching law, composed as
/// ``u = B2^-1 (r(sigma) - drift)`` (equivalent control plus reaching term)
/// on a design model.
///
/// Parameters
/// ----------
/// manifold : ConventionalManifold or DynamicManifold
/// law : ReachingLaw
/// model : RegularPlant, optional
///     What the controller knows (its disturbances are ignored); the
///     flown plant without its disturbances when absent.
#[pyclass(module = "vsc._vsc", name = "Controller", frozen)]
#[derive(Clone)]
pub struct PyController {
    pub(crate) manifold: Manifold,
    pub(crate) law: AnyLaw,
    pub(crate) model: Option<PyPlant>,
}

#[derive(Clone, Debug)]
pub(crate) enum Manifold {
    Conventional(PyConventional),
    Dynamic(PyDynamic),
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (manifold, law, model = None))]
    fn new(manifold: &Bound<'_, PyAny>, law: &Bound<'_, PyAny>, model: Option<PyPlant>) -> PyResult<Self> {
        let manifold = if let Ok(c) = manifold.cast::<PyConventional>() {
            Manifold::Conventional(c.get().clone())
        } else if let Ok(d) = manifold.cast::<PyDynamic>() {
            Manifold::Dynamic(d.get().clone())
        } else {
            return Err(errors::text_field(
                "manifold",
                &manifold
                    .get_type()
                    .name()
                    .map_or_else(|_| "?".into(), |n| n.to_string()),
                "a ConventionalManifold or a DynamicManifold",
            ));
        };
        let law = law.cast::<PyLaw>().map_err(|_| {
            errors::text_field(
                "law",
                &law.get_type()
                    .name()
                    .map_or_else(|_| "?".into(), |n| n.to_string()),
                "a ReachingLaw",
            )
        })?;
        Ok(Self {
            manifold,
            law: law.get().inner,
            model,
        })
    }
}

/// A first-order servo ``delta' = (delta_c - delta) / tau`` with a rate
/// limit (``vsc_plants::actuator::FirstOrderActuator``).
///
/// Parameters
/// ----------
/// tau : float
///     The time constant, s (> 0).
/// rate_limit : float, default inf
///     The largest ``|delta'|`` (> 0).
/// position_limit : float, default inf
///     The largest ``|delta|`` (> 0).
#[pyclass(module = "vsc._vsc", name = "Servo", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyServo {
    pub(crate) inner: FirstOrderActuator,
}

#[pymethods]
impl PyServo {
    #[new]
    #[pyo3(signature = (tau, rate_limit = f64::INFINITY, position_limit = f64::INFINITY))]
    fn new(tau: f64, rate_limit: f64, position_limit: f64) -> PyResult<Self> {
        let a = FirstOrderActuator::new(tau, rate_limit).map_err(|e| plant_error("Servo", e))?;
        let a = if position_limit.is_infinite() && position_limit > 0.0 {
            a
        } else {
            a.with_position_limit(position_limit)
                .map_err(|e| plant_error("Servo", e))?
        };
        Ok(Self { inner: a })
    }
}

/// A second-order gyro on one channel of the plant state:
/// ``y'' = wn^2 (x_k - y) - 2 zeta wn y'`` (``vsc_plants::sensor::SecondOrderSensor``);
/// the other channels are read perfectly.
///
/// Parameters
/// ----------
/// wn : float
///     The natural frequency, rad/s (> 0).
/// zeta : float
///     The damping ratio (> 0).
/// channel : int
///     The plant state it reads (``n1`` for ``x2``).
#[pyclass(module = "vsc._vsc", name = "Gyro", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyGyro {
    pub(crate) sensor: SecondOrderSensor,
    pub(crate) channel: usize,
}

#[pymethods]
impl PyGyro {
    #[new]
    fn new(wn: f64, zeta: f64, channel: &Bound<'_, PyAny>) -> PyResult<Self> {
        let channel = whole(
            "Gyro.channel",
            channel,
            0,
            u64::from(u32::MAX),
            "a state of the plant, 0 or more",
        )?;
        Ok(Self {
            sensor: SecondOrderSensor::new(wn, zeta).map_err(|e| plant_error("Gyro", e))?,
            channel: channel as usize,
        })
    }
}

/// A scalar sensor on run-time channel `k` of an `N`-state plant (the
/// framework's `ChannelSensor` takes its channel as a type parameter).
#[derive(Clone, Copy, Debug)]
pub struct Gyro<const N: usize> {
    pub(crate) sensor: SecondOrderSensor,
    pub(crate) k: usize,
}

impl<const N: usize> Sensor for Gyro<N> {
    type State = SVector<f64, 2>;
    type Input = SVector<f64, N>;
    type Output = SVector<f64, N>;

    #[inline]
    fn output(&self, x: &SVector<f64, 2>, input: &SVector<f64, N>) -> SVector<f64, N> {
        let mut y = *input;
        y[self.k] = Sensor::output(&self.sensor, x, &SVector::<f64, 1>::new(input[self.k]))[0];
        y
    }

    #[inline]
    fn derivative(&self, x: &SVector<f64, 2>, input: &SVector<f64, N>) -> SVector<f64, 2> {
        Sensor::derivative(&self.sensor, x, &SVector::<f64, 1>::new(input[self.k]))
    }
}

//! One on-line design of the DSM inspected: `alv-pitch design --at T`.
//!
//! The design is the flight's own designer at `T` on the nominal design
//! model, with the exact condition number of the normalised Sylvester
//! system; where it is refused (singular or too badly conditioned), the
//! report shows the last good design on the nominal grid before `T`, with
//! `"held": true`. The closed-loop poles are the roots of
//! `D(s) Q(s) - N(s) P(s)` of that design on its plant.

use serde_json::json;
use vsc_core::design::DesignError;
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::poly::Polynomial;
use vsc_laws::dsm::{CompensatorDesigner, Design};

use crate::autopilot::{attitude_designer, attitude_model, rate_designer, rate_model};
use crate::error::{Error, InputError};
use crate::scenario::DsmReading;
use crate::Study;

/// The closed-loop polynomial `D Q - N P` of design `d` on plant `(N, D)`.
pub fn closed_loop(num: &Polynomial, den: &Polynomial, d: &Design<2>) -> Polynomial {
    let w = d.w;
    let q = Polynomial::new(vec![w.den[0], w.den[1], 1.0]);
    let p = Polynomial::new(w.numerator()[..3].to_vec());
    &(den * &q) - &(num * &p)
}

fn report<const N1: usize>(
    study: &Study,
    at: f64,
    designer: &impl CompensatorDesigner<N1, 2>,
    model: &impl RegularForm<N1, 1>,
    plant: impl Fn(&RegularModel<N1, 1>) -> Result<(Polynomial, Polynomial), DesignError>,
) -> Result<serde_json::Value, Error> {
    let nominal = &study.nominal;
    let p = &study.scenario.dsm;
    let (design, held, used) = match designer.design(at, &model.model(at)) {
        Ok(d) => (d, false, at),
        Err(first) => nominal
            .points()
            .iter()
            .rev()
            .filter(|p| p.t <= at)
            .find_map(|p| {
                designer
                    .design(p.t, &model.model(p.t))
                    .ok()
                    .map(|d| (d, true, p.t))
            })
            .ok_or_else(|| InputError::Design {
                context: format!(
                    "dsm: no good design at or before t = {at:?} s with dsm.wn = {:?} and dsm.max_cond = {:?}",
                    p.wn, p.max_cond
                ),
                source: first,
            })?,
    };
    let (num, den) = plant(&model.model(used)).map_err(|source| InputError::Design {
        context: format!("dsm: the design model at t = {used:?} s has no transfer function"),
        source,
    })?;
    let poles = closed_loop(&num, &den, &design)
        .roots()
        .map_err(|e| Error::Internal(format!("the closed-loop poles at t = {used:?} s: {e}")))?;
    let c = nominal.coefficients(at);
    let [a1, a2, a3, b2] = design.w.indices();
    Ok(json!({
        "t": at,
        "wn": study.scenario.dsm.wn,
        "plant": {"Zv": c.zv, "Zq": c.zq, "Ztheta": c.ztheta, "Zdelta": c.zdelta, "Mvz": c.mvz, "Mq": c.mq, "Mdelta": c.mdelta},
        "w": {"a1": a1, "a2": a2, "a3": a3, "b2": b2},
        "p": design.free[0],
        "cond": design.cond,
        "poles": poles.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
        "held": held,
    }))
}

/// The DSM design of `study` at `at` (s) as the JSON object of the spec
/// (section 9).
///
/// # Errors
/// [`InputError`] (exit code 2, as from `simulate`) for a bad `wn` or servo
/// or when no design exists at or before `at`; [`Error::Internal`] if the
/// poles cannot be computed.
pub fn design_at(study: &Study, at: f64) -> Result<serde_json::Value, Error> {
    let s = &study.scenario;
    let p = &s.dsm;
    let tau = s.servo.tau;
    match p.reading {
        DsmReading::Attitude => {
            let model = attitude_model(&study.nominal, tau)?;
            let designer = attitude_designer(p)?;
            report(study, at, &designer, &model, |m| {
                let g = designer.plant(m)?;
                Ok((
                    Polynomial::new(g.num.to_vec()),
                    Polynomial::new(vec![g.den[0], g.den[1], g.den[2], 1.0]),
                ))
            })
        }
        DsmReading::RateAllPoles => {
            let model = rate_model(&study.nominal, tau)?;
            let designer = rate_designer(p)?;
            report(study, at, &designer, &model, |m| {
                let (n, d) = designer.plant(m);
                let mut den = d.as_slice().to_vec();
                den.push(1.0);
                Ok((Polynomial::new(n.as_slice().to_vec()), Polynomial::new(den)))
            })
        }
    }
}

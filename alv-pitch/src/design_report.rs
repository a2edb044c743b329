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
use vsc_laws::dsm::CompensatorDesigner;

use crate::autopilot::{attitude_designer, attitude_model, rate_designer, rate_model};
use crate::error::{Error, Fault, InputError};
use crate::scenario::DsmReading;
use crate::Study;

fn report<const N1: usize>(
    study: &Study,
    at: f64,
    designer: &impl CompensatorDesigner<N1, 2>,
    model: &impl RegularForm<N1, 1>,
    plant: impl Fn(&RegularModel<N1, 1>) -> Result<(Polynomial, Polynomial), DesignError>,
) -> Result<serde_json::Value, Error> {
    let nominal = study.nominal();
    let p = &study.scenario().dsm;
    // At `at`, else the last good design on the nominal grid before it:
    // what the flight's on-line design holds there.
    let grid_before = nominal.points().iter().rev().map(|p| p.t).filter(|&t| t <= at);
    let (used, design) = designer
        .first_good(model, std::iter::once(at).chain(grid_before))
        .map_err(|source| InputError::Design {
            context: format!(
                "dsm: no good design at or before t = {at:?} s with dsm.wn = {:?} and dsm.max_cond = {:?}",
                p.wn, p.max_cond
            ),
            source,
        })?;
    let held = used != at;
    let (num, den) = plant(&model.model(used)).map_err(|source| InputError::Design {
        context: format!("dsm: the design model at t = {used:?} s has no transfer function"),
        source,
    })?;
    let poles = design
        .w
        .closed_loop(&num, &den)
        .roots()
        .map_err(|error| Error::Internal(Fault::Poles { t: used, error }))?;
    let c = nominal.coefficients(at);
    let [a1, a2, a3, b2] = design.w.indices();
    let n = crate::output::json_number;
    Ok(json!({
        "t": n(at),
        "wn": n(study.scenario().dsm.wn),
        "plant": {"Zv": n(c.zv), "Zq": n(c.zq), "Ztheta": n(c.ztheta), "Zdelta": n(c.zdelta), "Mvz": n(c.mvz), "Mq": n(c.mq), "Mdelta": n(c.mdelta)},
        "w": {"a1": n(a1), "a2": n(a2), "a3": n(a3), "b2": n(b2)},
        "p": n(design.free[0]),
        "cond": n(design.cond),
        "poles": poles.iter().map(|z| [n(z.re), n(z.im)]).collect::<Vec<_>>(),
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
    let s = study.scenario();
    let p = &s.dsm;
    let tau = s.servo.tau;
    match p.reading {
        DsmReading::Attitude => {
            let model = attitude_model(study.nominal(), tau)?;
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
            let model = rate_model(study.nominal(), tau)?;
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

//! The autopilots on an `f32` on-board computer against the `f64` truth of
//! the study (truth pitch plane, servo and rate gyro in `f64`; the
//! measurement rounded to `f32` at the computer's input, the command
//! widened at its output: `vsc_core::onboard::OnBoard`). docs/reproduction.md
//! reports what this test measures.
//!
//! # What f32 does to these autopilots
//! `f32` stores the attitude (about 1.5 rad at lift-off) to half an ulp,
//! `2^-24` rad in `[1, 2)`: 6e-8 rad of noise on `theta`, hence on the
//! attitude error `e`. The command sees it through the law's gain from `e`
//! to `delta_c`:
//! - DSM: `Im = delta + W e` with `W`'s feed-through `a1` (-36.7 at lift-off,
//!   shrinking to -9 at 100 s), inside the boundary layer times `rho / eps`
//!   (100), plus `tau_s |a2 - a1 b2|` from the equivalent control: `G` about
//!   3 700 rad of command per rad of attitude.
//! - CSM: `S = q_e + K theta_e` inside the layer times `rho / eps`, through
//!   `1 / M_delta`: `G = K rho / (eps |M_delta|)`.
//!
//! So the command carries a noise of at most `G 2^-24` rad a step (2.2e-4
//! rad, 0.013 deg, for the DSM). It is white at the control rate, and the
//! servo filters it: the attitude, rate and servo metrics move by about 1e-5
//! of their scale or less. But the total variation of `delta_c` sums the
//! noise of every step: it can grow by up to `2 G 2^-24` rad a step, which
//! the tests below bound, and it does grow, by a factor of 70 for the DSM.
//! The flight computer's fix is not wider floats everywhere but the error
//! formed before the rounding (the attitude relative to the command), which
//! this block does not model.

use alv_pitch::scenario::Scenario;
use alv_pitch::study::{Autopilot, Metrics, Study};

/// Half an ulp of `f32` in `[1, 2)`: the rounding of the attitude, rad.
const HALF_ULP_THETA: f64 = f32::EPSILON as f64 / 2.0;

fn study(edit: impl FnOnce(&mut Scenario)) -> Study {
    let mut s = Scenario::default();
    edit(&mut s);
    Study::new(s).unwrap()
}

/// The metrics of `law` with the autopilot in `f64` and on the `f32`
/// computer.
fn compare(st: &Study, law: Autopilot) -> (Metrics, Metrics) {
    let f64_run = st.simulate(law, 0).unwrap().metrics;
    let f32_run = st.simulate_on_board(law, 0, None).unwrap().metrics;
    (f64_run, f32_run)
}

/// Checks the tracking metrics of `b` against `a` (each within the
/// command's noise `g 2^-24` rad, in the metric's units), the total
/// variation of the command within its bound, and the bookkeeping.
/// Returns the growth of the total variation.
fn within(name: &str, st: &Study, a: &Metrics, b: &Metrics, g: f64) -> f64 {
    // The command's noise, rad a step.
    let noise = g * HALF_ULP_THETA;
    // The tracking metrics: the float columns but the last (the total
    // variation, checked below).
    let names = &Metrics::CSV_COLUMNS[2..8];
    // What a command error of `noise` rad can move each metric by, at most:
    // the servo and the airframe pass a command error at unit gain or less
    // into delta, theta and alpha (deg), and q (deg/s) at the servo's
    // bandwidth 1/tau; ITAE integrates t |theta_e| over the horizon.
    let (deg, horizon, tau) = (
        noise.to_degrees(),
        st.scenario().program.horizon,
        st.scenario().servo.tau,
    );
    let bounds = [deg, deg, deg / tau, noise * horizon * horizon / 2.0, deg, deg];
    for ((n, (x, y)), bound) in names.iter().zip(a.floats().iter().zip(b.floats())).zip(bounds) {
        let moved = (x - y).abs();
        println!("{name}: {n}: f64 {x:.6e}, f32 {y:.6e}, moved {moved:.3e} (bound {bound:.3e})");
        assert!(
            moved <= bound,
            "{name}: {n} moved {moved:e} (f64 {x}, f32 {y}; bound {bound:e})"
        );
    }
    let tv = |m: &Metrics| m.tv_delta_c_deg.to_radians();
    let grown = tv(b) - tv(a);
    let tv_bound = 2.0 * noise * a.steps as f64;
    println!(
        "{name}: tv_delta_c_deg: f64 {:.4}, f32 {:.4} (grows by {grown:.3e} rad, bound {tv_bound:.3e})",
        a.tv_delta_c_deg, b.tv_delta_c_deg
    );
    assert!(
        grown > 0.0 && grown <= tv_bound,
        "{name}: TV grew by {grown:e} rad (bound {tv_bound:e})"
    );
    assert_eq!((a.completed, b.completed), (true, true), "{name}: both complete");
    assert_eq!(
        a.held_steps, b.held_steps,
        "{name}: the f32 redesign holds as often"
    );
    assert_eq!(b.held_commands, 0);
    tv(b) / tv(a)
}

#[test]
fn the_dsm_on_an_f32_computer_tracks_as_its_f64_twin_and_its_command_chatters_within_bound() {
    let st = study(|_| {});
    let (a, b) = compare(&st, Autopilot::Dsm);
    let dsm = st.dsm().unwrap();
    // W is largest at lift-off, the first design (it shrinks as the
    // dynamic pressure grows); 10 % for the designs of the first steps.
    let [a1, a2, _, b2] = dsm.manifold.design.current.w.indices();
    let d = &st.scenario().dsm;
    let g = 1.1 * (a1.abs() * d.rho / d.eps + st.scenario().servo.tau * (a2 - a1 * b2).abs());
    let growth = within("DSM", &st, &a, &b, g);
    // The chatter is real: the f32 command's total variation is many times
    // the f64 one (73x measured).
    assert!(growth > 10.0, "the DSM's TV grew {growth}x");
}

#[test]
fn the_csm_on_an_f32_computer_tracks_as_its_f64_twin_and_its_command_chatters_within_bound() {
    // The CSM whose rho exceeds |f12| (with the paper's rho = 0.01 it loses
    // the attitude by 69 deg, and its metrics measure that drift).
    let st = study(|s| s.csm.rho = 0.1);
    let (a, b) = compare(&st, Autopilot::Csm);
    let c = &st.scenario().csm;
    let span = st.span();
    let m_delta = (0..=span.steps)
        .step_by(100)
        .map(|k| st.nominal().coefficients(k as f64 * span.h).mdelta.abs())
        .fold(f64::INFINITY, f64::min);
    let g = 1.1 * c.k * c.rho / (c.eps * m_delta);
    let growth = within("CSM", &st, &a, &b, g);
    assert!(growth > 1.0, "the CSM's TV grew {growth}x");
}

#[test]
fn the_rate_reading_is_refused_on_the_f32_computer_by_name() {
    let st = study(|s| s.dsm.reading = alv_pitch::scenario::DsmReading::RateAllPoles);
    let e = st
        .simulate_on_board(Autopilot::Dsm, 0, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dsm.reading") && e.contains("rate_all_poles"), "{e}");
}

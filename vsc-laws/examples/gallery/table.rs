//! The gallery's flights and table: every manifold of the catalogue on one
//! benchmark plant, with a comparable reaching law, through the public API
//! only (this file is an example: it can use nothing a user crate could
//! not). `vsc-laws/examples/gallery/main.rs` snapshots the table.
//!
//! The plant is the catalogue double integrator `x1' = x2 + f1`,
//! `x2' = u + f2` with a matched `f2 = 0.3 + 0.5 sin 3t` (`|f2| <= 0.8`)
//! and an unmatched `f1 = 0.2` from `t = 5` s, flown from `(1, 0)` for 15 s
//! at a 1 ms control period (RK4, zero-order hold). Each controller designs
//! on the undisturbed plant. Every manifold gets the boundary-layer law
//! `rho = 2`, `eps = 0.01` (its layer in the manifold's own unit), except
//! where the row names another law.

use nalgebra::{Matrix1, SVector, Vector1};
use vsc_core::controller::SmcController;
use vsc_core::design::Prototype;
use vsc_core::feedback::{FeedbackLoop, LoopState};
use vsc_core::frozen::linearize;
use vsc_core::manifold::{Regulation, SlidingManifold};
use vsc_core::margins::margins;
use vsc_core::plant::{RegularForm, RegularPlant};
use vsc_core::sim::{simulate, ClosedLoop, Flow, Rk4, Span};
use vsc_core::state::StateVector;
use vsc_laws::csm::RegularManifold;
use vsc_laws::discrete::SampledManifold;
use vsc_laws::dsm::{DynamicManifold, PolePlacementDesigner};
use vsc_laws::integral::IntegralManifold;
use vsc_laws::reaching::{ConstantProportional, Saturation, SuperTwisting, Twisting};
use vsc_laws::terminal::{FastTerminalManifold, NonsingularTerminalManifold, TerminalManifold};
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

/// The control period and integration step, s.
pub const H: f64 = 1e-3;
/// The flight's end, s.
pub const T_END: f64 = 15.0;
/// When the unmatched `f1` starts, s.
pub const F1_START: f64 = 5.0;
/// The steady window over which the steady error is taken, s.
pub const STEADY: (f64, f64) = (12.0, 15.0);
/// The start.
pub const X0: [f64; 2] = [1.0, 0.0];
/// The law of every manifold row.
pub const LAW: Saturation = Saturation { rho: 2.0, eps: 0.01 };
/// Every how many steps the figure's curves keep a point.
pub const FIGURE_EVERY: usize = 20;

/// The benchmark plant, disturbed.
pub fn plant() -> DoubleIntegrator {
    DoubleIntegrator {
        f1: Signal::pulse(Pulse::step_from(0.2, F1_START)),
        f2: Signal::sum(&[Pulse::step_from(0.3, 0.0), Pulse::sine_from(0.5, 3.0, 0.0)]).expect("two pulses"),
    }
}

/// What is measured of one flight.
#[derive(Clone, Debug)]
pub struct Row {
    /// The manifold and its law.
    pub name: &'static str,
    /// The paper it comes from.
    pub source: &'static str,
    /// The first time `|sigma| <= eps` (0 when it starts there), s.
    pub reaching: f64,
    /// The largest `|x1|` over the steady window (with `f1` on).
    pub steady: f64,
    /// The total variation of `u` over the flight.
    pub tv_u: f64,
    /// The largest `|u|`.
    pub peak_u: f64,
    /// The frozen-time phase margin at the end, deg, or why there is none.
    pub phase_margin: Result<f64, String>,
    /// The frozen-time delay margin at the end, ms, or why there is none.
    pub delay_margin: Result<f64, String>,
    /// `(t, x1, |sigma|)` every [`FIGURE_EVERY`] steps, for the figure.
    pub curve: Vec<(f64, f64, f64)>,
}

/// Why a row has no margins, known before the flight: the law switches at
/// `sigma = 0`, or keeps a memory the loop state does not carry.
pub type NoMargins = Option<&'static str>;

/// Flies `sys` from `x0`, with `sigma(t, x)` read from its stacked state,
/// and measures it; margins from the frozen loop at the end unless
/// `no_margins` gives the reason there are none.
pub fn measure<L>(
    name: &'static str,
    source: &'static str,
    mut sys: L,
    x0: L::State,
    sigma: impl Fn(f64, &[f64]) -> f64,
    no_margins: NoMargins,
) -> Row
where
    L: ClosedLoop + Clone,
    L::State: StateVector<Scalar = f64>,
    L::Control: StateVector<Scalar = f64>,
{
    let (mut reaching, mut steady, mut tv, mut peak) = (f64::NAN, 0.0f64, 0.0f64, 0.0f64);
    let mut last_u: Option<f64> = None;
    let mut curve = Vec::new();
    let mut k = 0usize;
    let span = Span::new(0.0, T_END, H).expect("a valid span");
    let end = simulate(&mut sys, &Rk4, x0, &span, |st| {
        let x = st.x.as_slice();
        let u = st.u.as_slice()[0];
        let s = sigma(st.t, x);
        if reaching.is_nan() && s.abs() <= LAW.eps {
            reaching = st.t;
        }
        if st.t >= STEADY.0 {
            steady = steady.max(x[0].abs());
        }
        if let Some(p) = last_u {
            tv += (u - p).abs();
        }
        last_u = Some(u);
        peak = peak.max(u.abs());
        if k.is_multiple_of(FIGURE_EVERY) {
            curve.push((st.t, x[0], s.abs()));
        }
        k += 1;
        Flow::Continue
    });
    // The frozen loop is the flight's small-signal model only where the
    // law is in its linear regime: inside the boundary layer.
    let s_end = sigma(end.t, end.x.as_slice());
    let margins = match no_margins {
        Some(why) => Err(why.to_string()),
        None if s_end.abs() >= LAW.eps => Err(format!(
            "its end state is outside the boundary layer (|sigma| = {} at {T_END} s, eps = {}): the law is saturated, the loop is not in its linear regime",
            sig3(s_end.abs()),
            LAW.eps
        )),
        None => match linearize(&sys, end.t, H, &end.x) {
            Err(e) => Err(format!("{e}")),
            Ok(frozen) => match frozen.loop_at_input(0).map(|l| margins(&l)) {
                Some(Ok(m)) => {
                    let s = m.summary();
                    Ok((s.pm_deg, s.delay_margin * 1e3))
                }
                Some(Err(e)) => Err(format!("{e}")),
                None => Err("the loop has no command channel 0".to_string()),
            },
        },
    };
    let (phase_margin, delay_margin) = match margins {
        Ok((pm, dm)) => (Ok(pm), Ok(dm)),
        Err(why) => (Err(why.clone()), Err(why)),
    };
    Row {
        name,
        source,
        reaching,
        steady,
        tv_u: tv,
        peak_u: peak,
        phase_margin,
        delay_margin,
        curve,
    }
}

/// Builds the loop of `manifold` and `law` on the benchmark plant, with the
/// manifold's states `z0` at the start, and measures it.
macro_rules! row {
    ($name:expr, $source:expr, $manifold:expr, $law:expr, $z0:expr, $no_margins:expr) => {{
        let manifold = $manifold;
        let sys = FeedbackLoop::new(
            RegularPlant::new(plant()),
            SmcController::new(DoubleIntegrator::default(), manifold.clone(), $law),
        );
        let x0 = sys.stack(&LoopState {
            plant: SVector::<f64, 2>::new(X0[0], X0[1]),
            actuator: SVector::<f64, 0>::zeros(),
            sensor: SVector::<f64, 0>::zeros(),
            controller: $z0,
        });
        let probe = sys.clone();
        let sigma = move |t: f64, x: &[f64]| {
            let p = probe.parts(x);
            let x1 = Vector1::new(p.plant[0]);
            let x2 = Vector1::new(p.plant[1]);
            SlidingManifold::<1, 1>::sigma(
                &manifold,
                &SlidingManifold::<1, 1>::sample(&manifold, t),
                &x1,
                &x2,
                &p.controller,
            )[0]
        };
        measure($name, $source, sys, x0, sigma, $no_margins)
    }};
}

/// Every row of the gallery.
pub fn fly_all() -> Vec<Row> {
    let model = DoubleIntegrator::default().model(0.0);
    let none = SVector::<f64, 0>::zeros();
    let itae2 = Prototype::Itae(2).polynomial(2.0).expect("ITAE of order 2");
    let designer = PolePlacementDesigner::<1, 1>::new(Vector1::new(1.0), [0.0], itae2.coeffs(), 2.0, 1e8)
        .expect("a placeable design");
    let dsm =
        DynamicManifold::new(Vector1::new(1.0), Regulation, designer, &model).expect("the first design");
    let integral = IntegralManifold::new(Vector1::new(4.0), 4.0, DoubleIntegrator::default());
    let z_integral = integral.initial_state(X0[1]);
    let terminal = TerminalManifold::new(2.0, 0.5, 1e-6).expect("valid");
    let fast = FastTerminalManifold::new(2.0, 1.0, 0.5, 1e-6).expect("valid");
    // beta = 2.5^(5/3): 1 s from x1 = 1 on the manifold, as the terminal row.
    let nonsingular =
        NonsingularTerminalManifold::new(2.5f64.powf(5.0 / 3.0), 5.0 / 3.0, 1e-6).expect("valid");
    let sampled = SampledManifold::new(Matrix1::new(2.0), H, &model).expect("a valid period");
    let csm = RegularManifold::new(Matrix1::new(2.0), Regulation);
    const SWITCHING: &str = "the law switches at sigma = 0 (no boundary layer): a frozen loop would see its proportional part only";
    const MEMORY: &str = "the law's memory v is not a loop state, and switches at sigma = 0";
    vec![
        row!(
            "conventional, sigma = x2 + 2 x1",
            "Utkin 1977; paper eq. 4",
            csm.clone(),
            LAW,
            none,
            None
        ),
        row!(
            "dynamic, x2 + W(s) x1, ITAE-2 at 2 rad/s",
            "paper eq. 12-15",
            dsm,
            LAW,
            SVector::<f64, 1>::zeros(),
            None
        ),
        row!(
            "integral, nominal u0 = -(4 x1 + 4 x2)",
            "Utkin and Shi 1996",
            integral,
            LAW,
            z_integral,
            None
        ),
        row!(
            "terminal, beta 2, gamma 1/2",
            "Man, Paplinski and Wu 1994",
            terminal,
            LAW,
            none,
            None
        ),
        row!(
            "fast terminal, alpha 2, beta 1, gamma 1/2",
            "Yu and Man 2002",
            fast,
            LAW,
            none,
            None
        ),
        row!(
            "nonsingular terminal, beta 4.6, gamma 5/3",
            "Feng, Yu and Man 2002",
            nonsingular,
            LAW,
            none,
            None
        ),
        row!(
            "sampled x2 + 2 x1, Gao's law q 20, eps 2",
            "Gao, Wang and Homaifa 1995",
            sampled,
            ConstantProportional { rho: 2.0, k: 20.0 },
            none,
            Some(SWITCHING)
        ),
        row!(
            "conventional, super-twisting k1 1.84, k2 1.65",
            "Levant 1993",
            csm.clone(),
            SuperTwisting::new(1.84, 1.65),
            none,
            Some(MEMORY)
        ),
        row!(
            "conventional, twisting r1 4, r2 2",
            "Levant 1993",
            csm,
            Twisting::new(4.0, 2.0),
            none,
            Some(MEMORY)
        ),
    ]
}

/// `v` to 3 significant digits, in a fixed form (so that a change of the
/// last bits of a libm does not move the text, and a change of behaviour
/// does).
pub fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    format!("{v:.2e}")
}

/// The table as Markdown, with the reasons for the rows without margins
/// as footnotes.
pub fn render(rows: &[Row]) -> String {
    let mut reasons: Vec<String> = Vec::new();
    let mut note = |why: &str| -> String {
        let i = match reasons.iter().position(|r| r == why) {
            Some(i) => i,
            None => {
                reasons.push(why.to_string());
                reasons.len() - 1
            }
        };
        format!("n/a ({})", i + 1)
    };
    let mut out = String::from(
        "| manifold and law | source | reaching (s) | steady max abs x1 | TV of u | peak abs u | PM (deg) | delay margin (ms) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let pm = match &r.phase_margin {
            Ok(v) => format!("{v:.1}"),
            Err(why) => note(why),
        };
        let dm = match &r.delay_margin {
            Ok(v) => format!("{v:.3}"),
            Err(why) => note(why),
        };
        out += &format!(
            "| {} | {} | {:.3} | {} | {} | {} | {} | {} |\n",
            r.name,
            r.source,
            r.reaching,
            sig3(r.steady),
            sig3(r.tv_u),
            sig3(r.peak_u),
            pm,
            dm
        );
    }
    out.push('\n');
    for (i, why) in reasons.iter().enumerate() {
        out += &format!("({}) {why}.\n", i + 1);
    }
    out
}

//! The study's dispersed DSM flights on the framework's generic engine
//! (`vsc_core::campaign::fly_loops` with six `Measures` columns), one run a
//! time on one thread: a target for callgrind, to compare what a flight-step
//! costs there with the study's own engine on the same loop
//! (`alv-pitch monte-carlo --law dsm --lanes 1 --threads 1`), and so what the
//! generic measures cost (docs/campaigns.md, "Campaigns of your own plant").
//!
//! Run: `cargo run --release -p alv-pitch --example framework_engine -- 64`
use alv_pitch::{Autopilot, Flight, Scenario, Study};
use vsc_core::campaign::{fly_loops, Channels, Fold, Measure, Measures, Plan};
use vsc_core::sim::{Rk4, Step};

/// The study's loop of the attitude DSM.
type Dsm<'a> = alv_pitch::study::PitchLoop<'a, alv_pitch::autopilot::DsmController<'a>>;

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let study = Study::new(Scenario::default()).expect("the default scenario is valid");
    let plan = Plan {
        runs,
        seed: 7,
        threads: 1,
        ..Plan::default()
    };
    // Built before the flights, as the study's engine builds each group's.
    let truths: Vec<_> = (0..runs)
        .map(|i| {
            let draw = study.scenario().dispersions.draw(plan.seed, i as u64);
            study
                .truth(&draw.apply(study.scenario()))
                .expect("a dispersed truth")
        })
        .collect();
    let autopilots = study
        .autopilots(&[Autopilot::Dsm])
        .expect("the DSM's design exists");
    // The loop type, from the nominal flight.
    let Flight::Dsm(nominal) = autopilots
        .flight(&study, Autopilot::Dsm, None)
        .expect("a DSM flight")
    else {
        panic!("the default reading is the attitude DSM");
    };
    let typed = std::env::args().nth(2).as_deref() == Some("typed");
    let boxed = Measures::of(&nominal)
        .peak("q_peak", |s| s.x[1])
        .peak("theta_peak", |s| s.x[2])
        .rms("q_rms", |s| s.x[1])
        .integral("theta_int", |s| s.x[2])
        .final_value("theta_end", |s| s.x[2])
        .at("theta_at_40", 40.0, |s| s.x[2])
        .lost_when(|s| !s.x[2].is_finite() || s.x[2].abs() > 3.0);
    let fast = Channels::new(
        [
            "q_peak",
            "theta_peak",
            "q_rms",
            "theta_int",
            "theta_end",
            "theta_at_40",
        ],
        [
            Fold::Peak,
            Fold::Peak,
            Fold::Rms,
            Fold::Integral,
            Fold::Final,
            Fold::At(40.0),
        ],
        |s: &Step<'_, Dsm<'_>>| [s.x[1], s.x[2], s.x[1], s.x[2], s.x[2], s.x[2]],
    )
    .lost_when(|s: &Step<'_, Dsm<'_>>| !s.x[2].is_finite() || s.x[2].abs() > 3.0);
    if typed {
        campaign(&study, &autopilots, &truths, &plan, &fast);
    } else {
        campaign(&study, &autopilots, &truths, &plan, &boxed);
    }
}

/// Flies the campaign with `measures` and prints what it found.
fn campaign<'a, M>(
    study: &'a Study,
    autopilots: &alv_pitch::study::Autopilots<'a>,
    truths: &'a [alv_pitch::study::Truth],
    plan: &Plan,
    measures: &M,
) where
    M: Measure<Dsm<'a>>,
{
    let span = study.span();
    let runs = plan.runs;
    let mut lost = 0;
    let mut sum = 0.0;
    let report = fly_loops(
        plan,
        &span,
        &Rk4,
        measures,
        |i, _| {
            let Flight::Dsm(l) = autopilots.flight(study, Autopilot::Dsm, Some(&truths[i]))? else {
                unreachable!("the attitude DSM");
            };
            let x0 = l.state(study.on_the_pad());
            Ok::<_, alv_pitch::InputError>((l, x0))
        },
        |r| {
            lost += usize::from(r.lost_at.is_some());
            sum += r.values[0].unwrap_or(0.0);
            Ok(())
        },
    )
    .expect("every run flies");
    println!(
        "{} DSM runs of {} steps on the framework's engine in {:.2} s: {lost} lost, mean peak q {:.4} rad/s",
        report.runs,
        span.steps,
        report.elapsed.as_secs_f64(),
        sum / runs as f64
    );
}

//! A family of loops generic over the scalar (`Dispersed`), flown in lanes
//! with the bytes of its runs flown alone; typed channels and the folds of a
//! series against the boxed measures.

use super::*;

/// `x' = -k x + 1` over any scalar: `f64` for one run, `Lanes<8>` for eight.
struct LagOf<T> {
    k: T,
}

impl<T: vsc_core::scalar::Real> Dynamics for LagOf<T> {
    type State = SVector<T, 1>;
    type Sample = ();
    fn sample(&self, _t: f64) {}
    fn derivative(&self, _: &(), x: &SVector<T, 1>) -> SVector<T, 1> {
        SVector::<T, 1>::new(-self.k * x[0] + vsc_core::scalar::convert::<f64, T>(1.0))
    }
}

/// The columns of [`measures`], in order, and their folds.
const NAMES: [&str; 7] = ["k", "x_end", "x_peak", "x_int", "x_rms", "x_at_1", "x_at_20"];
const FOLDS: [Fold; 7] = [
    Fold::Final,
    Fold::Final,
    Fold::Peak,
    Fold::Integral,
    Fold::Rms,
    Fold::At(1.0),
    Fold::At(20.0),
];

/// The lag of [`measures`] as a family generic over the scalar: the same
/// columns, a gain a run, lost (when `lost_above` is set) once `x` exceeds
/// it, and a draw refused at run `refuse`.
struct Lags {
    lost_above: Option<f64>,
    refuse: Option<usize>,
}

impl Dispersed<7> for Lags {
    type Draw = f64;
    type Error = String;
    type Loop<T: Real> = Autonomous<LagOf<T>>;
    fn names(&self) -> [&str; 7] {
        NAMES
    }
    fn folds(&self) -> [Fold; 7] {
        FOLDS
    }
    fn draw(&self, run: usize, rng: &mut vsc_core::campaign::ChaCha8Rng) -> Result<f64, String> {
        if self.refuse == Some(run) {
            return Err(format!("run {run} refused"));
        }
        Ok(gain(rng))
    }
    fn build<T: Real>(&self, draws: &[&f64]) -> (Autonomous<LagOf<T>>, SVector<T, 1>) {
        (
            Autonomous(LagOf {
                k: T::from_lanes(|l| *draws[l]),
            }),
            SVector::zeros(),
        )
    }
    fn channels<T: Real>(&self, s: &vsc_core::sim::Step<'_, Autonomous<LagOf<T>>>) -> [T; 7] {
        let x = s.x[0];
        [s.system.0.k, x, x, x, x, x, x]
    }
    fn lost<T: Real>(&self, s: &vsc_core::sim::Step<'_, Autonomous<LagOf<T>>>) -> T::Mask {
        match self.lost_above {
            Some(b) => s.x[0].gt(T::from_f64(b)),
            None => <T::Mask as vsc_core::scalar::Mask>::splat(false),
        }
    }
}

/// The CSV of the family's campaign flown `lanes` at a time.
fn dispersed(plan: &Plan, family: &Lags, lanes: usize) -> Result<String, CampaignError<String>> {
    let mut csv = CsvSink::with_columns(Vec::new(), &family.names());
    fly_dispersed(plan, &span(), &Rk4, family, lanes, |r| {
        csv.write(r).map_err(|e| e.to_string())
    })?;
    Ok(String::from_utf8(csv.finish().unwrap()).unwrap())
}

#[test]
fn a_family_generic_over_the_scalar_flies_in_lanes_with_the_bytes_of_its_runs_flown_alone() {
    // The reference: the boxed measures over the f64 loop, one run at a
    // time (another flight and another fold than the family's).
    for lost_above in [None, Some(0.6)] {
        let mut m = measures();
        if let Some(b) = lost_above {
            m = m.lost_when(move |s| s.x[0] > b);
        }
        let plan = Plan {
            runs: 61,
            seed: 17,
            threads: 2,
            ..Plan::default()
        };
        let (alone, records) = flown(&plan, &m);
        if lost_above.is_some() {
            // Some lanes of a group are lost (k < 1/0.6) and others fly on.
            let lost = records.iter().filter(|r| r.lost_at.is_some()).count();
            assert!(lost > 5 && lost < 56, "{lost} of 61 lost");
        }
        let family = Lags {
            lost_above,
            refuse: None,
        };
        for lanes in [0, 1, 3, 4, 8] {
            for threads in [1, 2] {
                let plan = Plan { threads, ..plan };
                assert_eq!(
                    dispersed(&plan, &family, lanes).unwrap(),
                    alone,
                    "lanes {lanes}, threads {threads}, lost above {lost_above:?}"
                );
            }
        }
        // Shards of the lanes, joined, are the whole campaign.
        let mut joined = String::new();
        for k in 1..=3 {
            let plan = Plan {
                shard: Shard::new(k, 3).unwrap(),
                ..plan
            };
            let text = dispersed(&plan, &family, 8).unwrap();
            let body = text.split_once('\n').unwrap();
            if k == 1 {
                joined.push_str(body.0);
                joined.push('\n');
            }
            joined.push_str(body.1);
        }
        assert_eq!(joined, alone);
    }
}

#[test]
fn a_refused_draw_stops_the_lanes_at_its_run_after_the_runs_before_it() {
    for lanes in [1, 8] {
        let family = Lags {
            lost_above: None,
            refuse: Some(13),
        };
        let plan = Plan {
            runs: 40,
            seed: 3,
            threads: 2,
            ..Plan::default()
        };
        let mut got = Vec::new();
        let e = fly_dispersed(&plan, &span(), &Rk4, &family, lanes, |r| {
            got.push(r.run);
            Ok::<_, String>(())
        })
        .unwrap_err();
        match e {
            CampaignError::Run { run, source } => {
                assert_eq!(run, 13);
                assert_eq!(source, "run 13 refused");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(got, (0..13).collect::<Vec<_>>(), "lanes {lanes}");
    }
    let family = Lags {
        lost_above: None,
        refuse: None,
    };
    match dispersed(&Plan::default(), &family, 9) {
        Err(CampaignError::Plan(e)) => {
            assert_eq!((e.field, e.value.as_str()), ("lanes", "9"));
            assert!(e.to_string().contains("lanes = 9"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn typed_channels_fold_to_the_bytes_of_boxed_measures() {
    // The fast form (one closure a step, compiled into the loop) and the
    // boxed columns give the same records, losses included.
    for lost in [false, true] {
        let boxed = if lost {
            measures().lost_when(|s| s.x[0] > 0.6)
        } else {
            measures()
        };
        let plan = Plan {
            runs: 80,
            seed: 13,
            threads: 2,
            ..Plan::default()
        };
        let (a, _) = flown(&plan, &boxed);
        let typed = Channels::new(NAMES, FOLDS, |s: &vsc_core::sim::Step<'_, Sys>| {
            let x = s.x[0];
            [s.system.0.k, x, x, x, x, x, x]
        });
        let mut csv = CsvSink::new(Vec::new(), &boxed);
        let make = |_: usize, rng: &mut vsc_core::campaign::ChaCha8Rng| {
            Ok::<_, std::io::Error>((Autonomous(Lag { k: gain(rng) }), SVector::<f64, 1>::zeros()))
        };
        if lost {
            let typed = typed.lost_when(|s: &vsc_core::sim::Step<'_, Sys>| s.x[0] > 0.6);
            fly_loops(&plan, &span(), &Rk4, &typed, make, |r| csv.write(r)).unwrap();
        } else {
            fly_loops(&plan, &span(), &Rk4, &typed, make, |r| csv.write(r)).unwrap();
        }
        let b = String::from_utf8(csv.finish().unwrap()).unwrap();
        assert_eq!(a, b, "lost: {lost}");
    }
}

#[test]
fn a_fold_of_a_series_is_the_fold_a_flight_makes_of_its_steps() {
    // 1, 2, 3, 4 at h = 0.5 from t = 0: the last step observed is not
    // integrated (left rectangles), the RMS is over the four observed.
    let short = Span {
        t0: 0.0,
        h: 0.5,
        steps: 3,
    };
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(Fold::Integral.of_series(&short, v), Some(3.0));
    assert_eq!(Fold::Rms.of_series(&short, v), Some((30.0f64 / 4.0).sqrt()));
    assert_eq!(Fold::Peak.of_series(&short, [1.0, -5.0, 3.0]), Some(5.0));
    assert!(Fold::Peak
        .of_series(&short, [1.0, f64::NAN, 3.0])
        .unwrap()
        .is_nan());
    assert_eq!(Fold::Final.of_series(&short, v), Some(4.0));
    assert_eq!(Fold::At(1.0).of_series(&short, v), Some(3.0));
    assert_eq!(Fold::At(5.0).of_series(&short, v), None);
    // A flight of the lag folds its steps as the series of its recorded
    // states does, to the bit.
    let m = Measures::<Sys>::new()
        .integral("x_int", |s| s.x[0])
        .rms("x_rms", |s| s.x[0]);
    let mut sys = Autonomous(Lag { k: 1.5 });
    let flown = vsc_core::campaign::fly_loop(&mut sys, &Rk4, SVector::zeros(), &span(), &m, 0);
    let mut xs = Vec::new();
    vsc_core::sim::simulate(
        &mut Autonomous(Lag { k: 1.5 }),
        &Rk4,
        SVector::zeros(),
        &span(),
        |s| {
            xs.push(s.x[0]);
            vsc_core::sim::Flow::Continue
        },
    );
    assert_eq!(
        flown.values,
        vec![
            Fold::Integral.of_series(&span(), xs.iter().copied()),
            Fold::Rms.of_series(&span(), xs.iter().copied())
        ]
    );
}

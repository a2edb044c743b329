//! The engine's order and failures: a failing run comes back after the runs
//! before it, a cancelled token stops the campaign, the scheduler writes in
//! order within its window, groups of runs reach the sink run by run.

use super::*;

#[test]
fn a_failing_run_comes_back_after_the_runs_before_it() {
    for threads in [1, 2] {
        let got = Mutex::new(Vec::new());
        let e = fly(
            &Plan {
                runs: 500,
                threads,
                ..Plan::default()
            },
            |i, _| {
                if i == 37 {
                    Err(format!("no plant for run {i}"))
                } else {
                    Ok(i)
                }
            },
            |i, r| {
                assert_eq!(i, r);
                got.lock().unwrap().push(i);
                Ok(())
            },
        )
        .unwrap_err();
        assert!(matches!(e, CampaignError::Run { run: 37, .. }), "{e:?}");
        assert_eq!(e.to_string(), "run 37: no plant for run 37");
        assert_eq!(*got.lock().unwrap(), (0..37).collect::<Vec<_>>());
    }
}

#[test]
fn a_cancelled_token_interrupts_the_campaign() {
    let c = Cancel::new();
    c.cancel();
    let mut n = 0;
    let e = c
        .scope(|| {
            fly(
                &Plan {
                    runs: 100,
                    threads: 2,
                    ..Plan::default()
                },
                |i, _| Ok::<_, String>(i),
                |_, _| {
                    n += 1;
                    Ok(())
                },
            )
        })
        .unwrap_err();
    assert!(matches!(e, CampaignError::Interrupted), "{e:?}");
    assert_eq!(n, 0);
}

#[test]
fn the_scheduler_writes_in_order_within_its_window_and_stops_on_errors_and_panics() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        // A window of 0 is taken as 1 (a group at a time), a huge one as no bound.
        for (groups, size, window) in [
            (0, 4, 8),
            (1, 4, 4),
            (50, 4, 8),
            (37, 1, 1),
            (20, 8, 64),
            (9, 3, 0),
            (30, 2, usize::MAX),
        ] {
            let first = |g: usize| 100 + g * size;
            let started = AtomicUsize::new(0);
            let mut written = Vec::new();
            in_order(
                &pool,
                groups,
                first,
                window,
                |g| {
                    started.fetch_add(1, Ordering::SeqCst);
                    // Later groups are faster: they finish out of order.
                    std::thread::sleep(Duration::from_micros(((groups - g) % 5) as u64 * 200));
                    Ok::<_, String>(g)
                },
                |g| {
                    if g == 0 {
                        // A slow write: the workers would race ahead here.
                        std::thread::sleep(Duration::from_millis(15));
                    }
                    // Nothing starts a window or more past the first unwritten run.
                    let n = started.load(Ordering::SeqCst);
                    let bound = (window.max(1).div_ceil(size).saturating_add(threads)).max(1);
                    assert!(
                        n <= g + bound,
                        "group {g} written with {n} started ({threads} threads)"
                    );
                    written.push(g);
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(written, (0..groups).collect::<Vec<_>>(), "{threads} threads");
        }
        // An error of a group, or of a write, comes back after the groups before it.
        for failing_write in [false, true] {
            let started = AtomicUsize::new(0);
            let mut written = Vec::new();
            let e = in_order(
                &pool,
                1000,
                |g| g,
                4,
                |g| {
                    started.fetch_add(1, Ordering::SeqCst);
                    if g == 9 && !failing_write {
                        return Err(format!("group {g} failed"));
                    }
                    Ok(g)
                },
                |g| {
                    if g == 9 {
                        return Err(format!("write {g} failed"));
                    }
                    written.push(g);
                    Ok(())
                },
            )
            .unwrap_err();
            assert!(e.contains(" 9 failed"), "{e}");
            assert_eq!(written, (0..9).collect::<Vec<_>>());
            let n = started.load(Ordering::SeqCst);
            assert!((10..=9 + 4 + threads).contains(&n), "{n} started");
        }
        // A panicking group while the others wait at the window: the panic
        // comes back (no worker waits for ever).
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            in_order(
                &pool,
                100,
                |g| g,
                2,
                |g| {
                    if g == 0 {
                        std::thread::sleep(Duration::from_millis(20));
                        panic!("group 0 broke");
                    }
                    Ok::<_, String>(g)
                },
                |_| Ok(()),
            )
        }));
        let payload = caught.expect_err("the panic is resumed");
        let text = payload.downcast_ref::<&str>().copied().unwrap_or_default();
        assert_eq!(text, "group 0 broke");
    }
}

#[test]
fn groups_of_runs_reach_the_sink_run_by_run_as_single_runs_do() {
    // A caller that flies several runs at once (lanes) gets ranges of
    // consecutive runs; the sink sees the same sequence as `fly`'s.
    let draw = |i: usize| gain(&mut run_rng(21, i as u64));
    for threads in [1, 2] {
        for shard in [Shard::WHOLE, Shard::new(2, 3).unwrap()] {
            let plan = Plan {
                runs: 50,
                seed: 21,
                shard,
                threads,
            };
            let mut single = Vec::new();
            fly(
                &plan,
                |_, rng| Ok::<_, String>(gain(rng)),
                |i, k| {
                    single.push((i, k));
                    Ok(())
                },
            )
            .unwrap();
            for size in [1, 3, 8, 64] {
                let mut grouped = Vec::new();
                let seen = Mutex::new(Vec::new());
                let r = fly_groups(
                    &plan,
                    size,
                    |runs| {
                        assert!(runs.len() <= size && !runs.is_empty());
                        seen.lock().unwrap().push(runs.clone());
                        Ok::<_, String>(runs.map(draw).collect())
                    },
                    |i, k| {
                        grouped.push((i, k));
                        Ok(())
                    },
                )
                .unwrap();
                assert_eq!(r.runs, plan.range().len());
                assert_eq!(grouped, single, "size {size}, {threads} threads, shard {shard}");
                let mut starts: Vec<usize> = seen.into_inner().unwrap().iter().map(|g| g.start).collect();
                starts.sort_unstable();
                let expected: Vec<usize> = plan.range().step_by(size).collect();
                assert_eq!(starts, expected, "groups start every {size} runs of the shard");
            }
        }
    }
    // A group's error is its first run's; a size of 0 is refused by name.
    let plan = Plan {
        runs: 20,
        threads: 2,
        ..Plan::default()
    };
    let e = fly_groups(
        &plan,
        4,
        |runs| {
            if runs.contains(&9) {
                Err("bad group")
            } else {
                Ok(runs.collect())
            }
        },
        |_, _| Ok(()),
    )
    .unwrap_err();
    assert!(matches!(e, CampaignError::Run { run: 8, .. }), "{e:?}");
    let e = fly_groups(
        &plan,
        0,
        |runs| Ok::<_, String>(runs.collect()),
        |_, _: usize| Ok(()),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("group size") && e.to_string().contains('0'),
        "{e}"
    );
}

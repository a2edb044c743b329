//! Integration tests of vsc-laws on catalogue plants.
//!
//! The per-step path is checked for allocations with a counting global
//! allocator (one per test binary, so this file holds every test that needs
//! it).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use approx::assert_relative_eq;
use nalgebra::{Matrix1, SVector, Vector1};
use vsc_core::controller::{RegularLoop, SmcController};
use vsc_core::design::Prototype;
use vsc_core::reaching::ReachingLaw;
use vsc_core::sim::{zoh_step, Rk4};
use vsc_laws::csm::{polynomial_gains, ErrorManifold, Reference, RegularManifold};
use vsc_laws::dsm::{
    Compensator, CompensatorDesigner, Design, DynamicManifold, OnlineDesign, PolePlacementDesigner,
};
use vsc_laws::reaching::{
    ConstantProportional, Exponential, PowerRate, ReachingBound, Saturation, Sign, Smooth, SuperTwisting,
};
use vsc_plants::catalog::{Disturbance, DoubleIntegrator};

// Counts allocations of the current thread only, so that tests running in
// parallel do not see each other's allocations.
struct Counting;
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const H: f64 = 1e-3;

fn csm_loop<L: ReachingLaw>(
    plant: DoubleIntegrator,
    lambda: f64,
    law: L,
) -> RegularLoop<DoubleIntegrator, impl vsc_core::manifold::SlidingManifold<1, 1>, L, 1, 1> {
    let manifold = RegularManifold {
        s1: Matrix1::new(lambda),
        reference: |_t: f64| Reference::<1, 1>::zero(),
    };
    RegularLoop::<_, _, _, 1, 1>::new::<2>(plant, SmcController::new(manifold, law)).unwrap()
}

fn run<const N: usize, L: vsc_core::sim::ClosedLoop<N>>(
    sys: &mut L,
    x0: SVector<f64, N>,
    t_end: f64,
    mut each: impl FnMut(f64, &SVector<f64, N>, &L::Control),
) -> SVector<f64, N> {
    let mut x = x0;
    let n = (t_end / H).round() as usize;
    for k in 0..n {
        let t = k as f64 * H;
        let (xn, u) = zoh_step(sys, &Rk4, t, &x, H);
        each(t, &x, &u);
        x = xn;
    }
    x
}

fn dsm_designer(wn: f64) -> PolePlacementDesigner<1, 1, 2> {
    let target = Prototype::Itae(2).polynomial(wn).unwrap();
    PolePlacementDesigner::new(Vector1::new(1.0), &[0.0, 1.0], target.coeffs(), 0, wn, 1e8).unwrap()
}

/// A dynamic manifold `x2 + W(s)(0 - x1)` with `W = P/s` placed at ITAE-2.
fn dsm_manifold(
    plant: &DoubleIntegrator,
    wn: f64,
) -> DynamicManifold<impl Fn(f64) -> (f64, f64), PolePlacementDesigner<1, 1, 2>, 1, 1> {
    let mut designer = dsm_designer(wn);
    let initial = designer
        .design(0.0, &vsc_core::plant::RegularForm::<1, 1>::model(plant, 0.0))
        .unwrap();
    DynamicManifold {
        output: Vector1::new(1.0),
        reference: |_t: f64| (0.0, 0.0),
        designer,
        design: OnlineDesign::new(initial),
    }
}

#[test]
fn csm_leaves_the_hand_derived_error_and_dsm_removes_it() {
    // x1' = x2 + F1, x2' = u with F1 = 0.5 (unmatched) from t = 0.
    let f1 = 0.5;
    let plant = DoubleIntegrator {
        f1: Disturbance::Step { value: f1, from: 0.0 },
        f2: Disturbance::None,
    };
    let (lambda, rho, eps) = (2.0, 2.0, 0.01);
    // rho must exceed lambda F1 = 1 for the layer to be reached.
    // CSM sigma = lambda x1 + x2 with the equivalent control from the model
    // (which does not know F1): sigma' = lambda F1 - rho sigma/eps in the
    // layer, so sigma -> lambda F1 eps / rho and, on it, x1 -> (F1 + sigma)/lambda.
    let mut csm = csm_loop(plant, lambda, Saturation { rho, eps });
    let x = run(&mut csm, SVector::<f64, 2>::new(0.3, 0.0), 30.0, |_, _, _| {});
    let expect = f1 / lambda * (1.0 + lambda * eps / rho);
    assert_relative_eq!(x[0], expect, max_relative = 1e-6);
    // DSM with W = P/s placed at ITAE-2 (wn = 2): integral action.
    let manifold = dsm_manifold(&plant, 2.0);
    let mut dsm =
        RegularLoop::<_, _, _, 1, 1>::new::<3>(plant, SmcController::new(manifold, Saturation { rho, eps }))
            .unwrap();
    let x = run(
        &mut dsm,
        SVector::<f64, 3>::new(0.3, 0.0, 0.0),
        30.0,
        |_, _, _| {},
    );
    // On the manifold the error obeys e'' + 1.4 wn e' + wn^2 e = 0 (F1 is
    // integrated away): after 30 s, e^{-0.7 wn t} ~ 6e-19, so the residue is
    // the integrator's and rounding's, far below 1e-6.
    assert!(x[0].abs() < 1e-6, "DSM steady error {}", x[0]);
    assert!(expect > 0.2, "the CSM error is not small: {expect}");
    assert_eq!(dsm.controller.manifold.design.held_steps, 0);
    // The placed compensator: P = -(1.4 wn s + wn^2), Q = s.
    let w = dsm.controller.manifold.design.current.w;
    assert_relative_eq!(w.d, -2.8, max_relative = 1e-12);
    assert_relative_eq!(w.c[0], -4.0, max_relative = 1e-12);
    assert_eq!(w.den[0], 0.0);
}

fn reaching_case<L: ReachingLaw + ReachingBound + Copy>(name: &str, law: L, matched: f64) {
    // sigma = x1 + x2 on the double integrator with a matched disturbance of
    // amplitude `matched` (it perturbs sigma' by at most `matched`).
    let plant = DoubleIntegrator {
        f1: Disturbance::None,
        f2: Disturbance::Sine {
            amplitude: matched,
            omega: 2.0,
        },
    };
    let mut sys = csm_loop(plant, 1.0, law);
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let sigma0 = 1.0;
    let bound = law
        .reaching_time(sigma0, matched)
        .unwrap_or_else(|| panic!("{name}: no bound"));
    let layer = law.boundary_layer();
    let mut reached = None;
    let mut prev_v = f64::INFINITY;
    run(&mut sys, x0, bound * 1.5 + 1.0, |t, x, _| {
        let s = x[0] + x[1];
        let v = 0.5 * s * s;
        if reached.is_none() {
            // Outside the layer, V decreases at every step.
            assert!(v < prev_v || t == 0.0, "{name}: V rose at t = {t}");
            if s.abs() <= layer + 2.0 * H {
                reached = Some(t);
            }
        }
        prev_v = v;
    });
    let t_reach = reached.unwrap_or_else(|| panic!("{name}: never reached the layer"));
    assert!(
        t_reach <= bound + 2.0 * H,
        "{name}: reached at {t_reach} > bound {bound}"
    );
}

#[test]
fn each_reaching_law_reaches_within_its_bound() {
    let d = 0.2;
    reaching_case("sign", Sign { rho: 1.0 }, d);
    reaching_case("sat", Saturation { rho: 1.0, eps: 0.05 }, d);
    reaching_case("smooth", Smooth { rho: 1.0, eps: 0.05 }, d);
    reaching_case("const+prop", ConstantProportional { rho: 0.5, k: 2.0 }, d);
    reaching_case(
        "exponential",
        Exponential {
            k: 1.0,
            d0: 0.2,
            a: 5.0,
            p: 1.0,
        },
        d,
    );
    reaching_case("power rate", PowerRate { k: 2.0, alpha: 0.5 }, 0.0);
}

fn total_variation(u: &[f64]) -> f64 {
    u.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
}

#[test]
fn super_twisting_is_continuous_and_converges() {
    // Matched perturbation 0.5 sin(2 t): its rate is bounded by L = 1.
    let plant = DoubleIntegrator {
        f1: Disturbance::None,
        f2: Disturbance::Sine {
            amplitude: 0.5,
            omega: 2.0,
        },
    };
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let mut us_st = Vec::new();
    let mut sig = Vec::new();
    let mut st = csm_loop(plant, 1.0, SuperTwisting::new(1.5, 1.1));
    run(&mut st, x0, 10.0, |_, x, u| {
        us_st.push(u[0]);
        sig.push(x[0] + x[1]);
    });
    let mut us_sign = Vec::new();
    let mut sg = csm_loop(plant, 1.0, Sign { rho: 1.0 });
    run(&mut sg, x0, 10.0, |_, _, u| us_sign.push(u[0]));
    let tail = sig.len() / 2;
    let smax = sig[tail..].iter().map(|s| s.abs()).fold(0.0, f64::max);
    assert!(smax < 1e-3, "super-twisting sigma not driven to zero: {smax}");
    // sigma' -> 0 too (finite differences over the second half).
    let sd = sig[tail..]
        .windows(2)
        .map(|w| ((w[1] - w[0]) / H).abs())
        .fold(0.0, f64::max);
    assert!(sd < 2e-2, "sigma' not driven to zero: {sd}");
    let (tv_st, tv_sign) = (total_variation(&us_st[tail..]), total_variation(&us_sign[tail..]));
    assert!(
        tv_st * 100.0 < tv_sign,
        "TV super-twisting {tv_st} vs sign {tv_sign}"
    );
}

#[test]
fn polynomial_gains_are_binomial() {
    assert_eq!(polynomial_gains::<4>(2.0), [8.0, 12.0, 6.0, 1.0]);
    let m = ErrorManifold::<2>::from_lambda(3.0);
    assert_eq!(m.sigma(&[1.0, 2.0]), 5.0);
}

#[test]
fn compensator_realises_its_transfer_function() {
    // W = (2 s^2 + 3 s + 5)/(s^2 + 4 s): d = 2, c = [5, 3 - 8].
    let w = Compensator::<2>::from_polynomials(&[5.0, 3.0, 2.0], &[0.0, 4.0, 1.0]).unwrap();
    assert_eq!((w.d, w.c, w.den), (2.0, [5.0, -5.0], [0.0, 4.0]));
    // Step response of W(s) - 2 = (-5 s + 5)/(s (s + 4)) has slope 5/4 at infinity:
    // integrate z' = A z + B e with e = 1 for 20 s.
    let mut z = [0.0; 2];
    let h = 1e-3;
    for _ in 0..20_000 {
        let mut dz = [0.0; 2];
        w.state_derivative(&z, 1.0, &mut dz);
        z[0] += h * dz[0];
        z[1] += h * dz[1];
    }
    let y1 = w.output(&z, 1.0);
    let mut dz = [0.0; 2];
    w.state_derivative(&z, 1.0, &mut dz);
    let slope = w.c[0] * dz[0] + w.c[1] * dz[1];
    assert_relative_eq!(slope, 1.25, max_relative = 1e-3);
    assert!(y1.is_finite());
    assert!(Compensator::<2>::from_polynomials(&[f64::NAN], &[0.0, 4.0, 1.0]).is_none());
}

#[test]
fn online_design_holds_and_counts() {
    let d0 = Design {
        w: Compensator::<1> {
            den: [0.0],
            c: [1.0],
            d: 1.0,
        },
        free: [0.0; 4],
        cond: 1.0,
    };
    let mut od = OnlineDesign::new(d0);
    assert!(od.offer(Err(vsc_core::design::DesignError::Singular {
        cond: f64::INFINITY
    })));
    let bad = Design {
        w: Compensator::<1> {
            den: [f64::NAN],
            c: [1.0],
            d: 1.0,
        },
        ..d0
    };
    assert!(od.offer(Ok(bad)));
    assert_eq!((od.held_steps, od.attempts), (2, 2));
    assert_eq!(od.current, d0);
}

#[test]
fn per_step_path_allocates_nothing() {
    let plant = DoubleIntegrator {
        f1: Disturbance::Step {
            value: 0.5,
            from: 0.0,
        },
        f2: Disturbance::None,
    };
    let manifold = dsm_manifold(&plant, 2.0);
    let mut dsm = RegularLoop::<_, _, _, 1, 1>::new::<3>(
        plant,
        SmcController::new(manifold, SuperTwisting::new(1.5, 1.1)),
    )
    .unwrap();
    let mut x = SVector::<f64, 3>::new(0.3, 0.0, 0.0);
    let before = allocations();
    for k in 0..5_000 {
        let (xn, _) = zoh_step(&mut dsm, &Rk4, k as f64 * H, &x, H);
        x = xn;
    }
    let after = allocations();
    assert_eq!(after - before, 0, "the DSM control step with redesign allocated");
    assert!(x.iter().all(|v| v.is_finite()));
}

#[test]
fn multi_input_regular_loop_slides_on_every_channel() {
    use nalgebra::{Matrix2, Vector2};
    use vsc_plants::ltv::ScheduledPlant;
    // Two coupled double integrators: x1' = x2, x2' = A21 x1 + B2 u, B2 not diagonal.
    let plant = ScheduledPlant::undisturbed(|_t: f64| {
        let mut m = vsc_core::plant::RegularModel::<2, 2>::zeros();
        m.a12 = Matrix2::identity();
        m.a21 = Matrix2::new(0.0, 0.5, -0.5, 0.0);
        m.b2 = Matrix2::new(2.0, 0.5, 0.0, 1.0);
        m
    });
    let manifold = RegularManifold {
        s1: Matrix2::identity() * 2.0,
        reference: |_t: f64| Reference::<2, 2>::zero(),
    };
    let mut sys = RegularLoop::<_, _, _, 2, 2>::new::<4>(
        plant,
        SmcController::new(manifold, Saturation { rho: 1.0, eps: 0.01 }),
    )
    .unwrap();
    let x = run(
        &mut sys,
        SVector::<f64, 4>::new(1.0, -0.5, 0.0, 0.3),
        10.0,
        |_, _, _| {},
    );
    // Sliding on sigma = 2 x1 + x2 = 0 makes x1 decay as e^{-2t}.
    assert!(Vector2::new(x[0], x[1]).norm() < 1e-6, "{x}");
    assert!(sys.last.unwrap().sigma.norm() < 1e-6);
}

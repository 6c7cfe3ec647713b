//! `hinfsyn_discrete` against independent checks: the closed loop rebuilt by the nalgebra
//! reference (tests/common/oracle.rs) from the discrete plant and controller, its poles
//! inside the unit circle and its norm swept on the unit circle; the exact equivalence of a
//! Tustin-sampled plant with its continuous one (a closed form for a discrete problem); and
//! the continuous optimum approached as the sample time shrinks.

mod common;

use common::oracle::{balanced, closed_loop, spectral_radius, Sys};
use common::random::{random_plant, Variant};
use faer::mat;
use nalgebra::{Complex, DMatrix};
use plumb_lti::{Discrete, StateSpace};
use plumb_synthesis::{hinfsyn, hinfsyn_discrete, HinfOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn ss(d: &Discrete) -> StateSpace {
    StateSpace::new(d.a.clone(), d.b.clone(), d.c.clone(), d.d.clone()).unwrap()
}

type CM = DMatrix<Complex<f64>>;

/// `C (z I - A)^-1 B + D` at `z = e^{j theta}` (nalgebra's LU).
fn response_on_circle(s: &Sys, theta: f64) -> CM {
    let n = s.a.nrows();
    let c = |x: &DMatrix<f64>| x.map(|v| Complex::new(v, 0.0));
    let z = Complex::new(theta.cos(), theta.sin());
    let zi = DMatrix::from_diagonal_element(n, n, z) - c(&s.a);
    c(&s.c) * zi.lu().solve(&c(&s.b)).expect("a pole on the circle") + c(&s.d)
}

fn sigma_on_circle(s: &Sys, theta: f64) -> f64 {
    response_on_circle(s, theta).singular_values().max()
}

/// The relative difference at `theta` between the closed loop's state-space response and
/// `P11 + P12 K (I - P22 K)^-1 P21` from the responses of P and K: how far rounding moves
/// an evaluation of this loop (the conditioning of its realisation).
fn spread(p: &Discrete, k: &Discrete, (ny, nu): (usize, usize), cl: &Sys, theta: f64) -> f64 {
    let g = response_on_circle(&Sys::of(&ss(p)), theta);
    let kk = response_on_circle(&Sys::of(&ss(k)), theta);
    let (nz, nw) = (g.nrows() - ny, g.ncols() - nu);
    let p11 = g.view((0, 0), (nz, nw)).into_owned();
    let p12 = g.view((0, nw), (nz, nu)).into_owned();
    let p21 = g.view((nz, 0), (ny, nw)).into_owned();
    let p22 = g.view((nz, nw), (ny, nu)).into_owned();
    let x = (CM::identity(ny, ny) - &p22 * &kk)
        .lu()
        .solve(&p21)
        .unwrap();
    let fd = (p11 + p12 * kk * x).singular_values().max();
    (sigma_on_circle(cl, theta) / fd - 1.0).abs()
}

/// The discrete H-infinity norm from below: 4000 angles on [0, pi], then golden-section
/// search around the 6 largest local maxima to a width of 1e-13.
fn sweep_circle(s: &Sys) -> (f64, f64) {
    let n = 4000;
    let th: Vec<f64> = (0..=n)
        .map(|k| std::f64::consts::PI * k as f64 / n as f64)
        .collect();
    let v: Vec<f64> = th.iter().map(|&t| sigma_on_circle(s, t)).collect();
    let mut peaks: Vec<usize> = (0..=n)
        .filter(|&k| (k == 0 || v[k] >= v[k - 1]) && (k == n || v[k] >= v[k + 1]))
        .collect();
    peaks.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
    let mut best = (v[peaks[0]], th[peaks[0]]);
    for &k in peaks.iter().take(6) {
        let (mut lo, mut hi) = (th[k.saturating_sub(1)], th[(k + 1).min(n)]);
        let r = 0.5 * (5f64.sqrt() - 1.0);
        while hi - lo > 1e-13 {
            let (a, b) = (hi - r * (hi - lo), lo + r * (hi - lo));
            if sigma_on_circle(s, a) > sigma_on_circle(s, b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        let t = 0.5 * (lo + hi);
        let g = sigma_on_circle(s, t);
        if g > best.0 {
            best = (g, t);
        }
    }
    best
}

/// hinfsyn's example plant: x' = x + w1 + u, z = [x; u], y = x + w2; gamma_opt 1 + sqrt(3).
fn example() -> StateSpace {
    StateSpace::new(
        mat![[1.0]],
        mat![[1.0, 0.0, 1.0]],
        mat![[1.0], [0.0], [1.0]],
        mat![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    )
    .unwrap()
}

/// Checks a discrete solution on plant `p` with the reference: returns the swept norm.
fn check(
    what: &str,
    p: &Discrete,
    sol: &plumb_synthesis::DiscreteHinfSolution,
    ny: usize,
    nu: usize,
) -> f64 {
    // balanced: near the optimum the loop's poles spread over many decades
    let cl = balanced(&closed_loop(&ss(p), &ss(&sol.controller), ny, nu));
    let rho = spectral_radius(&cl.a);
    assert!(rho < 1.0, "{what}: closed-loop spectral radius {rho}");
    assert!(
        (rho / sol.closed_loop_spectral_radius - 1.0).abs() < 1e-8,
        "{what}: {rho} vs {}",
        sol.closed_loop_spectral_radius
    );
    // the w-plane problem against the continuous reference (stability, swept norm)
    let pw = p.d2c_tustin().unwrap();
    common::check_level(
        what,
        &pw,
        &sol.w_plane.controller,
        (ny, nu),
        sol.gamma * (1.0 + HinfOptions::default().norm_slack),
    );
    let (norm, theta) = sweep_circle(&cl);
    let theta_peak = sol.peak_frequency() * p.dt;
    let e = 2.0
        * spread(p, &sol.controller, (ny, nu), &cl, theta).max(spread(
            p,
            &sol.controller,
            (ny, nu),
            &cl,
            theta_peak,
        ));
    let slack = HinfOptions::default().norm_slack;
    assert!(
        norm <= sol.gamma * (1.0 + slack) * (1.0 + 1e-10 + e),
        "{what}: {norm} above {}",
        sol.gamma
    );
    // the w-plane interval is the discrete loop's: the sweep is a lower bound of its upper end
    let a = &sol.w_plane.achieved;
    assert!(
        norm <= a.upper_bound * (1.0 + 1e-9 + e),
        "{what}: {norm} above {}",
        a.upper_bound
    );
    // the attained lower end: sigma_max of the discrete loop at the reported peak
    let at_peak = sigma_on_circle(&cl, theta_peak);
    // how far plumb-lti's own evaluation of the w-plane loop at its peak is from nalgebra's:
    // on ill-conditioned loops (poles over five decades, a gain of 2e3) both are off a
    // 50-digit evaluation, plumb's by up to 6e-7 in these cases
    let g = sol
        .w_plane
        .closed_loop
        .freqresp(sol.w_plane.peak_frequency)
        .unwrap();
    let gm = CM::from_fn(g.nrows(), g.ncols(), |i, j| {
        Complex::new(g[(i, j)].re, g[(i, j)].im)
    });
    let plumb_eval = gm.singular_values().max();
    let nal = common::oracle::sigma_max(
        &Sys::of(&sol.w_plane.closed_loop),
        sol.w_plane.peak_frequency,
    );
    let e = e + 2.0 * (plumb_eval / nal - 1.0).abs();
    assert!(
        (at_peak / sol.w_plane.achieved_norm - 1.0).abs() < common::ACHIEVED_BELOW_SWEEP + e,
        "{what}: {at_peak} at the peak vs {}",
        sol.w_plane.achieved_norm
    );
    // and at least what the dense sweep finds (near-flat loops peak far from the sweep's)
    assert!(
        sol.w_plane.achieved_norm >= norm * (1.0 - 1e-9 - e),
        "{what}: swept {norm} above {}",
        sol.w_plane.achieved_norm
    );
    assert!(sol.peak_frequency() < std::f64::consts::PI / p.dt, "{what}");
    norm
}

/// A plant sampled by Tustin is its continuous plant in the w-plane: the discrete optimum is
/// the continuous closed form 1 + sqrt(3), at every sample time.
#[test]
fn tustin_sampled_plant_has_the_continuous_optimum() {
    let exact = 1.0 + 3f64.sqrt();
    let tol = HinfOptions::default().rel_tol;
    for dt in [0.01, 0.3, 1.5] {
        let p = example().c2d_tustin(dt, None).unwrap();
        let sol = hinfsyn_discrete(&p, 1, 1, &HinfOptions::default()).unwrap();
        let rel = sol.gamma_opt / exact - 1.0;
        assert!(
            rel > -1e-9 && rel <= tol,
            "dt {dt}: {} vs {exact}",
            sol.gamma_opt
        );
        check(&format!("tustin dt {dt}"), &p, &sol, 1, 1);
    }
}

/// ZOH sampling: the optimum approaches the continuous one as dt -> 0 (first order in dt),
/// and every controller is verified on the discrete loop.
#[test]
fn zoh_sampled_optimum_tends_to_the_continuous_one() {
    let exact = 1.0 + 3f64.sqrt();
    let mut last = f64::INFINITY;
    for dt in [0.1, 0.01, 0.001] {
        let p = example().c2d_zoh(dt).unwrap();
        let sol = hinfsyn_discrete(&p, 1, 1, &HinfOptions::default()).unwrap();
        let gap = (sol.gamma_opt / exact - 1.0).abs();
        assert!(gap < last, "dt {dt}: gap {gap} not below {last}");
        last = gap;
        check(&format!("zoh dt {dt}"), &p, &sol, 1, 1);
    }
    assert!(last < 5e-3, "{last}");
}

/// A continuous design sampled by ZOH at a coarse rate loses the loop that the discrete
/// design keeps: the continuous central controller of x' = 4 x + w1 + u at its optimum is
/// fast (its poles beyond 1 / dt).
#[test]
fn the_discrete_design_holds_where_the_sampled_continuous_one_fails() {
    let p = StateSpace::new(
        mat![[4.0]],
        mat![[1.0, 0.0, 1.0]],
        mat![[1.0], [0.0], [1.0]],
        mat![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    )
    .unwrap();
    let dt = 0.2;
    let pd = p.c2d_zoh(dt).unwrap();
    let cont = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap();
    let kz = cont.controller.c2d_zoh(dt).unwrap();
    let rho = spectral_radius(&closed_loop(&ss(&pd), &ss(&kz), 1, 1).a);
    assert!(
        rho > 1.0,
        "the ZOH of the continuous design is stable here: {rho}"
    );
    let sol = hinfsyn_discrete(&pd, 1, 1, &HinfOptions::default()).unwrap();
    check("coarse", &pd, &sol, 1, 1);
}

/// Random continuous plants sampled by ZOH: every discrete controller verified.
#[test]
fn random_sampled_plants_verified() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261225);
    let variants = [
        Variant {
            d11: false,
            d22: false,
            cross: false,
        },
        Variant {
            d11: true,
            d22: true,
            cross: true,
        },
    ];
    let mut count = 0;
    for v in variants {
        for trial in 0..6 {
            let (p, ny, nu) = random_plant(&mut rng, v);
            let dt = [0.01, 0.1, 0.5][trial % 3];
            let pd = p.c2d_zoh(dt).unwrap();
            let sol = match hinfsyn_discrete(&pd, ny, nu, &HinfOptions::default()) {
                Ok(s) => s,
                Err(e) => panic!("{v:?} trial {trial} dt {dt}: {e}"),
            };
            check(&format!("{v:?} trial {trial} dt {dt}"), &pd, &sol, ny, nu);
            count += 1;
        }
    }
    assert_eq!(count, 12);
}

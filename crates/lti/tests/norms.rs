//! H-infinity and H2 norms against closed forms, dense frequency sweeps and integrated
//! impulse responses.

mod common;

use common::*;
use faer::Mat;
use plumb_lti::{expm, LtiError, StateSpace};

/// max sigma_max over a log grid, then refined by golden-section search around the best
/// grid point: an independent (slow) estimate of the H-infinity norm.
fn sweep_peak(sys: &StateSpace, w_lo: f64, w_hi: f64, npts: usize) -> (f64, f64) {
    let f = |w: f64| sys.sigma_max_at(w).unwrap();
    let (l0, l1) = (w_lo.ln(), w_hi.ln());
    let grid: Vec<f64> = (0..npts)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (npts - 1) as f64).exp())
        .collect();
    let mut best = (f(0.0), 0.0, 0usize);
    for (i, &w) in grid.iter().enumerate() {
        let s = f(w);
        if s > best.0 {
            best = (s, w, i);
        }
    }
    if best.1 == 0.0 {
        return (best.0, 0.0);
    }
    let i = best.2;
    let (mut a, mut b) = (grid[i.saturating_sub(1)], grid[(i + 1).min(npts - 1)]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if f(x1) > f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let w = 0.5 * (a + b);
    (f(w).max(best.0), w)
}

#[test]
fn hinf_first_order_lag() {
    for &(k, a) in &[(3.0, 2.0), (1.0, 1e-3), (1e6, 50.0), (2.0, 1e4)] {
        let sys = StateSpace::new(
            mat(1, 1, &[-a]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[k]),
            mat(1, 1, &[0.0]),
        )
        .unwrap();
        let h = sys.hinf_norm().unwrap();
        let e = (h.norm - k / a).abs() / (k / a);
        eprintln!(
            "k/(s+a), k {k}, a {a}: rel err {e:e}, peak w {}, iterations {}",
            h.peak_frequency, h.iterations
        );
        assert!(e < 1e-12, "rel err {e:e}");
        assert!(h.peak_frequency.abs() < 1e-6 * a);
        // the last level without crossings brackets the closed form from above, within the
        // iteration's relative stopping tolerance (seen 1.0e-9; 10x that)
        let ue = h.upper_bound / (k / a) - 1.0;
        assert!(
            (-1e-12..1e-8).contains(&ue),
            "upper bound off the closed form by {ue:e}"
        );
    }
}

#[test]
fn hinf_lightly_damped_second_order() {
    for &wn in &[1.0, 37.0] {
        for &zeta in &[0.5, 0.2, 0.05, 1e-2, 3e-3, 1e-3] {
            let sys = second_order(zeta, wn);
            let h = sys.hinf_norm().unwrap();
            let exact = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            let w_exact = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
            let e = (h.norm - exact).abs() / exact;
            let ew = (h.peak_frequency - w_exact).abs() / w_exact;
            eprintln!(
                "second order wn {wn} zeta {zeta:e}: norm rel err {e:e}, peak w rel err {ew:e}, iterations {}",
                h.iterations
            );
            assert!(e < 1e-9, "zeta {zeta}: rel err {e:e}");
            assert!(h.norm <= exact * (1.0 + 1e-13), "norm above the true peak");
            assert!(ew < 1e-4 * zeta.max(1e-3), "peak frequency off by {ew:e}");
        }
    }
}

#[test]
fn hinf_mimo_against_dense_sweep() {
    let mut r = rng(21);
    for (trial, with_d) in [(0, false), (1, true), (2, false), (3, true)] {
        let sys = random_stable(&mut r, 7, 3, 2, with_d);
        let h = sys.hinf_norm().unwrap();
        let (sw, w) = sweep_peak(&sys, 1e-3, 1e3, 20_000);
        let e = (h.norm - sw) / sw;
        eprintln!(
            "MIMO trial {trial} (D != 0: {with_d}): hinf {:.12e} at {:.6}, sweep {:.12e} at {:.6}, rel diff {e:e}, iterations {}",
            h.norm, h.peak_frequency, sw, w, h.iterations
        );
        assert!(e > -1e-9, "hinf below the sweep: {e:e}");
        assert!(e < 1e-9, "hinf above the sweep: {e:e}");
    }
}

#[test]
fn hinf_with_feedthrough() {
    // G = k/(s+a) + d: |G(j w)| between |k/a + d| (w = 0) and |d| (w -> inf)
    let sys = |k: f64, a: f64, d: f64| {
        StateSpace::new(
            mat(1, 1, &[-a]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[k]),
            mat(1, 1, &[d]),
        )
        .unwrap()
    };
    let h = sys(2.0, 1.0, 0.5).hinf_norm().unwrap();
    assert!(
        (h.norm - 2.5).abs() < 1e-12 * 2.5 && h.peak_frequency.abs() < 1e-6,
        "{h:?}"
    );
    // peak at infinity: k/a = 1, d = -3 -> |G(0)| = 2, |G(inf)| = 3
    let h = sys(1.0, 1.0, -3.0).hinf_norm().unwrap();
    assert!((h.norm - 3.0).abs() < 1e-12 * 3.0, "{h:?}");
    assert!(
        h.peak_frequency.is_infinite() || h.peak_frequency > 1e6,
        "{h:?}"
    );
    // resonance plus feedthrough against the sweep
    let mut res = second_order(0.02, 5.0);
    res.d[(0, 0)] = 0.7;
    let h = res.hinf_norm().unwrap();
    let (sw, _) = sweep_peak(&res, 1e-2, 1e2, 20_000);
    let e = (h.norm - sw) / sw;
    eprintln!("resonance + D: hinf {} sweep {} rel diff {e:e}", h.norm, sw);
    assert!(e.abs() < 1e-9);
}

/// The seed building (docs/SEED.md: masses ~2e5 kg, stiffnesses ~1e8 N/m, Rayleigh 5 % in modes
/// 1 and 5) as a generalised plant: w = ground acceleration, u = 5 inter-story forces in
/// MN; z = [100 q; u], y = absolute accelerations of floors 1, 3, 5 (D22 != 0).
fn seed_plant() -> StateSpace {
    let n = 5;
    let m = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3];
    let ks = [147e6, 113e6, 99e6, 89e6, 84e6];
    let mut kk = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        kk[(i, i)] += ks[i];
        if i + 1 < n {
            kk[(i, i)] += ks[i + 1];
            kk[(i, i + 1)] = -ks[i + 1];
            kk[(i + 1, i)] = -ks[i + 1];
        }
    }
    let (w1, w5, z) = (6.3347, 42.5594, 0.05);
    let a1 = 2.0 * z / (w1 + w5);
    let a0 = a1 * w1 * w5;
    let cc = Mat::from_fn(n, n, |i, j| {
        a0 * if i == j { m[i] } else { 0.0 } + a1 * kk[(i, j)]
    });
    // B0: force u_j (MN) pushes floor j and pulls floor j-1
    let b0 = Mat::from_fn(n, n, |i, j| {
        1e6 * if i == j {
            1.0
        } else if i + 1 == j {
            -1.0
        } else {
            0.0
        }
    });
    let minv = |mat: &Mat<f64>| Mat::from_fn(n, mat.ncols(), |i, j| mat[(i, j)] / m[i]);
    let (mk, mc, mb) = (minv(&kk), minv(&cc), minv(&b0));
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => {
            if i + n == j {
                1.0
            } else {
                0.0
            }
        }
        (false, true) => -mk[(i - n, j)],
        (false, false) => -mc[(i - n, j - n)],
    });
    let b = Mat::from_fn(2 * n, 1 + n, |i, j| match (i < n, j) {
        (true, _) => 0.0,
        (false, 0) => -1.0,
        (false, j) => mb[(i - n, j - 1)],
    });
    let sensors = [0usize, 2, 4];
    let (nz, ny) = (2 * n, 3);
    let c = Mat::from_fn(nz + ny, 2 * n, |i, j| {
        if i < n {
            if i == j {
                100.0
            } else {
                0.0
            }
        } else if i < nz {
            0.0
        } else {
            let f = sensors[i - nz];
            if j < n {
                -mk[(f, j)]
            } else {
                -mc[(f, j - n)]
            }
        }
    });
    let d = Mat::from_fn(nz + ny, 1 + n, |i, j| {
        if j == 0 || i < n {
            0.0
        } else if i < nz {
            if i - n == j - 1 {
                1.0
            } else {
                0.0
            }
        } else {
            mb[(sensors[i - nz], j - 1)]
        }
    });
    StateSpace::new(a, b, c, d).unwrap()
}

#[test]
fn hinf_badly_scaled_seed_plant_and_closed_loop() {
    let p = seed_plant();
    let h = p.hinf_norm().unwrap();
    let (sw, w) = sweep_peak(&p, 0.5, 500.0, 20_000);
    let e = (h.norm - sw) / sw;
    eprintln!(
        "seed plant (all channels, D != 0): hinf {:.12e} at {:.6} rad/s, sweep {:.12e} at {:.6}, rel diff {e:e}, iterations {}",
        h.norm, h.peak_frequency, sw, w, h.iterations
    );
    assert!(e.abs() < 1e-9, "rel diff {e:e}");
    // w -> 100 q only (the uncontrolled response)
    let g = p
        .select_inputs(&[0])
        .unwrap()
        .select_outputs(&[0, 1, 2, 3, 4])
        .unwrap();
    let h = g.hinf_norm().unwrap();
    let (sw, _) = sweep_peak(&g, 0.5, 500.0, 20_000);
    let e = (h.norm - sw) / sw;
    eprintln!(
        "seed plant ground -> 100 q: hinf {:.12e} at {:.6}, rel diff to sweep {e:e}",
        h.norm, h.peak_frequency
    );
    assert!(e.abs() < 1e-9);
    // closed loop through a first-order acceleration feedback u = K y with D22 != 0 and
    // Dk != 0, built by lft_lower
    let kd = Mat::from_fn(5, 3, |i, j| if i == 2 * j { -0.05 } else { 0.0 });
    let k = StateSpace::new(
        Mat::from_fn(3, 3, |i, j| if i == j { -20.0 } else { 0.0 }),
        Mat::from_fn(3, 3, |i, j| if i == j { 1.0 } else { 0.0 }),
        Mat::from_fn(5, 3, |i, j| if i == 2 * j { -0.5 } else { 0.0 }),
        kd,
    )
    .unwrap();
    let cl = p.lft_lower(&k, 3, 5).unwrap();
    assert!(cl.is_stable().unwrap());
    let h = cl.hinf_norm().unwrap();
    let (sw, w) = sweep_peak(&cl, 0.5, 500.0, 20_000);
    let e = (h.norm - sw) / sw;
    eprintln!(
        "seed closed loop (13 states): hinf {:.12e} at {:.6}, sweep {:.12e} at {:.6}, rel diff {e:e}, iterations {}",
        h.norm, h.peak_frequency, sw, w, h.iterations
    );
    assert!(e.abs() < 1e-9, "rel diff {e:e}");
}

#[test]
fn hinf_errors() {
    let unstable = StateSpace::new(
        mat(1, 1, &[0.5]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(matches!(
        unstable.hinf_norm(),
        Err(LtiError::Unstable { .. })
    ));
    let marginal = second_order(0.0, 1.0);
    assert!(matches!(
        marginal.hinf_norm(),
        Err(LtiError::Unstable { .. })
    ));
    assert!(matches!(
        second_order(0.1, 1.0).hinf_norm_tol(0.0),
        Err(LtiError::InvalidArgument { .. })
    ));
    let g = StateSpace::gain(mat(2, 2, &[3.0, 0.0, 0.0, -4.0])).unwrap();
    assert!((g.hinf_norm().unwrap().norm - 4.0).abs() < 1e-14);
    // a looser tolerance still brackets the norm
    let h = second_order(0.01, 1.0).hinf_norm_tol(1e-3).unwrap();
    let exact = 1.0 / (2.0 * 0.01 * (1.0f64 - 1e-4).sqrt());
    assert!(h.norm <= exact * (1.0 + 1e-12) && h.norm >= exact * (1.0 - 1e-3));
}

#[test]
fn h2_first_order_closed_form() {
    for &(k, a) in &[(3.0, 2.0), (1.0, 1e-3), (1e3, 40.0)] {
        let sys = StateSpace::new(
            mat(1, 1, &[-a]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[k]),
            mat(1, 1, &[0.0]),
        )
        .unwrap();
        let h2 = sys.h2_norm().unwrap();
        let exact = (k * k / (2.0 * a)).sqrt();
        let e = (h2 - exact).abs() / exact;
        eprintln!("H2 k/(s+a), k {k}, a {a}: rel err {e:e}");
        assert!(e < 1e-12);
    }
    // second order: ||wn^2/(s^2 + 2 zeta wn s + wn^2)||_2^2 = wn / (4 zeta)
    let (zeta, wn) = (0.05, 7.0);
    let e = (second_order(zeta, wn).h2_norm().unwrap() - (wn / (4.0 * zeta)).sqrt()).abs();
    assert!(
        e < 1e-11 * (wn / (4.0 * zeta)).sqrt(),
        "second order H2 err {e:e}"
    );
}

/// A transfer function that is exactly zero with B and C nonzero (the closed loop of
/// python-control's hinfsyn / h2syn test plant, `[[-1, -1], [1, -3]]`, B = [1; 1],
/// C = [1, -1]: C (sI - A)^-1 B = 0): trace(C P C') is a rounding-level number of either sign,
/// and the norm is 0, not an error.
#[test]
fn h2_of_a_zero_transfer_function() {
    let sys = StateSpace::new(
        mat(2, 2, &[-1.0, -1.0, 1.0, -3.0]),
        mat(2, 1, &[1.0, 1.0]),
        mat(1, 2, &[1.0, -1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    let h2 = sys.h2_norm().unwrap();
    assert!(h2 < 1e-7, "H2 norm of a zero transfer function: {h2:e}");
}

#[test]
fn h2_against_integrated_impulse_response() {
    let mut r = rng(33);
    let sys = random_stable(&mut r, 6, 2, 3, false);
    // ||G||_2^2 = int_0^inf ||C e^{At} B||_F^2 dt, by composite Simpson on [0, T]
    let (dt, steps) = (1e-3, 60_000); // T = 60 s; spectral abscissa <= -0.3 => tail ~ e^{-36}
    let phi = expm(Mat::from_fn(6, 6, |i, j| sys.a[(i, j)] * dt).as_ref()).unwrap();
    let mut x = sys.b.clone();
    let mut integral = 0.0;
    for k in 0..=steps {
        let h = &sys.c * &x;
        let f: f64 = (0..h.ncols())
            .map(|j| (0..h.nrows()).map(|i| h[(i, j)] * h[(i, j)]).sum::<f64>())
            .sum();
        let wgt = if k == 0 || k == steps {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        integral += wgt * f;
        x = &phi * &x;
    }
    integral *= dt / 3.0;
    let h2 = sys.h2_norm().unwrap();
    let e = (h2 - integral.sqrt()).abs() / h2;
    eprintln!(
        "H2 vs integrated impulse response: {h2:.12e} vs {:.12e}, rel diff {e:e}",
        integral.sqrt()
    );
    assert!(e < 1e-9);
}

#[test]
fn h2_errors() {
    let sys = StateSpace::new(
        mat(1, 1, &[-1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.1]),
    )
    .unwrap();
    assert!(matches!(sys.h2_norm(), Err(LtiError::Infinite { .. })));
    let sys = StateSpace::new(
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(matches!(sys.h2_norm(), Err(LtiError::Unstable { .. })));
}

/// Diagonal state scaling x = T x~ with T spanning 12 decades changes neither norm.
#[test]
fn norms_invariant_under_wild_state_scaling() {
    let mut r = rng(44);
    let sys = random_stable(&mut r, 6, 2, 2, false);
    let t: Vec<f64> = (0..6).map(|i| 10f64.powi(2 * i - 6)).collect();
    let mut scaled = sys.clone();
    scaled.a = Mat::from_fn(6, 6, |i, j| sys.a[(i, j)] * t[j] / t[i]);
    scaled.b = Mat::from_fn(6, 2, |i, j| sys.b[(i, j)] / t[i]);
    scaled.c = Mat::from_fn(2, 6, |i, j| sys.c[(i, j)] * t[j]);
    let (h0, h1) = (sys.hinf_norm().unwrap(), scaled.hinf_norm().unwrap());
    let e = (h0.norm - h1.norm).abs() / h0.norm;
    let (g0, g1) = (sys.h2_norm().unwrap(), scaled.h2_norm().unwrap());
    let e2 = (g0 - g1).abs() / g0;
    eprintln!("state scaling over 1e-6..1e4: hinf rel diff {e:e}, h2 rel diff {e2:e}");
    assert!(e < 1e-9 && e2 < 1e-9);
}

/// Twelve lightly damped, closely spaced modes (zeta = 1e-3 .. 5e-3), two inputs and two
/// outputs: many near-axis Hamiltonian eigenvalues.
#[test]
fn hinf_many_close_lightly_damped_modes() {
    let nm = 12;
    let mut r = rng(55);
    let mut a = Mat::<f64>::zeros(2 * nm, 2 * nm);
    for k in 0..nm {
        let wn = 10.0 * (1.0 + 0.01 * k as f64);
        let zeta = 1e-3 * (1.0 + 4.0 * (k as f64) / nm as f64);
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] = -wn * wn;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * zeta * wn;
    }
    let b = Mat::from_fn(2 * nm, 2, |i, _| {
        if i % 2 == 1 {
            rand::Rng::random_range(&mut r, -1.0..1.0)
        } else {
            0.0
        }
    });
    let c = Mat::from_fn(2, 2 * nm, |_, j| {
        if j % 2 == 0 {
            rand::Rng::random_range(&mut r, -1.0..1.0)
        } else {
            0.0
        }
    });
    let sys = StateSpace::new(a, b, c, Mat::zeros(2, 2)).unwrap();
    let h = sys.hinf_norm().unwrap();
    let (sw, w) = sweep_peak(&sys, 9.0, 12.5, 8_000);
    let e = (h.norm - sw) / sw;
    eprintln!(
        "12 close modes: hinf {:.12e} at {:.8}, sweep {:.12e} at {:.8}, rel diff {e:e}, iterations {}",
        h.norm, h.peak_frequency, sw, w, h.iterations
    );
    assert!(e > -1e-9 && e < 1e-9, "rel diff {e:e}");
}

/// The warm start from a coarse interval (`hinf_norm_warm`, as hinfsyn refines its search's
/// interval of the returned controller): the same certified interval as a cold start at the
/// fine gap (each end within the gap of the other's, both containing the sweep's value) in no
/// more eigenvalue problems.
#[test]
fn hinf_warm_start_from_a_coarse_interval() {
    let mut r = rng(77);
    let mut systems = vec![
        second_order(1e-3, 3.0),
        second_order(0.3, 1.0),
        seed_plant(),
    ];
    for with_d in [false, true, false] {
        systems.push(random_stable(&mut r, 8, 2, 3, with_d));
    }
    for (i, sys) in systems.iter().enumerate() {
        let poles = sys.poles().unwrap();
        let cold = sys.hinf_norm_with_poles(&poles, 1e-10).unwrap();
        for coarse_gap in [1e-3, 1e-7] {
            let coarse = sys.hinf_norm_with_poles(&poles, coarse_gap).unwrap();
            let warm = sys.hinf_norm_warm(&poles, 1e-10, Some(&coarse)).unwrap();
            let (sw, _) = sweep_peak(sys, 1e-2, 1e3, 20_000);
            eprintln!(
                "system {i}, coarse {coarse_gap:e}: cold [{:.12e}, {:.12e}] in {} eigenproblems, warm [{:.12e}, {:.12e}] in {} (+{} coarse), sweep {sw:.12e}",
                cold.lower_bound, cold.upper_bound, cold.iterations, warm.lower_bound,
                warm.upper_bound, warm.iterations, coarse.iterations
            );
            assert!(warm.upper_bound.is_finite() && warm.rel_gap <= 1e-10 * (1.0 + 1e-6));
            // both certified intervals hold the supremum: each lower end below the other's
            // upper end (within rounding of sigma_max, 1e-13 relative), the sweep below both
            // upper ends (it is an attained value too)
            let tiny = 1e-13;
            assert!(warm.lower_bound <= cold.upper_bound * (1.0 + tiny));
            assert!(cold.lower_bound <= warm.upper_bound * (1.0 + tiny));
            assert!(sw <= warm.upper_bound * (1.0 + tiny) && sw <= cold.upper_bound * (1.0 + tiny));
            assert!(
                warm.iterations <= cold.iterations,
                "warm start took {} eigenproblems, cold {}",
                warm.iterations,
                cold.iterations
            );
        }
    }
}

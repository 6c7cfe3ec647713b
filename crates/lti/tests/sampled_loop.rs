//! The sampled closed loop of a digital controller against closed forms (scalar loops where the
//! continuous and the sampled verdicts differ, both ways) and against an independent
//! construction (the loop's one-step map built by running its recursion by hand, nalgebra's
//! matrix exponential and eigenvalues).

mod common;

use common::*;
use faer::Mat;
use nalgebra::DMatrix;
use plumb_lti::{
    stable_radius, DigitalController, Discretisation, LtiError, StateSpace, STABILITY_MARGIN,
};

/// Scalar plant x' = a x + b u (w enters nowhere), z = x, y = x + d22 u.
fn scalar_plant(a: f64, b: f64, d22: f64) -> StateSpace {
    StateSpace::new(
        mat(1, 1, &[a]),
        mat(1, 2, &[0.0, b]),
        mat(2, 1, &[1.0, 1.0]),
        mat(2, 2, &[0.0, 0.0, 0.0, d22]),
    )
    .unwrap()
}

/// The static controller u = -k y, digital at `t` with `delay` samples.
fn static_gain(k: f64, t: f64, delay: usize) -> DigitalController {
    DigitalController::new(
        &StateSpace::gain(mat(1, 1, &[-k])).unwrap(),
        t,
        Discretisation::Zoh,
        delay,
    )
    .unwrap()
}

/// The continuous loop's verdict (plumb-lti's lower LFT and its one stability rule).
fn continuous_stable(p: &StateSpace, k: f64) -> bool {
    p.lft_lower(&StateSpace::gain(mat(1, 1, &[-k])).unwrap(), 1, 1)
        .unwrap()
        .is_stable()
        .unwrap()
}

/// Moduli of the roots of z^2 - tr z + det.
fn quadratic_radius(tr: f64, det: f64) -> f64 {
    let disc = tr * tr - 4.0 * det;
    if disc < 0.0 {
        det.sqrt()
    } else {
        let s = disc.sqrt();
        ((tr + s) / 2.0).abs().max(((tr - s) / 2.0).abs())
    }
}

#[test]
fn an_integrator_under_a_slow_sampled_gain_is_unstable_though_its_continuous_loop_is_stable() {
    // x' = b u, u = -k x: continuous pole -k b < 0 at any k > 0. Sampled (ZOH, no delay):
    // x_(k+1) = (1 - k b T) x_k, unstable once k b T > 2.
    let (b, k) = (1.0, 1.0);
    let p = scalar_plant(0.0, b, 0.0);
    assert!(continuous_stable(&p, k));
    for (t, stable) in [(0.5, true), (1.9, true), (2.1, false), (3.0, false)] {
        let cl = static_gain(k, t, 0).closed_loop(&p, 1, 1).unwrap();
        assert_eq!((cl.nplant, cl.ncontroller, cl.nmemory), (1, 0, 0));
        let rho = cl.spectral_radius().unwrap();
        let exact = (1.0 - k * b * t).abs();
        assert!(
            (rho - exact).abs() <= 4.0 * f64::EPSILON,
            "T = {t}: {rho} vs {exact}"
        );
        assert_eq!(cl.is_stable().unwrap(), stable, "T = {t}");
    }
}

#[test]
fn one_sample_of_delay_halves_the_stable_gain() {
    // x_(k+1) = x_k + b T m_k, m_(k+1) = -k x_k: z^2 - z + k b T = 0, stable iff k b T < 1
    // (Jury), where the undelayed loop is stable up to 2.
    let (b, k) = (1.0, 1.0);
    let p = scalar_plant(0.0, b, 0.0);
    for (t, stable) in [(0.3, true), (0.8, true), (1.2, false), (1.8, false)] {
        let cl = static_gain(k, t, 1).closed_loop(&p, 1, 1).unwrap();
        assert_eq!(cl.nmemory, 1);
        let rho = cl.spectral_radius().unwrap();
        let exact = quadratic_radius(1.0, k * b * t);
        // A double root at k b T = 1/4 is not among these; the roots are simple.
        assert!((rho - exact).abs() <= 1e-14, "T = {t}: {rho} vs {exact}");
        assert_eq!(cl.is_stable().unwrap(), stable, "T = {t}");
        // Without the delay the same sample time is stable (k b T < 2).
        let undelayed = static_gain(k, t, 0).closed_loop(&p, 1, 1).unwrap();
        assert!(undelayed.is_stable().unwrap());
    }
}

#[test]
fn a_held_control_can_stabilise_a_loop_that_is_unstable_continuous() {
    // x' = -x + u, y = x + d22 u, u = -k y with k d22 = -1.5: the continuous algebraic loop
    // gives u = -k x / (1 + k d22), pole -1 + k / 0.5 = +1 (unstable). Sampled, the reading
    // sees the control held before it: y_k = x_k + d22 v_(k-1), state [x; v_(k-1)],
    //   [[Phi - Gamma k, -Gamma k d22], [-k, -k d22]],  Phi = e^-T, Gamma = 1 - e^-T,
    // trace Phi - Gamma k - k d22, determinant -k d22 Phi: stable for T = 2.
    let (k, d22) = (1.0, -1.5);
    let p = scalar_plant(-1.0, 1.0, d22);
    assert!(!continuous_stable(&p, k));
    for (t, stable) in [(2.0, true), (0.1, false)] {
        let cl = static_gain(k, t, 0).closed_loop(&p, 1, 1).unwrap();
        assert_eq!(cl.nmemory, 1, "D22 != 0 remembers the held control");
        let (phi, gamma) = ((-t).exp(), 1.0 - (-t).exp());
        let exact = quadratic_radius(phi - gamma * k - k * d22, -k * d22 * phi);
        let rho = cl.spectral_radius().unwrap();
        assert!((rho - exact).abs() <= 1e-14, "T = {t}: {rho} vs {exact}");
        println!("k d22 = -1.5, T = {t}: spectral radius {rho:.6} (closed form {exact:.6})");
        assert_eq!(cl.is_stable().unwrap(), stable, "T = {t}");
    }
}

/// The loop's one-step map built by running its recursion as a real-time implementation does
/// (a queue of computed controls, the reading with the control held before it), on each unit
/// state: the plant over one interval by nalgebra's matrix exponential of [[A, B2], [0, 0]] T.
fn by_recursion(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    dc: &DigitalController,
    with_d22: bool,
) -> DMatrix<f64> {
    let (nx, nu, ny) = (p.nstates(), ncon, nmeas);
    let nk = dc.nstates();
    let m_w = p.ninputs() - ncon;
    let a = to_na(&p.a);
    let b2 = to_na(&p.b).columns(m_w, nu).into_owned();
    let c2 = to_na(&p.c).rows(p.noutputs() - ny, ny).into_owned();
    let d22 = to_na(&p.d)
        .view((p.noutputs() - ny, m_w), (ny, nu))
        .into_owned();
    let t = dc.sample_time_s;
    let mut big = DMatrix::<f64>::zeros(nx + nu, nx + nu);
    big.view_mut((0, 0), (nx, nx)).copy_from(&(&a * t));
    big.view_mut((0, nx), (nx, nu)).copy_from(&(&b2 * t));
    let e = big.exp();
    let phi = e.view((0, 0), (nx, nx)).into_owned();
    let gamma = e.view((0, nx), (nx, nu)).into_owned();
    let (ad, bd, cd, dd) = (to_na(&dc.a), to_na(&dc.b), to_na(&dc.c), to_na(&dc.d));
    let d = dc.delay_samples;
    // The queue holds d + 1 controls: v_(k-1-d) (held over the last interval) .. v_(k-1).
    let nq = d + usize::from(with_d22);
    let n = nx + nk + nq * nu;
    let mut out = DMatrix::<f64>::zeros(n, n);
    for col in 0..n {
        let mut s = DVec::zeros(n);
        s[col] = 1.0;
        let x = s.rows(0, nx).into_owned();
        let xk = s.rows(nx, nk).into_owned();
        // queue[0] = v_(k-1), queue[j] = v_(k-1-j)
        let mut queue: Vec<DVec> = (0..nq)
            .map(|j| s.rows(nx + nk + j * nu, nu).into_owned())
            .collect();
        let held_before = if with_d22 {
            queue[d].clone()
        } else {
            DVec::zeros(nu)
        };
        let y = &c2 * &x + &d22 * &held_before;
        let v = &cd * &xk + &dd * &y;
        let xk1 = &ad * &xk + &bd * &y;
        queue.insert(0, v.clone());
        // u_k = v_(k-d): the newest for d = 0, else the d-th computed before
        let u = queue[d].clone();
        let x1 = &phi * &x + &gamma * &u;
        queue.truncate(nq);
        let mut s1 = DVec::zeros(n);
        s1.rows_mut(0, nx).copy_from(&x1);
        s1.rows_mut(nx, nk).copy_from(&xk1);
        for (j, q) in queue.iter().enumerate() {
            s1.rows_mut(nx + nk + j * nu, nu).copy_from(q);
        }
        out.set_column(col, &s1);
    }
    out
}

type DVec = nalgebra::DVector<f64>;

fn na_radius(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

#[test]
fn mimo_loops_match_their_recursion_built_independently() {
    let mut r = rng(32);
    let (nx, nw, nu, nz, ny) = (4, 1, 2, 1, 3);
    let mut worst = 0.0_f64;
    let mut verdicts = [0usize; 2];
    for trial in 0..12 {
        let with_d22 = trial % 2 == 0;
        let mut p = random_stable(&mut r, nx, nw + nu, nz + ny, false);
        if with_d22 {
            for i in 0..ny {
                for j in 0..nu {
                    p.d[(nz + i, nw + j)] = 0.3 * random_mat(&mut r, 1, 1)[(0, 0)];
                }
            }
        }
        // A random continuous controller (made stable), Tustin or ZOH, 0 to 2 delay samples.
        let kc = random_stable(&mut r, 3, ny, nu, true);
        let method = if trial % 3 == 0 {
            Discretisation::Zoh
        } else {
            Discretisation::Tustin
        };
        let t = [0.05, 0.3, 1.1][trial % 3];
        let dc = DigitalController::new(&kc, t, method, trial % 4 / 2 + trial % 2).unwrap();
        let cl = dc.closed_loop(&p, ny, nu).unwrap();
        let oracle = by_recursion(&p, ny, nu, &dc, with_d22);
        // The state orders agree (both [x; xk; v_(k-1); v_(k-2); ...]), so the matrices do.
        let e = rel_diff(&cl.a, &from_na(&oracle));
        let (rho, rho_na) = (cl.spectral_radius().unwrap(), na_radius(&oracle));
        let er = (rho - rho_na).abs() / rho_na.max(1.0);
        worst = worst.max(e).max(er);
        assert!(e < 1e-12, "trial {trial}: matrices differ by {e:e}");
        // eigenvalues: simple in these random loops, so accurate to a few eps ||a||
        assert!(er < 1e-12, "trial {trial}: {rho} vs {rho_na}");
        let stable = cl.is_stable().unwrap();
        assert_eq!(stable, rho_na < 1.0 - 1e-9, "trial {trial}: rho = {rho_na}");
        verdicts[usize::from(stable)] += 1;
    }
    println!(
        "sampled loop vs recursion (nalgebra expm, eigenvalues): worst {worst:.2e}; {} stable, {} unstable",
        verdicts[1], verdicts[0]
    );
    // both verdicts are exercised
    assert!(verdicts[0] > 0 && verdicts[1] > 0, "{verdicts:?}");
}

#[test]
fn the_discrete_rule_has_the_continuous_rules_margin() {
    let a = mat(2, 2, &[0.5, 0.0, 0.0, 0.2]);
    assert!(stable_radius(0.5, a.as_ref()));
    assert!(stable_radius(1.0 - 2.0 * STABILITY_MARGIN, a.as_ref()));
    assert!(!stable_radius(1.0 - 0.5 * STABILITY_MARGIN, a.as_ref()));
    assert!(!stable_radius(1.0, a.as_ref()));
    assert!(!stable_radius(f64::NAN, a.as_ref()));
    // the margin grows with the size of the entries, as the continuous rule's does
    let big = mat(1, 1, &[1e6]);
    assert!(!stable_radius(1.0 - 1e-7, big.as_ref()));
    assert!(stable_radius(1.0 - 1e-5, big.as_ref()));
    assert!(stable_radius(0.0, Mat::<f64>::zeros(0, 0).as_ref()));
}

#[test]
fn controllers_that_would_never_act_on_a_record_are_refused() {
    let ok = static_gain(1.0, 0.01, 3);
    ok.check_record_duration(10.0).unwrap();
    let slow = static_gain(1.0, 20.0, 0);
    match slow.check_record_duration(10.0) {
        Err(LtiError::InvalidArgument { what, value, .. }) => {
            assert_eq!((what, value), ("sample_time_s", 20.0));
        }
        r => panic!("{r:?}"),
    }
    let equal = static_gain(1.0, 10.0, 0);
    assert!(equal.check_record_duration(10.0).is_err());
    let late = static_gain(1.0, 0.5, 20);
    match late.check_record_duration(10.0) {
        Err(LtiError::InvalidArgument { what, value, .. }) => {
            assert_eq!((what, value), ("delay_samples", 10.0));
        }
        r => panic!("{r:?}"),
    }
    assert!(static_gain(1.0, 0.5, 19)
        .check_record_duration(10.0)
        .is_ok());
    assert!(ok.check_record_duration(f64::NAN).is_err());
    assert!(ok.check_record_duration(0.0).is_err());
}

#[test]
fn bad_shapes_are_typed_errors() {
    let p = scalar_plant(0.0, 1.0, 0.0);
    let two_out = DigitalController::new(
        &StateSpace::gain(mat(2, 1, &[1.0, 1.0])).unwrap(),
        0.1,
        Discretisation::Zoh,
        0,
    )
    .unwrap();
    assert!(matches!(
        two_out.closed_loop(&p, 1, 1),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
    assert!(static_gain(1.0, 0.1, 0).closed_loop(&p, 2, 1).is_err());
}

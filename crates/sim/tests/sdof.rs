//! Single-degree-of-freedom oscillator `m x'' + c x' + k x = F(t)` against closed forms
//! (Chopra, *Dynamics of Structures*, 4th ed., ch. 2-4: free vibration, harmonic, step and ramp
//! responses, each written here as particular + homogeneous solution).
#![allow(clippy::needless_range_loop)]

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    dopri45_with, lsim, lsim_with, rk4, Dopri45Options, Hold, LinearRhs, LsimOptions, Recording,
    Rhs, SampledInputs,
};

const M: f64 = 2.0;
const ZETA: f64 = 0.05;
const OMEGA: f64 = 2.0 * std::f64::consts::PI; // 1 Hz

fn kc() -> (f64, f64) {
    (M * OMEGA * OMEGA, 2.0 * ZETA * OMEGA * M)
}

fn sdof() -> StateSpace {
    let (k, c) = kc();
    let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-k / M, -c / M]][i][j]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0 / M][i]);
    StateSpace::new(a, b, Mat::identity(2, 2), Mat::zeros(2, 1))
        .unwrap()
        .with_output_names(["x", "v"])
        .unwrap()
}

/// Free vibration from x(0) = a, x'(0) = b: (displacement, velocity).
fn homogeneous(t: f64, a: f64, b: f64) -> (f64, f64) {
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    let s = ZETA * OMEGA;
    let bb = (b + s * a) / wd;
    let e = (-s * t).exp();
    let (sn, cs) = (wd * t).sin_cos();
    let x = e * (a * cs + bb * sn);
    let v = e * (-s * (a * cs + bb * sn) + wd * (-a * sn + bb * cs));
    (x, v)
}

fn times(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|k| k as f64 * dt).collect()
}

fn rel_err(h: &plumb_sim::Histories, exact: &[(f64, f64)]) -> f64 {
    let (x, v) = (h.signal("x").unwrap(), h.signal("v").unwrap());
    let px = exact.iter().fold(0.0_f64, |m, e| m.max(e.0.abs()));
    let pv = exact.iter().fold(0.0_f64, |m, e| m.max(e.1.abs()));
    let mut err = 0.0_f64;
    for (k, e) in exact.iter().enumerate() {
        err = err
            .max((x[k] - e.0).abs() / px)
            .max((v[k] - e.1).abs() / pv);
    }
    err
}

#[test]
fn free_vibration_both_holds_exact() {
    let dt = 0.01;
    let n = 1001;
    let u = vec![vec![0.0; n]];
    let exact: Vec<_> = times(n, dt)
        .iter()
        .map(|&t| homogeneous(t, 0.1, -0.2))
        .collect();
    for hold in [Hold::Foh, Hold::Zoh] {
        let h = lsim(
            &sdof(),
            &u,
            dt,
            Some(&[0.1, -0.2]),
            hold,
            &Recording::Outputs,
        )
        .unwrap();
        let e = rel_err(&h, &exact);
        println!("free vibration {hold:?}: max error / peak = {e:.2e}");
        assert!(e < 1e-12, "{hold:?}: {e}");
        assert_eq!(h.t.len(), n);
        assert!((h.t[n - 1] - 10.0).abs() < 1e-12);
    }
}

#[test]
fn step_response_both_holds_exact() {
    let (k, _) = kc();
    let (dt, n, f0) = (0.01, 1001, 3.0);
    let u = vec![vec![f0; n]];
    let exact: Vec<_> = times(n, dt)
        .iter()
        .map(|&t| {
            let (xh, vh) = homogeneous(t, -f0 / k, 0.0);
            (f0 / k + xh, vh)
        })
        .collect();
    for hold in [Hold::Foh, Hold::Zoh] {
        let h = lsim(&sdof(), &u, dt, None, hold, &Recording::Outputs).unwrap();
        let e = rel_err(&h, &exact);
        println!("step {hold:?}: max error / peak = {e:.2e}");
        assert!(e < 1e-12, "{hold:?}: {e}");
    }
}

#[test]
fn ramp_foh_to_roundoff_zoh_not() {
    let (k, c) = kc();
    let (dt, n, r) = (0.02, 501, 0.7);
    let u = vec![times(n, dt).iter().map(|t| r * t).collect::<Vec<_>>()];
    // x_p = (r/k)(t - c/k); homogeneous part cancels x_p(0) and x_p'(0).
    let exact: Vec<_> = times(n, dt)
        .iter()
        .map(|&t| {
            let (xh, vh) = homogeneous(t, r * c / (k * k), -r / k);
            (r / k * (t - c / k) + xh, r / k + vh)
        })
        .collect();
    let foh = rel_err(
        &lsim(&sdof(), &u, dt, None, Hold::Foh, &Recording::Outputs).unwrap(),
        &exact,
    );
    let zoh = rel_err(
        &lsim(&sdof(), &u, dt, None, Hold::Zoh, &Recording::Outputs).unwrap(),
        &exact,
    );
    println!("ramp: FOH error / peak = {foh:.2e}, ZOH = {zoh:.2e}");
    assert!(foh < 1e-12, "FOH {foh}");
    assert!(zoh > 1e-3, "ZOH should not be exact for a ramp: {zoh}");
}

/// Harmonic forcing F0 sin(W t) from rest: steady state + transient.
fn harmonic_exact(t: f64, f0: f64, w: f64) -> (f64, f64) {
    let (k, c) = kc();
    let det = (k - M * w * w).powi(2) + (c * w).powi(2);
    let p = f0 * (k - M * w * w) / det;
    let q = -f0 * c * w / det;
    let (sn, cs) = (w * t).sin_cos();
    let (xh, vh) = homogeneous(t, -q, -p * w);
    (p * sn + q * cs + xh, p * w * cs - q * w * sn + vh)
}

struct HarmonicRhs {
    f0: f64,
    w: f64,
}

impl Rhs for HarmonicRhs {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let (k, c) = kc();
        dx[0] = x[1];
        dx[1] = (self.f0 * (self.w * t).sin() - k * x[0] - c * x[1]) / M;
    }
}

#[test]
fn harmonic_forcing_transient_and_steady_state() {
    let (f0, w) = (5.0, 0.8 * OMEGA);
    let (dt, n) = (0.001, 8001);
    let t = times(n, dt);
    let exact: Vec<_> = t.iter().map(|&t| harmonic_exact(t, f0, w)).collect();
    let u = vec![t.iter().map(|t| f0 * (w * t).sin()).collect::<Vec<_>>()];
    // Sampled sine: FOH error is the interpolation error O((W dt)^2), ZOH's is O(W dt).
    let foh = rel_err(
        &lsim(&sdof(), &u, dt, None, Hold::Foh, &Recording::Outputs).unwrap(),
        &exact,
    );
    let zoh = rel_err(
        &lsim(&sdof(), &u, dt, None, Hold::Zoh, &Recording::Outputs).unwrap(),
        &exact,
    );
    println!("harmonic (sampled, dt = {dt}): FOH error / peak = {foh:.2e}, ZOH = {zoh:.2e}");
    // linear-interpolation error of the sine: (W dt)^2 / 8 = 3e-6 of the force amplitude
    assert!(foh < 1e-5, "FOH {foh}");
    assert!(zoh > 10.0 * foh);

    // DP45 on the exact sine, dense output at the sample times.
    let opts = Dopri45Options::default().with_rtol(1e-10).with_atol(1e-14);
    let mut got = vec![(0.0, 0.0); n];
    let stats = dopri45_with(
        &mut HarmonicRhs { f0, w },
        &[0.0, 0.0],
        &t,
        &opts,
        |_, k, _, x| got[k] = (x[0], x[1]),
    )
    .unwrap();
    let px = exact.iter().fold(0.0_f64, |m, e| m.max(e.0.abs()));
    let e_dp = got
        .iter()
        .zip(&exact)
        .fold(0.0_f64, |m, (g, e)| m.max((g.0 - e.0).abs() / px));
    println!("harmonic DP45 rtol 1e-10: error / peak = {e_dp:.2e}, {stats:?}");
    assert!(e_dp < 1e-8, "{e_dp}");
    // Steps far longer than dt: the dense output did the work.
    assert!(stats.accepted < n / 4, "{stats:?}");

    // RK4, 1 step per 0.01 s.
    let t_coarse = times(801, 0.01);
    let mut got4 = vec![0.0; 801];
    rk4(
        &mut HarmonicRhs { f0, w },
        &[0.0, 0.0],
        &t_coarse,
        1,
        None,
        |_, k, _, x| got4[k] = x[0],
    )
    .unwrap();
    let e4 = t_coarse.iter().zip(&got4).fold(0.0_f64, |m, (&t, g)| {
        m.max((g - harmonic_exact(t, f0, w).0).abs() / px)
    });
    println!("harmonic RK4 h = 0.01: error / peak = {e4:.2e}");
    assert!(e4 < 1e-5, "{e4}");
}

#[test]
fn ramp_dp45_and_rk4_on_sampled_inputs() {
    // LinearRhs reads the samples linearly, so the ramp is exact input for the integrators.
    let (k, c) = kc();
    let (dt, n, r) = (0.02, 501, 0.7);
    let t = times(n, dt);
    let u = vec![t.iter().map(|t| r * t).collect::<Vec<_>>()];
    let inputs = SampledInputs::new(&u, dt, 0.0).unwrap();
    let mut rhs = LinearRhs::new(&sdof(), inputs).unwrap();
    let exact: Vec<f64> = t
        .iter()
        .map(|&t| r / k * (t - c / k) + homogeneous(t, r * c / (k * k), -r / k).0)
        .collect();
    let px = exact.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
    let mut got = vec![0.0; n];
    let opts = Dopri45Options::default().with_rtol(1e-11).with_atol(1e-15);
    dopri45_with(&mut rhs, &[0.0, 0.0], &t, &opts, |_, k, _, x| got[k] = x[0]).unwrap();
    let e = got
        .iter()
        .zip(&exact)
        .fold(0.0_f64, |m, (g, e)| m.max((g - e).abs() / px));
    println!("ramp DP45: {e:.2e}");
    assert!(e < 1e-9);
    let mut got4 = vec![0.0; n];
    rk4(&mut rhs, &[0.0, 0.0], &t, 4, None, |_, k, _, x| {
        got4[k] = x[0]
    })
    .unwrap();
    let e4 = got4
        .iter()
        .zip(&exact)
        .fold(0.0_f64, |m, (g, e)| m.max((g - e).abs() / px));
    println!("ramp RK4 h = dt/4: {e4:.2e}");
    assert!(e4 < 1e-6);
}

#[test]
fn window_and_refine() {
    let (dt, n, r) = (0.02, 501, 0.7);
    let u = vec![times(n, dt).iter().map(|t| r * t).collect::<Vec<_>>()];
    let full = lsim(&sdof(), &u, dt, None, Hold::Foh, &Recording::States).unwrap();
    assert_eq!(full.names, ["x1", "x2"]);
    // Refining a linear-between-samples input changes nothing at the original samples (FOH).
    let mut opts = LsimOptions::default().with_record(Recording::OutputNames(vec!["v".into()]));
    opts.refine = 4;
    let fine = lsim_with(&sdof(), &u, dt, &opts).unwrap();
    assert_eq!(fine.len(), (n - 1) * 4 + 1);
    let v = fine.signal("v").unwrap();
    for k in 0..n {
        assert!((v[4 * k] - full.signals[1][k]).abs() <= 1e-12 * peak(&full.signals[1]));
        assert!((fine.t[4 * k] - full.t[k]).abs() < 1e-12);
    }
    // A window started from the state reached there reproduces the full run.
    let k0 = 100;
    let x0 = [full.signals[0][k0], full.signals[1][k0]];
    let mut opts = LsimOptions::default()
        .with_x0(x0.to_vec())
        .with_record(Recording::OutputIndices(vec![0]));
    opts.window = Some((k0 as f64 * dt, 6.0));
    let win = lsim_with(&sdof(), &u, dt, &opts).unwrap();
    assert_eq!(win.len(), 301 - k0);
    assert!((win.t[0] - 2.0).abs() < 1e-12);
    for (j, x) in win.signals[0].iter().enumerate() {
        assert!((x - full.signals[0][k0 + j]).abs() <= 1e-11 * peak(&full.signals[0]));
    }
    assert_eq!(win.final_state.len(), 2);
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

#[test]
fn both_kernels_agree() {
    use plumb_sim::{Divergence, Kernel, LsimPlan};
    let (dt, n) = (0.01, 1001);
    let u = vec![times(n, dt)
        .iter()
        .map(|t| (3.0 * t).sin())
        .collect::<Vec<_>>()];
    let plan = LsimPlan::new(&sdof(), dt, Hold::Foh, &Recording::StatesAndOutputs).unwrap();
    let a = plan
        .run(&u, Some(&[0.1, 0.0]), Divergence::default(), Kernel::Loops)
        .unwrap();
    let b = plan
        .run(&u, Some(&[0.1, 0.0]), Divergence::default(), Kernel::Faer)
        .unwrap();
    assert_eq!(a.names, ["x1", "x2", "x", "v"]);
    for (sa, sb) in a.signals.iter().zip(&b.signals) {
        for (x, y) in sa.iter().zip(sb) {
            assert!((x - y).abs() <= 1e-13 * peak(sa).max(1e-300));
        }
    }
}

/// The step loop runs in blocks of samples; across every block boundary (and for runs of one
/// and two samples) it must reproduce the plain FOH recursion
/// `x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1]`, `y[k] = C x[k] + D u[k]` on plumb-lti's
/// discrete matrices, states, outputs and final state alike, with both kernels.
#[test]
fn block_boundaries_reproduce_the_plain_recursion() {
    use faer::Mat;
    use plumb_sim::{Divergence, Kernel, LsimPlan};
    let base = sdof();
    // two inputs: the second drives the velocity row, D nonzero
    let sys = plumb_lti::ss(
        base.a.clone(),
        Mat::from_fn(2, 2, |i, j| {
            if j == 0 {
                base.b[(i, 0)]
            } else {
                0.3 * i as f64
            }
        }),
        base.c.clone(),
        Mat::from_fn(base.noutputs(), 2, |i, j| 0.1 * (i + 2 * j) as f64),
    )
    .unwrap();
    let dt = 0.02;
    let foh = sys.c2d_foh(dt).unwrap();
    for nsamp in [1usize, 2, 255, 256, 257, 258, 513, 700] {
        let u: Vec<Vec<f64>> = (0..2)
            .map(|j| {
                (0..nsamp)
                    .map(|k| ((1.0 + j as f64) * 0.37 * k as f64).sin())
                    .collect()
            })
            .collect();
        let x0 = [0.05, -0.2];
        let mut x = x0.to_vec();
        let mut want: Vec<Vec<f64>> = vec![Vec::new(); 2 + sys.noutputs()];
        for k in 0..nsamp {
            for i in 0..2 {
                want[i].push(x[i]);
            }
            for o in 0..sys.noutputs() {
                let y = (0..2).map(|i| sys.c[(o, i)] * x[i]).sum::<f64>()
                    + (0..2).map(|j| sys.d[(o, j)] * u[j][k]).sum::<f64>();
                want[2 + o].push(y);
            }
            if k + 1 < nsamp {
                x = (0..2)
                    .map(|i| {
                        (0..2).map(|l| foh.phi[(i, l)] * x[l]).sum::<f64>()
                            + (0..2)
                                .map(|j| {
                                    foh.gamma0[(i, j)] * u[j][k] + foh.gamma1[(i, j)] * u[j][k + 1]
                                })
                                .sum::<f64>()
                    })
                    .collect();
            }
        }
        let plan = LsimPlan::new(&sys, dt, Hold::Foh, &Recording::StatesAndOutputs).unwrap();
        for kernel in [Kernel::Loops, Kernel::Faer] {
            let h = plan
                .run(&u, Some(&x0), Divergence::default(), kernel)
                .unwrap();
            assert_eq!(h.t.len(), nsamp);
            for (got, w) in h.signals.iter().zip(&want) {
                assert_eq!(got.len(), nsamp);
                let scale = peak(w).max(1e-300);
                for (a, b) in got.iter().zip(w) {
                    assert!((a - b).abs() <= 1e-12 * scale, "N {nsamp}: {a} vs {b}");
                }
            }
            for i in 0..2 {
                assert!((h.final_state[i] - x[i]).abs() <= 1e-12 * (1.0 + x[i].abs()));
            }
        }
    }
}

//! The average-acceleration step (Newmark 1959, beta = 1/4, gamma = 1/2; Chopra, *Dynamics of
//! Structures*, 4th ed., table 15.3.3) that [`simulate_linear_building`] and
//! [`simulate_plastic_frame`] share, pinned in each loop against the closed form of the
//! discrete oscillator, not against each other.
//!
//! On `u'' + 2 zeta w u' + w^2 u = -a_g`, a_g a step from rest, the step is the trapezoidal
//! rule on `e = (u - u_s, u')` (u_s = -a_g / w^2), so `e_k = G^k e_0` with the Cayley map
//! `G = (I - h A / 2)^-1 (I + h A / 2)`, whose eigenvalues are `(1 + h mu / 2) / (1 - h mu / 2)`
//! for the oscillator's `mu = -zeta w +- i w sqrt(1 - zeta^2)`. Undamped it is a rotation by
//! `theta = 2 atan(w h / 2)`: no amplitude decay and the period lengthened by
//! `(w h / 2) / atan(w h / 2)` (Chopra, section 5.5.2).

use faer::Mat;
use plumb_sim::{simulate_linear_building, simulate_plastic_frame};
use plumb_structure::frame::{Fixity, Frame};
use plumb_structure::plastic::PlasticFrame;
use plumb_structure::{Building, Damping, Floor};

const MASS: f64 = 2.0e5;
const STIFFNESS: f64 = 8.0e7;
const LENGTH: f64 = 4.0;

fn one(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

/// The oscillator as a general building: `simulate_linear_building`'s path.
fn linear_path(c: f64, ag: &[f64], h: f64) -> Vec<f64> {
    let b = Building::new(
        one(MASS),
        one(STIFFNESS),
        vec![1.0],
        vec![Floor::dof("floor 1", 0)],
        &[LENGTH],
    )
    .unwrap()
    .with_damping(&Damping::Matrix(one(c)))
    .unwrap();
    let run = simulate_linear_building(&b, ag, h, None).unwrap();
    run.displacement[0].clone()
}

/// The oscillator as a frame: a horizontal truss (EA / L = k) from a fixed node to one free
/// only in ux, which carries the mass; `simulate_plastic_frame`'s path (no hinge, so every
/// step is its first Newton iteration on the elastic tangent).
fn frame_path(c: f64, ag: &[f64], h: f64) -> Vec<f64> {
    let mut f = Frame::new();
    let (n0, n1) = (
        f.add_node(0.0, 0.0).unwrap(),
        f.add_node(LENGTH, 0.0).unwrap(),
    );
    f.fix(n0, Fixity::FIXED).unwrap();
    let roller = Fixity {
        ux: false,
        uy: true,
        rz: true,
    };
    f.fix(n1, roller).unwrap();
    f.add_truss(n0, n1, STIFFNESS * LENGTH).unwrap();
    f.add_mass(n1, [MASS, 0.0, 0.0]).unwrap();
    let asm = f.assemble().unwrap();
    assert_eq!(asm.ndof(), 1);
    let b = asm
        .building(&[("floor 1".into(), n1)], &[LENGTH])
        .unwrap()
        .with_damping(&Damping::Matrix(one(c)))
        .unwrap();
    let mut pf = PlasticFrame::new(&f, &asm, &[None]).unwrap();
    let run = simulate_plastic_frame(&mut pf, &b, ag, h, None).unwrap();
    assert_eq!(run.stats.yielding_steps, 0);
    run.displacement[0].clone()
}

/// `u_k` of the discrete oscillator (ratio `zeta`) under the ground step `g` from rest, by the
/// eigenvalues of the Cayley map: `e_k = rho^k (cos(k theta) e_0 + sin(k theta) / (rho
/// sin theta) (G - rho cos theta I) e_0)`, `e_0 = (-u_s, 0)`.
fn closed_form(zeta: f64, g: f64, h: f64, steps: usize) -> Vec<f64> {
    let w = (STIFFNESS / MASS).sqrt();
    let us = -g / (w * w);
    // lambda = (1 + h mu / 2) / (1 - h mu / 2), mu = -zeta w + i w_d
    let (mr, mi) = (-zeta * w, w * (1.0 - zeta * zeta).sqrt());
    let (nr, ni) = (1.0 + h * mr / 2.0, h * mi / 2.0);
    let (dr, di) = (1.0 - h * mr / 2.0, -h * mi / 2.0);
    let den = dr * dr + di * di;
    let (lr, li) = ((nr * dr + ni * di) / den, (ni * dr - nr * di) / den);
    let (rho, theta) = (lr.hypot(li), li.atan2(lr));
    // G_11 from its 2x2 inverse: (1 + h zeta w - h^2 w^2 / 4) / (1 + h zeta w + h^2 w^2 / 4)
    let q = h * h * w * w / 4.0;
    let g11 = (1.0 + h * zeta * w - q) / (1.0 + h * zeta * w + q);
    let b = (g11 - lr) / li;
    (0..steps)
        .map(|k| {
            let (s, c) = (k as f64 * theta).sin_cos();
            us - us * rho.powi(k as i32) * (c + b * s)
        })
        .collect()
}

/// max |x - y| over the static displacement |u_s|.
fn gap(x: &[f64], y: &[f64], us: f64) -> f64 {
    x.iter()
        .zip(y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / us.abs()
}

#[test]
fn undamped_step_is_a_rotation_by_two_atan_of_half_w_h_in_both_loops() {
    let (g, h, steps) = (0.5, 0.01, 4000);
    let w = (STIFFNESS / MASS).sqrt();
    let us = -g / (w * w);
    let ag = vec![g; steps];
    let theta = 2.0 * (w * h / 2.0).atan();
    let exact: Vec<f64> = (0..steps)
        .map(|k| us * (1.0 - (k as f64 * theta).cos()))
        .collect();
    // the general formula agrees with the rotation at zeta = 0
    assert!(gap(&closed_form(0.0, g, h, steps), &exact, us) <= 1e-11);
    for (path, x) in [
        ("linear building", linear_path(0.0, &ag, h)),
        ("plastic frame", frame_path(0.0, &ag, h)),
    ] {
        let e = gap(&x, &exact, us);
        eprintln!("{path}: undamped step, gap {e:.2e} of u_s over {steps} steps");
        assert!(e <= 1e-10, "{path}: {e:e}");
        // no amplitude decay: |u - u_s| never exceeds |u_s|, and the samples of the last
        // cycles come within the sampling's cos(theta / 2) of it
        let swing: Vec<f64> = x.iter().map(|v| (v - us).abs() / us.abs()).collect();
        let peak = swing.iter().fold(0.0f64, |m, v| m.max(*v));
        let late = swing[steps * 4 / 5..].iter().fold(0.0f64, |m, v| m.max(*v));
        assert!(peak <= 1.0 + 1e-10, "{path}: grows to {peak}");
        assert!(late >= (theta / 2.0).cos(), "{path}: decays to {late}");
        // the period lengthened by (w h / 2) / atan(w h / 2), from the zero crossings of
        // u - u_s (linear interpolation: third order at a sine's zero)
        let d: Vec<f64> = x.iter().map(|v| v - us).collect();
        let cross: Vec<f64> = (1..steps)
            .filter(|&k| d[k - 1] * d[k] < 0.0)
            .map(|k| (k - 1) as f64 * h + h * d[k - 1] / (d[k - 1] - d[k]))
            .collect();
        let n = cross.len() - 1;
        let period = 2.0 * (cross[n] - cross[0]) / n as f64;
        let elongation = (w * h / 2.0) / (w * h / 2.0).atan();
        let t = 2.0 * std::f64::consts::PI / w;
        let rel = (period / t - elongation).abs() / (elongation - 1.0);
        eprintln!(
            "{path}: period {:.8} T, (w h / 2) / atan(w h / 2) = {elongation:.8}",
            period / t
        );
        assert!(rel <= 1e-2, "{path}: {} vs {elongation}", period / t);
    }
}

#[test]
fn damped_step_is_the_cayley_maps_power_in_both_loops() {
    let (zeta, g, h, steps) = (0.05, -1.5, 0.02, 3000);
    let w = (STIFFNESS / MASS).sqrt();
    let us = -g / (w * w);
    let c = 2.0 * zeta * w * MASS;
    let ag = vec![g; steps];
    let exact = closed_form(zeta, g, h, steps);
    // it settles on u_s
    assert!((exact[steps - 1] - us).abs() <= 1e-6 * us.abs());
    for (path, x) in [
        ("linear building", linear_path(c, &ag, h)),
        ("plastic frame", frame_path(c, &ag, h)),
    ] {
        let e = gap(&x, &exact, us);
        eprintln!("{path}: damped step, gap {e:.2e} of u_s over {steps} steps");
        assert!(e <= 1e-10, "{path}: {e:e}");
    }
}

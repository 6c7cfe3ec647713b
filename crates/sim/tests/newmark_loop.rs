//! [`newmark_sampled_loop`], the discrete map of one controller sample of the Newmark loop,
//! against two independent things: the run of [`simulate_linear_building`] itself, its state
//! read at every sample by a digital controller written here (the map's iterate must be the
//! run, sample by sample, and an unstable map's run must grow at its spectral radius), and
//! plumb-lti's exact zero-order-hold loop (`DigitalController::closed_loop`) of the continuous
//! building, which the map approaches as the substeps shrink.

use faer::Mat;
use plumb_dense::Par;
use plumb_lti::{DigitalController, Discretisation, StateSpace};
use plumb_sim::{
    newmark_sampled_loop, simulate_linear_building_with, FrameState, IntegrationFailure,
    LinearBuildingOptions, NewmarkReadings, SimError,
};
use plumb_structure::{Building, Damping, Floor};

/// A 3-DOF building (a coupled, consistent-like mass matrix), Rayleigh damped 3 % in modes 1
/// and 3.
fn building() -> Building {
    let m = Mat::from_fn(3, 3, |i, j| match (i, j) {
        _ if i == j => [2.0, 1.5, 1.0][i],
        (0, 1) | (1, 0) => 0.2,
        (1, 2) | (2, 1) => 0.1,
        _ => 0.0,
    });
    let ks = [400.0, 300.0, 200.0];
    let k = Mat::from_fn(3, 3, |i, j| {
        let below = |s: usize| ks[s];
        match (i, j) {
            _ if i == j => below(i) + if i + 1 < 3 { below(i + 1) } else { 0.0 },
            _ if j == i + 1 => -below(j),
            _ if i == j + 1 => -below(i),
            _ => 0.0,
        }
    });
    let floors = (0..3)
        .map(|i| Floor::dof(format!("floor {}", i + 1), i))
        .collect();
    Building::new(m, k, vec![1.0; 3], floors, &[3.0; 3])
        .unwrap()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.03,
            mode_i: 1,
            ratio_j: 0.03,
            mode_j: 3,
        })
        .unwrap()
}

/// Two devices, stories 1 and 3 (N per control unit on the dofs).
fn forces() -> Mat<f64> {
    Mat::from_fn(3, 2, |i, j| match (i, j) {
        (0, 0) => 1.0,
        (1, 1) => -1.0,
        (2, 1) => 1.0,
        _ => 0.0,
    })
}

/// Relative accelerations of the three floors and velocity of floor 3, the acceleration
/// readings compensated by a fraction of the held control.
fn readings() -> NewmarkReadings {
    let ca = Mat::from_fn(4, 3, |i, j| if i == j { 1.0 } else { 0.0 });
    let cv = Mat::from_fn(4, 3, |i, j| if i == 3 && j == 2 { 1.0 } else { 0.0 });
    let dh = Mat::from_fn(4, 2, |i, j| match (i, j) {
        (0, 0) => -0.3,
        (2, 1) => -0.4,
        _ => 0.0,
    });
    NewmarkReadings::zeros(4, 3, 2)
        .with_acceleration(ca)
        .with_velocity(cv)
        .with_held_control(dh)
}

/// A stable two-state controller from the 4 readings to the 2 controls, discretised by ZOH at
/// `t`.
fn controller(t: f64) -> DigitalController {
    let a = Mat::from_fn(2, 2, |i, j| [[-4.0, 6.0], [-6.0, -3.0]][i][j]);
    let b = Mat::from_fn(2, 4, |i, j| {
        [[0.5, -0.2, 0.3, 1.0], [0.1, 0.4, -0.6, 0.5]][i][j]
    });
    let c = Mat::from_fn(2, 2, |i, j| [[1.0, -0.5], [0.3, 0.8]][i][j]);
    let d = Mat::from_fn(2, 4, |i, j| {
        [[-0.2, 0.05, 0.0, -2.0], [0.0, -0.1, -0.15, -1.5]][i][j]
    });
    let k = StateSpace::new(a, b, c, d).unwrap();
    DigitalController::new(&k, t, Discretisation::Zoh, 0).unwrap()
}

/// The run's state at every controller sample, `[u; v; xk; c_prev]`, as a controller written
/// here reads it (y from the state the hook sees, the control held `every` record steps).
fn run_states(
    b: &Building,
    k: &DigitalController,
    ag: &[f64],
    dt: f64,
    substeps: usize,
) -> Vec<Vec<f64>> {
    let (bf, rd) = (forces(), readings());
    let every = (k.sample_time_s / dt).round() as usize;
    let (nk, ncon, nmeas) = (k.a.nrows(), k.c.nrows(), k.b.ncols());
    let mut xk = vec![0.0; nk];
    let mut held = vec![0.0; ncon];
    let mut states = Vec::new();
    let mut step = 0usize;
    let mut law = |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
        if step % every == 0 {
            let mut st: Vec<f64> = s.u.iter().chain(s.v).copied().collect();
            st.extend(&xk);
            st.extend(&held);
            states.push(st);
            let y: Vec<f64> = (0..nmeas)
                .map(|i| {
                    (0..3)
                        .map(|j| {
                            rd.displacement[(i, j)] * s.u[j]
                                + rd.velocity[(i, j)] * s.v[j]
                                + rd.acceleration[(i, j)] * s.a[j]
                        })
                        .sum::<f64>()
                        + (0..ncon)
                            .map(|j| rd.held_control[(i, j)] * held[j])
                            .sum::<f64>()
                })
                .collect();
            let c: Vec<f64> = (0..ncon)
                .map(|i| {
                    (0..nk).map(|j| k.c[(i, j)] * xk[j]).sum::<f64>()
                        + (0..nmeas).map(|j| k.d[(i, j)] * y[j]).sum::<f64>()
                })
                .collect();
            xk = (0..nk)
                .map(|i| {
                    (0..nk).map(|j| k.a[(i, j)] * xk[j]).sum::<f64>()
                        + (0..nmeas).map(|j| k.b[(i, j)] * y[j]).sum::<f64>()
                })
                .collect();
            held = c;
        }
        step += 1;
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = (0..ncon).map(|j| bf[(i, j)] * held[j]).sum();
        }
        Ok(())
    };
    let opts = LinearBuildingOptions::default().with_substeps(substeps);
    simulate_linear_building_with(b, ag, dt, &opts, Some(&mut law)).unwrap();
    states
}

/// [`run_states`]'s run with a divergence bound, its result.
fn run_with_bound(
    b: &Building,
    k: &DigitalController,
    ag: &[f64],
    dt: f64,
    bound: f64,
) -> Result<(), SimError> {
    let bf = forces();
    let rd = readings();
    let (ncon, nmeas) = (k.c.nrows(), k.b.ncols());
    let mut held = vec![0.0; ncon];
    let mut law = |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
        // the static law (no controller states)
        let y: Vec<f64> = (0..nmeas)
            .map(|i| {
                (0..3)
                    .map(|j| rd.velocity[(i, j)] * s.v[j] + rd.acceleration[(i, j)] * s.a[j])
                    .sum::<f64>()
                    + (0..ncon)
                        .map(|j| rd.held_control[(i, j)] * held[j])
                        .sum::<f64>()
            })
            .collect();
        held = (0..ncon)
            .map(|i| (0..nmeas).map(|j| k.d[(i, j)] * y[j]).sum())
            .collect();
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = (0..ncon).map(|j| bf[(i, j)] * held[j]).sum();
        }
        Ok(())
    };
    let opts = LinearBuildingOptions::default().with_divergence_bound(bound);
    simulate_linear_building_with(b, ag, dt, &opts, Some(&mut law)).map(|_| ())
}

/// A ground pulse over the first 0.2 s, then free vibration.
fn pulse(samples: usize) -> Vec<f64> {
    (0..samples)
        .map(|k| if k <= 20 { (k as f64 * 0.3).sin() } else { 0.0 })
        .collect()
}

fn apply(a: &Mat<f64>, x: &[f64]) -> Vec<f64> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)] * x[j]).sum())
        .collect()
}

/// The largest entry gap of `x` and `y` over the largest entry of `y`, per block of the
/// state (u, v, xk, c), the worst block.
fn block_gap(x: &[f64], y: &[f64], blocks: &[usize]) -> f64 {
    let mut start = 0;
    let mut worst = 0.0f64;
    for &len in blocks {
        let r = start..start + len;
        let peak = y[r.clone()].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let gap = x[r.clone()]
            .iter()
            .zip(&y[r])
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        worst = worst.max(gap / peak);
        start += len;
    }
    worst
}

#[test]
fn the_map_iterates_the_run_sample_by_sample() {
    let b = building();
    let dt = 0.01;
    for (substeps, every) in [(1, 1), (3, 2)] {
        let k = controller(every as f64 * dt);
        let opts = LinearBuildingOptions::default().with_substeps(substeps);
        let lp = newmark_sampled_loop(&b, forces().as_ref(), &readings(), &k, dt, &opts).unwrap();
        assert_eq!(lp.a.nrows(), 6 + 2 + 2);
        let ag = pulse(1201);
        let states = run_states(&b, &k, &ag, dt, substeps);
        let blocks = [3, 3, 2, 2];
        // from the first sample after the pulse (ag zero at both ends of its steps) on
        let first = 21 / every + 1;
        let mut worst = 0.0f64;
        for w in states[first..].windows(2) {
            worst = worst.max(block_gap(&apply(&lp.a, &w[0]), &w[1], &blocks));
        }
        // and the map's 200th power from there
        let mut s = states[first].clone();
        for _ in 0..200 {
            s = apply(&lp.a, &s);
        }
        let far = block_gap(&s, &states[first + 200], &blocks);
        let radius = lp.spectral_radius().unwrap();
        eprintln!(
            "substeps {substeps}, every {every}: one-sample gap {worst:.2e}, 200 samples {far:.2e}; radius {radius:.6}"
        );
        // rounding (seen 2.0e-13 and 1.1e-12 for one sample, 7.6e-13 after 200), 10-100x
        assert!(worst <= 2e-11, "{worst:e}");
        assert!(far <= 2e-11, "{far:e}");
        assert!(lp.is_stable().unwrap());
    }
}

/// The exact ZOH loop of the continuous building x = [u; v] with the same devices, readings
/// and controller: `y_k = C2 x_k + D22 u_(k-1)`, D22 the readings' acceleration feed of the
/// held force plus their own held-control term.
fn zoh_radius(b: &Building, k: &DigitalController) -> f64 {
    let n = b.ndof();
    let mi = plumb_dense::inverse(b.mass(), Par::Seq);
    let (mk, mc, mb) = (&mi * b.stiffness(), &mi * b.damping(), &mi * forces());
    let rd = readings();
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -mk[(i - n, j)],
        (false, false) => -mc[(i - n, j - n)],
        _ => 0.0,
    });
    let ncon = 2;
    let bm = Mat::from_fn(2 * n, 1 + ncon, |i, j| match (i < n, j) {
        (false, 0) => -b.ground_influence()[i - n],
        (false, j) => mb[(i - n, j - 1)],
        _ => 0.0,
    });
    let ca_mk = &rd.acceleration * &mk;
    let ca_mc = &rd.acceleration * &mc;
    let c = Mat::from_fn(4, 2 * n, |i, j| {
        if j < n {
            rd.displacement[(i, j)] - ca_mk[(i, j)]
        } else {
            rd.velocity[(i, j - n)] - ca_mc[(i, j - n)]
        }
    });
    let d22 = &rd.acceleration * &mb + &rd.held_control;
    let d = Mat::from_fn(
        4,
        1 + ncon,
        |i, j| if j == 0 { 0.0 } else { d22[(i, j - 1)] },
    );
    let plant = StateSpace::new(a, bm, c, d).unwrap();
    k.closed_loop(&plant, 4, ncon)
        .unwrap()
        .spectral_radius()
        .unwrap()
}

#[test]
fn the_map_tends_to_the_zero_order_hold_loop_as_the_substeps_grow() {
    let b = building();
    let dt = 0.01;
    let k = controller(dt);
    let zoh = zoh_radius(&b, &k);
    let mut last = f64::INFINITY;
    for substeps in [1, 4, 16, 64, 256, 1000] {
        let opts = LinearBuildingOptions::default().with_substeps(substeps);
        let lp = newmark_sampled_loop(&b, forces().as_ref(), &readings(), &k, dt, &opts).unwrap();
        let gap = (lp.spectral_radius().unwrap() - zoh).abs();
        eprintln!("substeps {substeps}: gap to the ZOH radius {zoh:.8}: {gap:.3e}");
        assert!(gap < last, "{substeps}: {gap:e} after {last:e}");
        last = gap;
    }
    // the held force's lag shrinks as O(h) (seen 1.4e-5 at 1, 2.1e-8 at 1000 substeps)
    assert!(last <= 1e-7, "{last:e}");
}

#[test]
fn an_unstable_map_is_a_run_that_grows_at_its_spectral_radius() {
    let b = building();
    let dt = 0.01;
    let k = static_law(-1.49, 2, 1);
    let opts = LinearBuildingOptions::default();
    let lp = newmark_sampled_loop(&b, forces().as_ref(), &readings(), &k, dt, &opts).unwrap();
    let radius = lp.spectral_radius().unwrap();
    let zoh = zoh_radius(&b, &k);
    eprintln!("Newmark radius {radius:.6}, ZOH {zoh:.6}");
    assert!(!lp.is_stable().unwrap());
    assert!(zoh < 1.0, "the exact loop is stable: {zoh}");
    let ag = pulse(4002);
    let states = run_states(&b, &k, &ag, dt, 1);
    let norm = |s: &[f64]| s.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (k0, k1) = (2000, 4000);
    let rate = (norm(&states[k1]) / norm(&states[k0])).powf(1.0 / (k1 - k0) as f64);
    eprintln!(
        "growth per sample over {} samples: {rate:.9} (radius {radius:.9}, gap {:.1e})",
        k1 - k0,
        rate - radius
    );
    // the stable modes' share after 2000 samples, e^-13 (seen 4.9e-11), 100x that
    assert!((rate - radius).abs() <= 5e-9, "{rate} {radius}");
    // a divergence bound (10 times the uncontrolled run's peak) stops the run once a
    // displacement passes it
    let free = simulate_linear_building_with(&b, &ag, dt, &opts, None).unwrap();
    let peak = free
        .displacement
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let bound = 10.0 * peak;
    let grow = states
        .iter()
        .position(|s| s[..3].iter().any(|x| x.abs() > bound));
    let e = run_with_bound(&b, &k, &ag, dt, bound).unwrap_err();
    match e {
        SimError::Integration { failure, time, .. } => {
            assert_eq!(failure, IntegrationFailure::Diverged);
            // the sample the controller's own record passes the bound at (its step's end)
            let k = grow.expect("the run passes the bound");
            assert!((time - k as f64 * dt).abs() <= 1.5 * dt, "{time} {k}");
        }
        e => panic!("{e}"),
    }
    // and its substeps stabilise it
    let fine = LinearBuildingOptions::default().with_substeps(10);
    let lp = newmark_sampled_loop(&b, forces().as_ref(), &readings(), &k, dt, &fine).unwrap();
    assert!(lp.is_stable().unwrap());
}

/// Static feedback `c_1 = g y_2` (device 2 on floor 3's acceleration reading): the loop
/// through the held force's direct feed of the reading, an eigenvalue near -1 whose crossing
/// the Newmark lag brings forward (at gain -1.482 with 1 substep, -1.494 exactly).
fn static_law(g: f64, reading: usize, control: usize) -> DigitalController {
    let d = Mat::from_fn(
        2,
        4,
        |i, j| if i == control && j == reading { g } else { 0.0 },
    );
    let k = StateSpace::new(Mat::zeros(0, 0), Mat::zeros(0, 4), Mat::zeros(2, 0), d).unwrap();
    DigitalController::new(&k, 0.01, Discretisation::Zoh, 0).unwrap()
}

#[test]
fn bad_arguments_are_named() {
    let b = building();
    let opts = LinearBuildingOptions::default();
    let k = controller(0.015);
    let e = newmark_sampled_loop(&b, forces().as_ref(), &readings(), &k, 0.01, &opts).unwrap_err();
    assert!(e.to_string().contains("sample_time_s"), "{e}");
    let k = controller(0.01);
    let e = newmark_sampled_loop(&b, Mat::zeros(3, 3).as_ref(), &readings(), &k, 0.01, &opts)
        .unwrap_err();
    assert!(e.to_string().contains("forces"), "{e}");
    let e = newmark_sampled_loop(
        &b,
        forces().as_ref(),
        &readings(),
        &k,
        0.01,
        &opts.with_substeps(1001),
    )
    .unwrap_err();
    assert!(e.to_string().contains("substeps"), "{e}");
}

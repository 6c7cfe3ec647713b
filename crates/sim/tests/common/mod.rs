//! Shared test fixtures: the seed building built by hand (no plumb-structure), its state-space
//! pieces, and the El Centro record read by hand.
#![allow(dead_code)]

pub mod records;

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    BoucWenShape, BoucWenStory, ClosedLoop, ClosedLoopOptions, Disturbance, Histories,
    HystereticStories,
};

pub const MASSES: [f64; 5] = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3];
pub const STIFFNESS: [f64; 5] = [147e6, 113e6, 99e6, 89e6, 84e6];
/// Control unit: 1 MN.
pub const UNIT: f64 = 1e6;

pub struct Building {
    pub m: Mat<f64>,
    pub k: Mat<f64>,
    pub c: Mat<f64>,
    pub omegas: Vec<f64>,
}

/// Shear building with Rayleigh damping of 5 % in modes 1 and 5.
pub fn seed_building() -> Building {
    let n = 5;
    let m = Mat::from_fn(n, n, |i, j| if i == j { MASSES[i] } else { 0.0 });
    let mut k = Mat::<f64>::zeros(n, n);
    for s in 0..n {
        // story s connects floor s-1 (ground for s = 0) and floor s
        k[(s, s)] += STIFFNESS[s];
        if s > 0 {
            k[(s - 1, s - 1)] += STIFFNESS[s];
            k[(s, s - 1)] -= STIFFNESS[s];
            k[(s - 1, s)] -= STIFFNESS[s];
        }
    }
    // Frequencies from the symmetric M^-1/2 K M^-1/2 (nalgebra as the independent oracle).
    let ks = nalgebra::DMatrix::from_fn(n, n, |i, j| k[(i, j)] / (MASSES[i] * MASSES[j]).sqrt());
    let mut w2: Vec<f64> = ks.symmetric_eigen().eigenvalues.iter().cloned().collect();
    w2.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let omegas: Vec<f64> = w2.iter().map(|v| v.sqrt()).collect();
    let (w1, w5, z) = (omegas[0], omegas[4], 0.05);
    let a0 = 2.0 * z * w1 * w5 / (w1 + w5);
    let a1 = 2.0 * z / (w1 + w5);
    let c = Mat::from_fn(n, n, |i, j| a0 * m[(i, j)] + a1 * k[(i, j)]);
    Building { m, k, c, omegas }
}

/// B0: force u_j pushes floor j and pulls floor j-1 (5 x 5).
pub fn b0() -> Mat<f64> {
    Mat::from_fn(5, 5, |i, j| {
        if i == j {
            1.0
        } else if i + 1 == j {
            -1.0
        } else {
            0.0
        }
    })
}

pub fn minv(b: &Building) -> Mat<f64> {
    Mat::from_fn(5, 5, |i, j| if i == j { 1.0 / b.m[(i, i)] } else { 0.0 })
}

/// State x = [q; q'] matrices: A, B_ground (-1 on velocity rows), B_force (MN).
pub fn state_matrices(b: &Building) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = 5;
    let mi = minv(b);
    let mik = &mi * &b.k;
    let mic = &mi * &b.c;
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => (i + n == j) as u8 as f64,
        (false, true) => -mik[(i - n, j)],
        (false, false) => -mic[(i - n, j - n)],
    });
    let bg = Mat::from_fn(2 * n, 1, |i, _| if i < n { 0.0 } else { -1.0 });
    let mib0 = &mi * &b0();
    let bf = Mat::from_fn(
        2 * n,
        n,
        |i, j| if i < n { 0.0 } else { UNIT * mib0[(i - n, j)] },
    );
    (a, bg, bf)
}

/// Open-loop building: input ag, outputs all states.
pub fn building_ground_ss(b: &Building) -> StateSpace {
    let (a, bg, _) = state_matrices(b);
    StateSpace::new(a, bg, Mat::identity(10, 10), Mat::zeros(10, 1)).unwrap()
}

/// Physical outputs: inputs [ag; u (MN)], outputs [q; q'; abs acc; drift; story force (N)].
pub fn physical(b: &Building) -> StateSpace {
    let n = 5;
    let (a, bg, bf) = state_matrices(b);
    let np = 5 * n;
    let mut c = Mat::<f64>::zeros(np, 2 * n);
    let mut d = Mat::<f64>::zeros(np, 1 + n);
    for i in 0..n {
        c[(i, i)] = 1.0;
        c[(n + i, n + i)] = 1.0;
        for j in 0..2 * n {
            c[(2 * n + i, j)] = a[(n + i, j)];
        }
        for j in 0..n {
            d[(2 * n + i, 1 + j)] = bf[(n + i, j)];
        }
        // ground feedthrough to abs acc: q'' = ... - ag, abs = q'' + ag -> 0
        d[(2 * n + i, 0)] = bg[(n + i, 0)] + 1.0;
        c[(3 * n + i, i)] = 1.0;
        if i > 0 {
            c[(3 * n + i, i - 1)] = -1.0;
        }
        d[(4 * n + i, 1 + i)] = UNIT;
    }
    let mut bb = Mat::<f64>::zeros(2 * n, 1 + n);
    for i in 0..2 * n {
        bb[(i, 0)] = bg[(i, 0)];
        for j in 0..n {
            bb[(i, 1 + j)] = bf[(i, j)];
        }
    }
    let mut names = Vec::new();
    for g in ["q", "v", "a", "drift", "F"] {
        for i in 1..=n {
            names.push(format!("{g}{i}"));
        }
    }
    StateSpace::new(a, bb, c, d)
        .unwrap()
        .with_output_names(names)
        .unwrap()
}

/// Generalised plant: w = [ag], u = 5 story forces (MN); z = [100 q; u]; y = abs acc of all
/// floors (D22 != 0). nmeas = 5, ncon = 5.
pub fn plant(b: &Building) -> StateSpace {
    let n = 5;
    let phys = physical(b);
    let (a, _, _) = state_matrices(b);
    let nz = 2 * n;
    let ny = n;
    let mut c = Mat::<f64>::zeros(nz + ny, 2 * n);
    let mut d = Mat::<f64>::zeros(nz + ny, 1 + n);
    for i in 0..n {
        c[(i, i)] = 100.0;
        d[(n + i, 1 + i)] = 1.0;
        for j in 0..2 * n {
            c[(nz + i, j)] = phys.c[(2 * n + i, j)];
        }
        for j in 0..=n {
            d[(nz + i, j)] = phys.d[(2 * n + i, j)];
        }
    }
    let mut names: Vec<String> = (1..=2 * n).map(|i| format!("z{i}")).collect();
    names.extend((1..=n).map(|i| format!("acc{i}")));
    let mut inames = vec!["ag".to_string()];
    inames.extend((1..=n).map(|i| format!("u{i}")));
    StateSpace::new(a, phys.b.clone(), c, d)
        .unwrap()
        .with_output_names(names)
        .unwrap()
        .with_input_names(inames)
        .unwrap()
}

/// A test controller on the 5 absolute accelerations: leaky integrators (about the absolute
/// floor velocities) and story forces -g B0' v, with a small acceleration feedthrough so the
/// D22 loop matters.
pub fn controller(gain_mn_per_mps: f64, feedthrough: f64) -> StateSpace {
    let n = 5;
    let leak = 0.3;
    let b0t = b0().transpose().to_owned();
    let a = Mat::from_fn(n, n, |i, j| if i == j { -leak } else { 0.0 });
    let b = Mat::<f64>::identity(n, n);
    let c = Mat::from_fn(n, n, |i, j| -gain_mn_per_mps * b0t[(i, j)]);
    let d = Mat::from_fn(n, n, |i, j| -feedthrough * b0t[(i, j)]);
    StateSpace::new(a, b, c, d).unwrap()
}

/// El Centro 1940 NS (RSN6 ELC180) in m/s^2 at dt = 0.01 s: the AT2 text plumb-excitation
/// compiles in (4 header lines, values in g), so the test needs no file outside the crate.
/// The flag is kept for callers that report which record they ran; it is always true.
pub fn el_centro() -> (Vec<f64>, f64, bool) {
    let text = plumb_excitation::DEFAULT_RECORD_TEXT;
    let vals: Vec<f64> = text
        .lines()
        .skip(4)
        .flat_map(|l| l.split_whitespace())
        .map(|v| v.parse::<f64>().unwrap() * 9.80665)
        .collect();
    assert_eq!(vals.len(), 5372, "NPTS of El Centro");
    (vals, 0.01, true)
}

pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
}

/// The plant with 10 w channels: [ag; 5 sensor noises (gain 0.01 into y); 4 f channels on the
/// displacement rows of floors 1-4], u = 5 forces (MN), z = [100 q; u], y = 5 abs acc + noise.
pub fn plant_10w(b: &Building) -> StateSpace {
    let p1 = plant(b);
    let (nx, nz, ny, nu) = (10, 10, 5, 5);
    let nw = 10;
    let bm = Mat::from_fn(nx, nw + nu, |i, j| {
        if j == 0 {
            p1.b[(i, 0)]
        } else if j < 6 {
            0.0
        } else if j < nw {
            (i == j - 6) as u8 as f64
        } else {
            p1.b[(i, 1 + j - nw)]
        }
    });
    let dm = Mat::from_fn(nz + ny, nw + nu, |i, j| {
        if j == 0 {
            p1.d[(i, 0)]
        } else if j < 6 {
            if i >= nz && i - nz == j - 1 {
                0.01
            } else {
                0.0
            }
        } else if j < nw {
            0.0
        } else {
            p1.d[(i, 1 + j - nw)]
        }
    });
    StateSpace::new(p1.a.clone(), bm, p1.c.clone(), dm)
        .unwrap()
        .with_output_names(p1.output_names.clone())
        .unwrap()
}

/// A 10-state controller: the leaky integrators of [`controller`] followed by first-order
/// low-pass filters (time constant 0.05 s) whose outputs drive the forces.
pub fn controller_10(gain: f64, feedthrough: f64) -> StateSpace {
    let n = 5;
    let (leak, tau) = (0.3, 0.05);
    let b0t = b0().transpose().to_owned();
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i == j {
            if i < n {
                -leak
            } else {
                -1.0 / tau
            }
        } else if i >= n && j == i - n {
            1.0 / tau
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(2 * n, n, |i, j| (i == j) as u8 as f64);
    let c = Mat::from_fn(
        n,
        2 * n,
        |i, j| if j >= n { -gain * b0t[(i, j - n)] } else { 0.0 },
    );
    let d = Mat::from_fn(n, n, |i, j| -feedthrough * b0t[(i, j)]);
    StateSpace::new(a, b, c, d).unwrap()
}

/// The first `n` samples of El Centro on the ground channel and, on each other input of
/// [`plant_10w`] (sensor noise, forces), a sine of amplitude 0.02 at 5 + j rad/s: every
/// channel driven.
pub fn every_channel_driven(n: usize) -> Disturbance {
    let (ag, dt, _) = el_centro();
    let mut ex = Disturbance::ground(dt, ag[..n].to_vec());
    for j in 1..10 {
        let s = (0..n)
            .map(|i| 0.02 * ((5.0 + j as f64) * i as f64 * dt).sin())
            .collect();
        ex = ex.with_channel(plumb_sim::Channel::Index(j), s);
    }
    ex
}

/// The exact (FOH) run of the linear loop of the 5-story plant `p` with controller `k`.
pub fn linear_run(
    p: &StateSpace,
    phys: &StateSpace,
    k: &StateSpace,
    ex: &Disturbance,
) -> Histories {
    ClosedLoop::new(p, 5, 5, phys, Some(k))
        .unwrap()
        .simulate(ex, &ClosedLoopOptions::default())
        .unwrap()
}

// ---- yielding stories (tests/yielding.rs, benches/yielding.rs) ----

/// The story-force maps of the hand-built building: a story force of 1 N acts like an
/// inter-story actuator of 1 N (plumb-structure's `story_force_maps` computes the same).
pub fn maps(b: &Building, stories: Vec<BoucWenStory>) -> HystereticStories {
    let n = 5;
    let mib0 = &minv(b) * &b0();
    let t = Mat::from_fn(n, n, |i, j| {
        if i == j {
            1.0
        } else if j + 1 == i {
            -1.0
        } else {
            0.0
        }
    });
    HystereticStories {
        stories,
        drift: Mat::from_fn(n, 2 * n, |i, j| if j < n { t[(i, j)] } else { 0.0 }),
        state_input: Mat::from_fn(2 * n, n, |i, j| if i >= n { mib0[(i - n, j)] } else { 0.0 }),
        measurement_input: mib0.clone(),
        physical_input: Mat::from_fn(5 * n, n, |i, j| {
            if (2 * n..3 * n).contains(&i) {
                mib0[(i - 2 * n, j)]
            } else {
                0.0
            }
        }),
    }
}

pub fn stories(yield_drift: &[f64], alpha: f64, shape: BoucWenShape) -> Vec<BoucWenStory> {
    (0..5)
        .map(|j| BoucWenStory::new(STIFFNESS[j], yield_drift[j], alpha).with_shape(shape))
        .collect()
}

/// Peak drifts of a run, stories 1 to 5.
pub fn drift_peaks(run: &Histories) -> Vec<f64> {
    (1..=5)
        .map(|j| run.peak(&format!("drift{j}")).unwrap())
        .collect()
}

//! The seed preset of docs/SEED.md, built by hand (shared by tests and the bench).
#![allow(dead_code)]

use faer::Mat;
use plumb_lti::StateSpace;

pub const MASSES: [f64; 5] = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3];
pub const STIFFNESS: [f64; 5] = [147e6, 113e6, 99e6, 89e6, 84e6];
pub const W1: f64 = 6.3347;
pub const W5: f64 = 42.5594;
pub const SENSORS: [usize; 3] = [0, 2, 4];

pub struct Building {
    pub m: Mat<f64>,
    pub k: Mat<f64>,
    pub c: Mat<f64>,
    /// 5 x 5, control units MN -> N
    pub b0: Mat<f64>,
}

pub fn building() -> Building {
    let n = 5;
    let m = Mat::from_fn(n, n, |i, j| if i == j { MASSES[i] } else { 0.0 });
    let mut k = Mat::<f64>::zeros(n, n);
    for s in 0..n {
        // story s connects floor s-1 (ground for s = 0) and floor s
        k[(s, s)] += STIFFNESS[s];
        if s > 0 {
            k[(s - 1, s - 1)] += STIFFNESS[s];
            k[(s - 1, s)] -= STIFFNESS[s];
            k[(s, s - 1)] -= STIFFNESS[s];
        }
    }
    let zeta = 0.05;
    let a0 = 2.0 * zeta * W1 * W5 / (W1 + W5);
    let a1 = 2.0 * zeta / (W1 + W5);
    let c = Mat::from_fn(n, n, |i, j| a0 * m[(i, j)] + a1 * k[(i, j)]);
    // u_j pushes floor j and pulls floor j-1
    let b0 = Mat::from_fn(n, n, |i, j| {
        if i == j {
            1e6
        } else if j >= 1 && i == j - 1 {
            -1e6
        } else {
            0.0
        }
    });
    Building { m, k, c, b0 }
}

/// T: lower bidiagonal, 1 on the diagonal, -1 below.
pub fn drift_operator(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        if i == j {
            1.0
        } else if i == j + 1 {
            -1.0
        } else {
            0.0
        }
    })
}

/// Generalised plant: w = [ag; noise 1,3,5; (f)], u = 5 forces (MN),
/// z = [100 (I + alpha T) q; 1.0 u], y = absolute accelerations of floors 1,3,5 + 0.01 noise.
pub fn seed_plant(alpha: f64, robust: bool) -> StateSpace {
    let n = 5;
    let bd = building();
    let minv = Mat::from_fn(n, n, |i, j| if i == j { 1.0 / MASSES[i] } else { 0.0 });
    let mk = &minv * &bd.k;
    let mc = &minv * &bd.c;
    let mb = &minv * &bd.b0;
    let ns = 2 * n;
    let a = Mat::from_fn(ns, ns, |i, j| {
        if i < n {
            if j == i + n {
                1.0
            } else {
                0.0
            }
        } else if j < n {
            -mk[(i - n, j)]
        } else {
            -mc[(i - n, j - n)]
        }
    });
    let nw = 4 + usize::from(robust);
    let nu = n;
    let b = Mat::from_fn(ns, nw + nu, |i, j| {
        if j == 0 {
            if i >= n {
                -1.0
            } else {
                0.0
            }
        } else if j < 4 {
            0.0
        } else if j < nw {
            if i < 4 {
                1.0
            } else {
                0.0
            }
        } else if i >= n {
            mb[(i - n, j - nw)]
        } else {
            0.0
        }
    });
    let t = drift_operator(n);
    let e = Mat::from_fn(
        n,
        n,
        |i, j| if i == j { 1.0 } else { 0.0 } + alpha * t[(i, j)],
    );
    let nz = 2 * n;
    let ny = 3;
    let c = Mat::from_fn(nz + ny, ns, |i, j| {
        if i < n {
            if j < n {
                100.0 * e[(i, j)]
            } else {
                0.0
            }
        } else if i < nz {
            0.0
        } else {
            let f = SENSORS[i - nz];
            if j < n {
                -mk[(f, j)]
            } else {
                -mc[(f, j - n)]
            }
        }
    });
    let d = Mat::from_fn(nz + ny, nw + nu, |i, j| {
        if i < n {
            0.0
        } else if i < nz {
            if j >= nw && j - nw == i - n {
                1.0
            } else {
                0.0
            }
        } else {
            let f = SENSORS[i - nz];
            if (1..4).contains(&j) {
                if j - 1 == i - nz {
                    0.01
                } else {
                    0.0
                }
            } else if j >= nw {
                mb[(f, j - nw)]
            } else {
                0.0
            }
        }
    });
    let mut inames = vec!["ag".to_string(), "n1".into(), "n3".into(), "n5".into()];
    if robust {
        inames.push("f".into());
    }
    inames.extend((1..=5).map(|k| format!("u{k}")));
    let mut onames: Vec<String> = (1..=5).map(|k| format!("e{k}")).collect();
    onames.extend((1..=5).map(|k| format!("zu{k}")));
    onames.extend(["a1", "a3", "a5"].iter().map(|s| s.to_string()));
    StateSpace::new(a, b, c, d)
        .unwrap()
        .with_input_names(inames)
        .unwrap()
        .with_output_names(onames)
        .unwrap()
}

//! Seeded random generalised plants for the synthesis tests: 2-6 states, 1-2 controls and
//! measurements, with D11, D22 and cross terms (D12'C1, B1 D21' nonzero) as chosen.
#![allow(dead_code)]

use super::plant;
use faer::Mat;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize, s: f64) -> Mat<f64> {
    // sum of uniforms: cheap approximately normal entries
    Mat::from_fn(r, c, |_, _| {
        s * ((0..4).map(|_| rng.random::<f64>() - 0.5).sum::<f64>())
    })
}

#[derive(Clone, Copy, Debug)]
pub struct Variant {
    pub d11: bool,
    pub d22: bool,
    pub cross: bool,
}

pub fn random_plant(rng: &mut ChaCha8Rng, v: Variant) -> (plumb_lti::StateSpace, usize, usize) {
    let n = rng.random_range(2..=6);
    let nu = rng.random_range(1..=2);
    let ny = rng.random_range(1..=2);
    let nw1 = rng.random_range(1..=2);
    let nz1 = rng.random_range(1..=2);
    let (nw, nz) = (nw1 + ny, nz1 + nu);
    let a = randn(rng, n, n, 1.5);
    let mut b1 = randn(rng, n, nw, 1.0);
    let b2 = randn(rng, n, nu, 1.0);
    let mut c1 = randn(rng, nz, n, 1.0);
    let c2 = randn(rng, ny, n, 1.0);
    let (d12, d21) = if v.cross {
        let mut d12 = randn(rng, nz, nu, 1.0);
        let mut d21 = randn(rng, ny, nw, 1.0);
        for i in 0..nu {
            d12[(nz1 + i, i)] += 1.5;
        }
        for i in 0..ny {
            d21[(i, nw1 + i)] += 1.5;
        }
        (d12, d21)
    } else {
        // normalised-orthogonal: D12 = [0; R], D21 = [0 R~], C1 rows of u zero, B1 cols of noise zero
        let d12 = Mat::from_fn(
            nz,
            nu,
            |i, j| if i == nz1 + j { 1.0 + j as f64 } else { 0.0 },
        );
        let d21 = Mat::from_fn(
            ny,
            nw,
            |i, j| if j == nw1 + i { 0.5 + i as f64 } else { 0.0 },
        );
        for i in nz1..nz {
            for j in 0..n {
                c1[(i, j)] = 0.0;
            }
        }
        for j in nw1..nw {
            for i in 0..n {
                b1[(i, j)] = 0.0;
            }
        }
        (d12, d21)
    };
    let d11 = if v.d11 {
        randn(rng, nz, nw, 0.8)
    } else {
        Mat::zeros(nz, nw)
    };
    let d22 = if v.d22 {
        randn(rng, ny, nu, 1.0)
    } else {
        Mat::zeros(ny, nu)
    };
    (plant(a, b1, b2, c1, c2, d11, d12, d21, d22), ny, nu)
}

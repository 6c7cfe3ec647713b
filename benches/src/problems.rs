//! Deterministic Riccati test problems (seeded ChaCha8), shared by the criterion benches and the
//! peer comparison so both sides solve bit-identical matrices.
//!
//! Every problem is stated twice: in the `G` form plumb solves, `A'X + XA - X G X + Q = 0`, and
//! in the `(B, R)` form of SciPy's `solve_continuous_are`, with `G = B R^-1 B'`. `R` is diagonal
//! (`+1` for control columns, `-gamma^2` for disturbance columns), so `G` is formed exactly.

use faer::{Mat, Side};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The kind of a Riccati benchmark problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CareKind {
    /// LQR-type: `A` random (about half its eigenvalues unstable), `G = B B'` positive
    /// semidefinite, `Q = C'C`.
    Stabilisable,
    /// H-infinity full-information type: `G = B2 B2' - gamma^-2 B1 B1'` indefinite,
    /// `Q = C1'C1`, at a level `gamma` where a stabilising solution is guaranteed to exist.
    HinfIndefinite,
}

impl CareKind {
    /// Short name used in benchmark ids and file names.
    pub fn tag(self) -> &'static str {
        match self {
            CareKind::Stabilisable => "care_random",
            CareKind::HinfIndefinite => "care_hinf",
        }
    }
}

/// One Riccati problem `A'X + XA - X G X + Q = 0`, with `G = B diag(r)^-1 B'`.
#[derive(Clone, Debug)]
pub struct CareProblem {
    pub kind: CareKind,
    pub n: usize,
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    /// Diagonal of `R`.
    pub r: Vec<f64>,
    pub g: Mat<f64>,
    pub q: Mat<f64>,
    /// The level used for the indefinite kind (`None` for the LQR kind).
    pub gamma: Option<f64>,
}

impl CareProblem {
    /// `kind_n<n>`, e.g. `care_hinf_n50`.
    pub fn name(&self) -> String {
        format!("{}_n{}", self.kind.tag(), self.n)
    }
}

/// The state dimensions benchmarked.
pub const CARE_SIZES: [usize; 6] = [10, 20, 50, 100, 200, 400];
/// The matrix-exponential sizes benchmarked.
pub const EXPM_SIZES: [usize; 4] = [10, 20, 50, 100];
/// Story counts of the `care` scaling table (state dimension 2n).
pub const SCALING_CARE_STORIES: [usize; 6] = [5, 10, 20, 50, 100, 200];
/// Story counts of the `hinfsyn` scaling table.
pub const SCALING_HINF_STORIES: [usize; 4] = [5, 10, 20, 50];

/// Quick mode (`PLUMB_BENCH_QUICK` set and not `0`): the benches drop their largest sizes.
pub fn quick_mode() -> bool {
    std::env::var("PLUMB_BENCH_QUICK").is_ok_and(|v| v != "0" && !v.is_empty())
}

/// `sizes`, without those above `quick_max` in quick mode.
pub fn sizes(sizes: &[usize], quick_max: usize) -> Vec<usize> {
    let q = quick_mode();
    sizes
        .iter()
        .copied()
        .filter(|&n| !q || n <= quick_max)
        .collect()
}

fn rng_for(kind: CareKind, n: usize) -> ChaCha8Rng {
    let k = match kind {
        CareKind::Stabilisable => 1u64,
        CareKind::HinfIndefinite => 2u64,
    };
    ChaCha8Rng::seed_from_u64(0x706c_756d_6200_0000 ^ (k << 32) ^ n as u64)
}

/// An `r x c` matrix of independent standard normal entries times `scale`.
pub fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize, scale: f64) -> Mat<f64> {
    let mut m = Mat::zeros(r, c);
    // Fill column by column so the sequence is defined independently of faer's layout.
    for j in 0..c {
        for i in 0..r {
            let z: f64 = StandardNormal.sample(rng);
            m[(i, j)] = scale * z;
        }
    }
    m
}

/// `B diag(r)^-1 B'`, symmetrised exactly.
fn gram(b: &Mat<f64>, r: &[f64]) -> Mat<f64> {
    let n = b.nrows();
    let mut g = Mat::zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let mut s = 0.0;
            for (k, rk) in r.iter().enumerate() {
                s += b[(i, k)] * b[(j, k)] / rk;
            }
            g[(i, j)] = s;
            g[(j, i)] = s;
        }
    }
    g
}

/// `C' C`, symmetrised exactly.
fn ctc(c: &Mat<f64>) -> Mat<f64> {
    let n = c.ncols();
    let mut q = Mat::zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let mut s = 0.0;
            for k in 0..c.nrows() {
                s += c[(k, i)] * c[(k, j)];
            }
            q[(i, j)] = s;
            q[(j, i)] = s;
        }
    }
    q
}

fn spectral_norm(m: &Mat<f64>) -> f64 {
    m.singular_values()
        .ok()
        .and_then(|s| s.first().copied())
        .unwrap_or_else(|| m.norm_l2())
}

/// The LQR-type problem of size `n`: `A` with N(0, 1/n) entries (spectrum roughly the unit
/// disc, so about half unstable), `B` n x m and `C` m x n with m = max(1, n/5) standard normal
/// columns/rows, `R = I`. (A, B) controllable and (C, A) observable with probability one.
pub fn random_care(n: usize) -> CareProblem {
    let mut rng = rng_for(CareKind::Stabilisable, n);
    let m = (n / 5).max(1);
    let a = randn(&mut rng, n, n, 1.0 / (n as f64).sqrt());
    let b = randn(&mut rng, n, m, 1.0);
    let c = randn(&mut rng, m, n, 1.0);
    let r = vec![1.0; m];
    let g = gram(&b, &r);
    let q = ctc(&c);
    CareProblem {
        kind: CareKind::Stabilisable,
        n,
        a,
        b,
        r,
        g,
        q,
        gamma: None,
    }
}

/// The H-infinity-type problem of size `n`: the full-information X-equation
/// `A'X + XA - X (B2 B2' - gamma^-2 B1 B1') X + C1'C1 = 0`.
///
/// `A = A0 - c I` with `A0` N(0, 1/n) and `c` chosen so that `A + A'` <= `-2 mu I`, mu = 0.5.
/// Then `||(jw - A)^-1|| <= 1/mu` for every w, so `||C1 (sI - A)^-1 B1||_inf <= ||C1|| ||B1|| / mu`
/// and by the bounded real lemma a stabilising solution exists for any `gamma` above that bound
/// (the control term only helps). We take `gamma = 1.05` times the bound; B1 has n/4 columns and
/// B2 n/10, so `G` has many negative eigenvalues of size comparable to its positive ones.
pub fn hinf_care(n: usize) -> CareProblem {
    let mut rng = rng_for(CareKind::HinfIndefinite, n);
    let m1 = (n / 4).max(1);
    let m2 = (n / 10).max(1);
    let p = (n / 4).max(1);
    let mut a = randn(&mut rng, n, n, 1.0 / (n as f64).sqrt());
    let b1 = randn(&mut rng, n, m1, 1.0);
    let b2 = randn(&mut rng, n, m2, 1.0 / (n as f64).sqrt());
    let c1 = randn(&mut rng, p, n, 1.0 / (n as f64).sqrt());
    let mu = 0.5;
    let mut sym = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            sym[(i, j)] = 0.5 * (a[(i, j)] + a[(j, i)]);
        }
    }
    let lmax = sym
        .self_adjoint_eigenvalues(Side::Lower)
        .ok()
        .and_then(|v| v.last().copied())
        // Gershgorin bound as a fallback: never smaller than the true maximum.
        .unwrap_or_else(|| {
            (0..n)
                .map(|i| (0..n).map(|j| sym[(i, j)].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        });
    let shift = lmax + mu;
    for i in 0..n {
        a[(i, i)] -= shift;
    }
    let gamma = 1.05 * spectral_norm(&c1) * spectral_norm(&b1) / mu;
    let mut b = Mat::zeros(n, m2 + m1);
    let mut r = Vec::with_capacity(m2 + m1);
    for j in 0..m2 {
        for i in 0..n {
            b[(i, j)] = b2[(i, j)];
        }
        r.push(1.0);
    }
    for j in 0..m1 {
        for i in 0..n {
            b[(i, m2 + j)] = b1[(i, j)];
        }
        r.push(-gamma * gamma);
    }
    let g = gram(&b, &r);
    let q = ctc(&c1);
    CareProblem {
        kind: CareKind::HinfIndefinite,
        n,
        a,
        b,
        r,
        g,
        q,
        gamma: Some(gamma),
    }
}

/// The problem of the given kind and size.
pub fn care_problem(kind: CareKind, n: usize) -> CareProblem {
    match kind {
        CareKind::Stabilisable => random_care(n),
        CareKind::HinfIndefinite => hinf_care(n),
    }
}

/// The scale-free residual `||A'X + XA - XGX + Q||_F / (||Q||_F + 2||A'X||_F + ||XGX||_F)`.
pub fn care_residual(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, x: &Mat<f64>) -> f64 {
    let atx = a.transpose() * x;
    let xgx = x * g * x;
    let res = &atx + atx.transpose() - &xgx + q;
    let den = q.norm_l2() + 2.0 * atx.norm_l2() + xgx.norm_l2();
    if den == 0.0 {
        res.norm_l2()
    } else {
        res.norm_l2() / den
    }
}

/// A random square matrix for the matrix-exponential benchmark: N(0, 1/n) entries scaled to
/// 1-norm `norm1` (so the scaling-and-squaring step count is fixed across sizes).
pub fn expm_matrix(n: usize, norm1: f64) -> Mat<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x6578_706d ^ n as u64);
    let mut a = randn(&mut rng, n, n, 1.0);
    let n1 = (0..n)
        .map(|j| (0..n).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = norm1 / n1;
    for j in 0..n {
        for i in 0..n {
            a[(i, j)] *= s;
        }
    }
    a
}

/// The half orders n of the Hamiltonian eigenvalue benchmark (matrices of order 2n).
pub const HAMILTONIAN_SIZES: [usize; 7] = [10, 20, 50, 100, 200, 400, 800];

/// A level Hamiltonian `[A, B B'/gamma^2; -C'C, -A']` of order 2n, as the H-infinity norm's
/// level tests build it: A with lightly damped modes (damping 0.02-0.04, 0.5 to 50 rad/s) in
/// random orthogonal coordinates, B and C random with `max(1, n/10)` inputs and outputs,
/// D = 0, gamma = 1/4 of the largest gain at the modes' frequencies, so that the level is
/// crossed. Returns (A, G, Q, the full matrix).
pub fn hamiltonian_problem(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(0x6861_6d00 ^ n as u64);
    let mut r = || -> f64 { StandardNormal.sample(&mut rng) };
    let q = Mat::from_fn(n, n, |_, _| r()).qr().compute_Q();
    let mut modal = Mat::<f64>::zeros(n, n);
    let mut k = 0;
    while k + 1 < n {
        let w = 0.5 * 100f64.powf(k as f64 / n as f64);
        let zeta = 0.02 + 0.01 * ((k / 2) % 3) as f64;
        modal[(k, k)] = -zeta * w;
        modal[(k + 1, k + 1)] = -zeta * w;
        modal[(k, k + 1)] = w;
        modal[(k + 1, k)] = -w;
        k += 2;
    }
    if k < n {
        modal[(k, k)] = -1.0;
    }
    let a = &q * &modal * q.transpose();
    let m = (n / 10).max(1);
    let b = Mat::from_fn(n, m, |_, _| r());
    let c = Mat::from_fn(m, n, |_, _| r());
    // gamma: a quarter of the largest |C (jw - A)^-1 B| entry-sum proxy at the modes: the
    // Frobenius norm of B times C's over the smallest damping, scaled; crossings exist
    let gain = b.norm_l2() * c.norm_l2() / (0.02 * 0.5 * n as f64);
    let gamma = 0.25 * gain;
    let g = &b * b.transpose() * faer::Scale(1.0 / (gamma * gamma));
    let qq = c.transpose() * &c * faer::Scale(-1.0);
    let h = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => g[(i, j - n)],
        (false, true) => qq[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    });
    (a, g, qq, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_symmetric() {
        for kind in [CareKind::Stabilisable, CareKind::HinfIndefinite] {
            let p1 = care_problem(kind, 20);
            let p2 = care_problem(kind, 20);
            assert_eq!(p1.a, p2.a);
            assert_eq!(p1.g, p2.g);
            for i in 0..20 {
                for j in 0..20 {
                    assert_eq!(p1.g[(i, j)], p1.g[(j, i)]);
                    assert_eq!(p1.q[(i, j)], p1.q[(j, i)]);
                }
            }
        }
    }

    #[test]
    fn hinf_problem_is_indefinite_and_a_is_dissipative() {
        let p = hinf_care(40);
        let ev = p.g.self_adjoint_eigenvalues(Side::Lower).unwrap();
        assert!(
            ev[0] < -1e-6 * ev[39].abs(),
            "G should have a negative eigenvalue: {ev:?}"
        );
        assert!(ev[39] > 0.0);
        let mut s = Mat::<f64>::zeros(40, 40);
        for i in 0..40 {
            for j in 0..40 {
                s[(i, j)] = p.a[(i, j)] + p.a[(j, i)];
            }
        }
        let es = s.self_adjoint_eigenvalues(Side::Lower).unwrap();
        assert!(es[39] <= -0.999, "A + A' <= -2 mu I: {}", es[39]);
    }
}

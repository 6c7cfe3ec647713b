//! The H-infinity norm by the Hamiltonian level-set iteration.
//!
//! N. A. Bruinsma, M. Steinbuch, "A fast algorithm to compute the H-infinity-norm of a
//! transfer function matrix", Systems & Control Letters 14:287-293, 1990 (Algorithm, sec. 3);
//! S. Boyd, V. Balakrishnan, "A regularity result for the singular values of a transfer
//! matrix and a quadratically convergent algorithm for computing its L-infinity norm",
//! Systems & Control Letters 15:1-7, 1990.
//!
//! For `gamma > sigma_max(D)` and `R = gamma^2 I - D'D`, `gamma` is a singular value of
//! `G(jw)` exactly when `jw` is an eigenvalue of the Hamiltonian
//!
//! ```text
//! H(gamma) = [  A + B R^-1 D' C          B R^-1 B'              ]
//!            [ -C' (I + D R^-1 D') C    -(A + B R^-1 D' C)'      ]
//! ```
//!
//! (Bruinsma-Steinbuch eq. 5 up to the similarity diag(I, gamma I)). Starting from the lower
//! bound `max(sigma_max(D), sigma_max(G(0)), sigma_max(G(j w_p)))` at pole-based test
//! frequencies `w_p` (sec. 3 of the paper, extended to the most lightly damped poles), each
//! step tests a level `gamma` just above `gamma_lb`, takes the imaginary-axis eigenvalues
//! `w_1 < ... < w_k` of H and raises `gamma_lb` to the largest `sigma_max(G(j m_i))` over the
//! midpoints `m_i = (w_i + w_(i+1)) / 2`. Here the tested level is `(1 + tol) gamma_lb` and
//! the returned norm is the lower bound itself, so its relative error is below `tol`; a
//! final golden-section search on the crossing interval that produced the lower bound
//! sharpens the peak frequency (and the norm, to within `~1e-16 / zeta^2` relative for a peak of
//! damping `zeta`).
//!
//! Robustness measures (the seed plant is badly scaled):
//! - the system is balanced by a diagonal state scaling (SLICOT TB01ID) and H by `dgebal`'s
//!   diagonal similarity before its eigenvalues are computed;
//! - an eigenvalue counts as imaginary when `|Re l| <= AXIS_TOL (|l| + scale)`, a relative
//!   test; the tolerance is deliberately loose, because a false candidate only costs one
//!   frequency evaluation: every lower bound is a true `sigma_max(G(jw))`, never inferred
//!   from eigenvalues;
//! - the iteration stops when no imaginary eigenvalue remains, or when the midpoints do not
//!   exceed the tested level (for true crossings bounding an interval with
//!   `sigma_max > gamma` some midpoint must), so spurious candidates cannot loop.

use faer::{c64, Mat};
use plumb_dense::{all_finite, blocks, eye, mul, mul3, norm1, sigma_max, Lu, Parallelism};

use crate::balance::{balance_matrix, balance_system};
use crate::{FrequencyResponse, LtiError, StateSpace};

/// An eigenvalue `l` of the Hamiltonian is taken as imaginary when
/// `|Re l| <= AXIS_TOL * (|l| + 1e-3 * ||H||_1 / n)`.
const AXIS_TOL: f64 = 1e-6;
/// Iteration budget of the level-set iteration (it converges quadratically; typical counts
/// are 2 to 6).
const MAX_ITER: usize = 60;
/// Number of lightly damped poles whose frequencies seed the lower bound.
const POLE_SEEDS: usize = 12;
/// Budget of the final golden-section refinement of the peak.
const GOLDEN_STEPS: usize = 60;
/// The golden-section refinement stops when its interval is below this fraction of the
/// frequency: `sigma_max` is flat to second order at a smooth peak, so a frequency within
/// `1e-8` relative moves the norm by `~1e-16 / zeta^2` relative for a mode of damping
/// `zeta`, far below the level-set tolerance it sharpens; narrower intervals only cost
/// frequency evaluations.
const GOLDEN_REL_WIDTH: f64 = 1e-8;

/// The H-infinity norm `sup_w sigma_max(G(jw))` and a frequency where it is attained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// The norm: `sigma_max(G(j peak_frequency))`, a lower bound within the relative
    /// tolerance of the true norm.
    pub norm: f64,
    /// The frequency (rad/s) of the peak; `f64::INFINITY` when the supremum is approached
    /// only as `w -> inf` (the peak is `sigma_max(D)`).
    pub peak_frequency: f64,
    /// The level certified to exceed the norm (`norm <= true norm <= upper_bound`, up to the
    /// reliability of the imaginary-axis eigenvalue test).
    pub upper_bound: f64,
    /// Number of Hamiltonian eigenvalue problems solved.
    pub iterations: usize,
}

/// `sigma_max(G(jw))` of an already balanced system.
fn sigma_at(fr: &FrequencyResponse, w: f64) -> Result<f64, LtiError> {
    fr.sigma_max_at(w)
}

/// The level-gamma Hamiltonian H(gamma) of the module docs, balanced by `dgebal`'s diagonal
/// similarity, with the scale of its imaginary-axis test. Shared with plumb-synthesis's
/// single-level test, which solves the eigenvalue problem with its own QR algorithm.
#[derive(Debug, Clone)]
pub struct LevelHamiltonian {
    /// The balanced H(gamma), of order 2n.
    pub h: Mat<f64>,
    /// `1e-3 ||H||_1 / 2n`: the absolute part of the imaginary-axis test.
    scale: f64,
}

impl LevelHamiltonian {
    /// Builds H(gamma) of `sys` (which the caller has balanced; `gamma > sigma_max(D)`).
    pub fn new(sys: &StateSpace, gamma: f64) -> Result<Self, LtiError> {
        let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
        let (a, b, c, d) = (&sys.a, &sys.b, &sys.c, &sys.d);
        let par = Parallelism::Auto.par(2 * n);
        // R = gamma^2 I - D'D (positive definite because gamma > sigma_max(D)).
        let dtd = mul(d.transpose(), d, par);
        let r = Mat::from_fn(m, m, |i, j| {
            (if i == j { gamma * gamma } else { 0.0 }) - dtd[(i, j)]
        });
        let lu = Lu::new(&r, par);
        // R^-1 [D'C, B']
        let rhs = blocks(
            &[m],
            &[n, n],
            &[&[
                Some(mul(d.transpose(), c, par).as_ref()),
                Some(b.transpose()),
            ]],
        );
        let sol = lu.solve(&rhs);
        let rdc = sol.as_ref().submatrix(0, 0, m, n).to_owned();
        let rbt = sol.as_ref().submatrix(0, n, m, n).to_owned();
        let ah = a + &mul(b, &rdc, par);
        let g = mul(b, &rbt, par);
        // I + D R^-1 D'
        let rdt = lu.solve(d.transpose());
        let inner = &eye(p) + &mul(d, &rdt, par);
        let q = mul3(c.transpose(), &inner, c, par);
        let mq = Mat::from_fn(n, n, |i, j| -q[(i, j)]);
        let mah = Mat::from_fn(n, n, |i, j| -ah[(j, i)]);
        let mut h = blocks(
            &[n, n],
            &[n, n],
            &[
                &[Some(ah.as_ref()), Some(g.as_ref())],
                &[Some(mq.as_ref()), Some(mah.as_ref())],
            ],
        );
        if !all_finite(&h) {
            return Err(LtiError::Numerical {
                what: "H-infinity norm",
                detail: format!("Hamiltonian at gamma = {gamma:e} is not finite"),
            });
        }
        balance_matrix(&mut h);
        let scale = 1e-3 * norm1(h.as_ref()) / (2 * n).max(1) as f64;
        Ok(Self { h, scale })
    }

    /// The crossing frequencies (>= 0, sorted): `Im l` of the eigenvalues `l` of H with
    /// `Im l >= 0` and `|Re l| <= AXIS_TOL (|l| + scale)`.
    pub fn axis_frequencies(&self, eigenvalues: &[c64]) -> Vec<f64> {
        let mut w: Vec<f64> = eigenvalues
            .iter()
            .filter(|l| l.im >= 0.0 && l.re.abs() <= AXIS_TOL * (l.norm() + self.scale))
            .map(|l| l.im)
            .collect();
        w.sort_by(f64::total_cmp);
        w
    }
}

/// Crossing frequencies (>= 0, sorted) of the level `gamma`, from the imaginary-axis
/// eigenvalues of H(gamma).
fn crossings(sys: &StateSpace, gamma: f64) -> Result<Vec<f64>, LtiError> {
    let lh = LevelHamiltonian::new(sys, gamma)?;
    let eig = plumb_riccati::schur::eigvals(lh.h.as_ref()).map_err(|e| LtiError::Numerical {
        what: "H-infinity norm (Hamiltonian eigenvalues)",
        detail: e.to_string(),
    })?;
    Ok(lh.axis_frequencies(&eig))
}

/// Golden-section maximisation of `sigma_max(G(jw))` on `[lo, hi]` (the crossing interval
/// that produced the lower bound `(s0, w0)`), to sharpen the peak frequency and the norm
/// beyond the level-set tolerance. Returns the best point seen (at least `(s0, w0)`).
fn golden_refine(
    fr: &FrequencyResponse,
    lo: f64,
    hi: f64,
    w0: f64,
    s0: f64,
) -> Result<(f64, f64), LtiError> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    let mut best = (s0, w0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let mut f1 = sigma_at(fr, x1)?;
    let mut f2 = sigma_at(fr, x2)?;
    for _ in 0..GOLDEN_STEPS {
        if f1 > best.0 {
            best = (f1, x1);
        }
        if f2 > best.0 {
            best = (f2, x2);
        }
        if (b - a) <= GOLDEN_REL_WIDTH * b.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = sigma_at(fr, x1)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = sigma_at(fr, x2)?;
        }
    }
    Ok(best)
}

/// Lower-bound seeds: `w = 0`, and for the poles with the largest `|Im p| / |Re p|` (and the
/// Bruinsma-Steinbuch choice, the pole maximising `|Im p / (Re p |p|)|`, or the smallest
/// `|p|` if all are real) the frequencies `|Im p|` and `|p|`.
fn seed_frequencies(poles: &[c64]) -> Vec<f64> {
    let mut seeds = vec![0.0];
    let complex: Vec<&c64> = poles.iter().filter(|p| p.im > 0.0).collect();
    if complex.is_empty() {
        if let Some(p) = poles.iter().min_by(|x, y| x.norm().total_cmp(&y.norm())) {
            seeds.push(p.norm());
        }
    } else {
        let bs = complex.iter().max_by(|x, y| {
            let kx = (x.im / (x.re * x.norm())).abs();
            let ky = (y.im / (y.re * y.norm())).abs();
            kx.total_cmp(&ky)
        });
        if let Some(p) = bs {
            seeds.push(p.norm());
        }
        let mut ranked = complex.clone();
        ranked.sort_by(|x, y| (y.im / y.re.abs()).total_cmp(&(x.im / x.re.abs())));
        for p in ranked.iter().take(POLE_SEEDS) {
            seeds.push(p.im);
            seeds.push(p.norm());
        }
    }
    seeds
}

impl StateSpace {
    /// The H-infinity norm to relative tolerance 1e-9 (see [`StateSpace::hinf_norm_tol`]).
    pub fn hinf_norm(&self) -> Result<HinfNorm, LtiError> {
        self.hinf_norm_tol(1e-9)
    }

    /// The H-infinity norm of a stable system by the Bruinsma-Steinbuch / Boyd-Balakrishnan
    /// iteration, to relative tolerance `rel_tol` (in `[1e-14, 0.1]`), with the peak
    /// frequency. Errors with [`LtiError::Unstable`] when a pole has `Re >= 0`.
    pub fn hinf_norm_tol(&self, rel_tol: f64) -> Result<HinfNorm, LtiError> {
        if self.nstates() == 0 || self.ninputs() == 0 || self.noutputs() == 0 {
            return self.hinf_norm_with_poles(&[], rel_tol);
        }
        let poles = self.poles()?;
        self.hinf_norm_with_poles(&poles, rel_tol)
    }

    /// [`StateSpace::hinf_norm_tol`] of a system whose poles the caller has already computed
    /// (by [`StateSpace::poles`]; `poles` must be all of them, as they decide stability and
    /// seed the lower bound): saves the eigenvalue problem of A where the caller checked
    /// stability itself, as hinfsyn's closed-loop verification does.
    pub fn hinf_norm_with_poles(&self, poles: &[c64], rel_tol: f64) -> Result<HinfNorm, LtiError> {
        if !(1e-14..=0.1).contains(&rel_tol) {
            return Err(LtiError::InvalidArgument {
                what: "rel_tol",
                value: rel_tol,
                expected: "a relative tolerance in [1e-14, 0.1]",
            });
        }
        let par = Parallelism::Auto.par(self.noutputs().max(self.ninputs()));
        let sigma_d = sigma_max(self.d.as_ref(), par).map_err(|e| LtiError::Numerical {
            what: "singular values of D",
            detail: e.to_string(),
        })?;
        if self.nstates() == 0 || self.ninputs() == 0 || self.noutputs() == 0 {
            return Ok(HinfNorm {
                norm: sigma_d,
                peak_frequency: 0.0,
                upper_bound: sigma_d,
                iterations: 0,
            });
        }
        if poles.len() != self.nstates() {
            return Err(LtiError::InvalidArgument {
                what: "poles",
                value: poles.len() as f64,
                expected: "all the poles of the system (one per state)",
            });
        }
        let abscissa = poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
        if !crate::stable_abscissa(abscissa, self.a.as_ref()) {
            return Err(LtiError::Unstable {
                what: "H-infinity norm",
                max_real_part: abscissa,
            });
        }
        let (sys, _) = balance_system(self);
        let fr = FrequencyResponse::new(&sys)?;

        // Initial lower bound.
        let mut lb = sigma_d;
        let mut peak = f64::INFINITY;
        for w in seed_frequencies(poles) {
            let s = sigma_at(&fr, w)?;
            if s > lb {
                lb = s;
                peak = w;
            }
        }
        if lb == 0.0 {
            return Ok(HinfNorm {
                norm: 0.0,
                peak_frequency: 0.0,
                upper_bound: 0.0,
                iterations: 0,
            });
        }

        // The crossing interval in which the current lower bound was found.
        let mut bracket: Option<(f64, f64)> = None;
        for iter in 1..=MAX_ITER {
            let gamma = (1.0 + rel_tol) * lb;
            let w = crossings(&sys, gamma)?;
            let mut best = (f64::NEG_INFINITY, 0.0, (0.0, 0.0));
            for pair in w.windows(2) {
                let mid = 0.5 * (pair[0] + pair[1]);
                let s = sigma_at(&fr, mid)?;
                if s > best.0 {
                    best = (s, mid, (pair[0], pair[1]));
                }
            }
            if best.0 > lb {
                lb = best.0;
                peak = best.1;
                bracket = Some(best.2);
            }
            if best.0 <= gamma {
                if let Some((lo, hi)) = bracket {
                    let (s, w) = golden_refine(&fr, lo, hi, peak, lb)?;
                    if s > lb {
                        lb = s;
                        peak = w;
                    }
                }
                return Ok(HinfNorm {
                    norm: lb,
                    peak_frequency: peak,
                    upper_bound: gamma.max(lb),
                    iterations: iter,
                });
            }
        }
        Err(LtiError::Convergence {
            what: "H-infinity norm (level-set iteration)",
            iterations: MAX_ITER,
            lower: lb,
            upper: f64::INFINITY,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    /// Two lightly damped modes in series with a feedthrough: the norm with the poles given
    /// is the norm computed from scratch, and against the closed form of the dominant peak
    /// (zeta = 0.002, so the golden-section stop at 1e-8 relative width still gives the
    /// peak to ~1e-10); an incomplete pole list is a typed error.
    #[test]
    fn norm_with_given_poles_matches_and_checks_the_count() {
        let (z1, w1) = (0.002_f64, 3.0_f64);
        let sys = StateSpace::new(
            mat![
                [0.0, 1.0, 0.0, 0.0],
                [-w1 * w1, -2.0 * z1 * w1, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, -400.0, -4.0]
            ],
            mat![[0.0], [w1 * w1], [0.0], [1.0]],
            mat![[1.0, 0.0, 1.0, 0.0]],
            mat![[0.0]],
        )
        .unwrap();
        let poles = sys.poles().unwrap();
        let a = sys.hinf_norm().unwrap();
        let b = sys.hinf_norm_with_poles(&poles, 1e-9).unwrap();
        assert_eq!(a, b);
        // the second mode adds at most |1 / (400 - w^2 + 4 j w)| ~ 1 / 391 at w ~ 3
        let single = 1.0 / (2.0 * z1 * (1.0 - z1 * z1).sqrt());
        assert!(
            (a.norm - single).abs() <= 2e-3 * single,
            "{} vs {single}",
            a.norm
        );
        let sweep = (0..20001)
            .map(|k| w1 * (0.99 + 0.02 * k as f64 / 20000.0))
            .map(|w| sys.sigma_max_at(w).unwrap())
            .fold(0.0, f64::max);
        assert!(a.norm >= sweep * (1.0 - 1e-12) && a.norm <= sweep * (1.0 + 1e-6));
        assert!(matches!(
            sys.hinf_norm_with_poles(&poles[..3], 1e-9),
            Err(LtiError::InvalidArgument { what: "poles", .. })
        ));
    }
}

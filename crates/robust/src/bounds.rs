//! Bounds on the structured singular value of one complex matrix.
//!
//! For `M` (p x m) and a [`BlockStructure`],
//! `mu(M) = 1 / min { sigma_max(Delta) : Delta structured, det(I - M Delta) = 0 }`
//! (0 when no structured Delta makes `I - M Delta` singular; Doyle 1982; Packard & Doyle,
//! "The complex structured singular value", Automatica 29, 1993).
//!
//! # Upper bound
//! With `D = diag(d_i I)` (one positive scalar per block, commuting with Delta) and, for the
//! real scalar blocks, real `g_i` collected in `G` (m x p, `g_i` where block i's row and column
//! meet), Fan, Tits & Doyle ("Robustness in the presence of mixed parametric uncertainty and
//! unmodeled dynamics", IEEE TAC 36, 1991; Young, Newlin & Doyle, "Computing
//! bounds for the mixed mu problem", Int. J. Robust Nonlinear Control 5, 1995) give
//!
//! ```text
//!   mu(M) <= sqrt(max(0, lambda_max(H))),   H = N' N + j (G N - N' G'),   N = D M D^-1
//! ```
//!
//! for every such (D, G) (G written in the scaled coordinates). With G = 0 this is the
//! complex bound `sigma_max(D M D^-1)`, convex in log d (Sezginer & Overton 1990). The bound
//! starts from the better of D = I and Osborne's balancing of the block norms (Osborne 1960;
//! the Frobenius-norm minimiser of D M D^-1), then minimises `lambda_max(H)` over (log d, g),
//! first with G = 0 (the complex bound, whose D the D-K iteration fits), then with G free.
//! `lambda_max` is not smooth where eigenvalues coalesce, which is where its minimum usually
//! is, so the search runs BFGS (with a weak Wolfe line search) on soft maxima
//! `lambda_max + ln(sum exp(t (lambda_i - lambda_max))) / t` of increasing t (a continuation
//! in the smoothing of eigenvalue optimisation, e.g. Nesterov, "Smoothing technique and its
//! applications in semidefinite optimization", Math. Programming 110, 2007). The D-G search
//! runs twice: in `(log d, g)`, then from there in the scalings `(log d, d^2 g)` of the
//! equivalent linear matrix inequality, with sharper stages until the smoothing's bias is
//! below `rel_tol` (minima with a block's d tending to 0 lie at the end of a valley that the
//! first coordinates stretch to infinity; see `Problem::search`). Every (D, G) is a valid
//! bound; the reported one is the best `lambda_max` met at any point the searches
//! evaluated, plus a bound on its rounding error (large where g is), so that it stays a
//! bound where the search drives g to 1e8 and beyond.
//!
//! # Lower bound
//! The power iteration of Packard, Fan & Doyle ("A power method for the structured singular
//! value", CDC 1988) for complex blocks, with the real-block update of Young & Doyle ("A lower
//! bound for the mixed mu problem", IEEE TAC 42, 1997), on the D-scaled matrix (mu and the
//! iteration's perturbation are invariant under D). Its perturbation direction Q is then made
//! exact: `mu(M) >= max |lambda|` over the real eigenvalues of `Q M` when every block is
//! real, `rho(Q M)` when none is, and in the mixed case the complex blocks are scaled to make
//! `I - M Delta` singular with the real part held (the construction of Young & Doyle).
//! The returned Delta satisfies `det(I - M Delta) = 0` to rounding and `sigma_max(Delta) =
//! 1 / lower`.

use faer::{c64, Mat, MatRef, Par};

use crate::blocks::{Block, BlockStructure};
use crate::cla::{self, ZERO};
use crate::optim::{minimise, Stop};
use crate::{MuOptions, RobustError};

/// The scalings of an upper bound: `d` one per block (D = diag(d_i I), the last block's
/// d = 1), `g` one per real block (in block order), in the scaled coordinates of the module
/// docs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scaling {
    pub d: Vec<f64>,
    pub g: Vec<f64>,
}

/// Bounds on mu of one matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct MuBounds {
    /// Upper bound (D-G bound when the structure has real blocks and `real_bound`).
    pub upper: f64,
    /// Lower bound (0 when no destabilising direction was found).
    pub lower: f64,
    /// The complex upper bound `min_D sigma_max(D M D^-1)` reached (>= `upper`).
    pub complex_upper: f64,
    /// D (and G) of `upper`.
    pub scaling: Scaling,
    /// D of `complex_upper` (what D-K iteration fits).
    pub complex_d: Vec<f64>,
    /// A structured Delta (m x p) with `det(I - M Delta) = 0` and `sigma_max(Delta) =
    /// 1 / lower`; None when `lower` is 0.
    pub perturbation: Option<Mat<c64>>,
}

/// A warm start for [`mu_bounds_warm`]: the log-scalings of a neighbouring problem.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Warm {
    pub x_complex: Vec<f64>,
    pub x_mixed: Vec<f64>,
    pub g: Vec<f64>,
    /// The power iteration's structured direction Q (m x p, block norms <= 1).
    pub direction: Option<Mat<c64>>,
}

/// [`mu_bounds_with`] with the default [`MuOptions`].
pub fn mu_bounds(m: MatRef<'_, c64>, structure: &BlockStructure) -> Result<MuBounds, RobustError> {
    mu_bounds_with(m, structure, &MuOptions::default())
}

/// Bounds on the structured singular value of `m` (p x m, p = `structure.nz()`,
/// m = `structure.nw()`); see the module documentation.
pub fn mu_bounds_with(
    m: MatRef<'_, c64>,
    structure: &BlockStructure,
    opts: &MuOptions,
) -> Result<MuBounds, RobustError> {
    opts.validate()?;
    check_matrix(m, structure)?;
    Ok(mu_bounds_warm(m, structure, opts, None, true)?.0)
}

pub(crate) fn check_matrix(m: MatRef<'_, c64>, s: &BlockStructure) -> Result<(), RobustError> {
    if m.nrows() != s.nz() || m.ncols() != s.nw() {
        return Err(RobustError::Dimension {
            what: "matrix for the block structure",
            expected: format!("{}x{}", s.nz(), s.nw()),
            found: format!("{}x{}", m.nrows(), m.ncols()),
        });
    }
    if !cla::all_finite(m) {
        return Err(RobustError::NonFinite { what: "matrix M" });
    }
    Ok(())
}

struct Problem<'a> {
    m: MatRef<'a, c64>,
    s: &'a BlockStructure,
    /// Indices of the real blocks.
    real: Vec<usize>,
    par: Par,
}

impl<'a> Problem<'a> {
    /// The problem of `m` with structure `s`, at the options' parallelism.
    fn new(m: MatRef<'a, c64>, s: &'a BlockStructure, opts: &MuOptions) -> Self {
        Problem {
            m,
            s,
            real: s.real_blocks(),
            par: opts.parallelism.par(m.nrows().max(m.ncols())),
        }
    }
}

impl Problem<'_> {
    fn nb(&self) -> usize {
        self.s.len()
    }

    /// D M D^-1 for log-scalings x (one per block).
    fn scaled(&self, x: &[f64]) -> Mat<c64> {
        let (p, m) = self.m.shape();
        let mut rs = vec![1.0; p];
        let mut cs = vec![1.0; m];
        for b in 0..self.nb() {
            let e = x[b].exp();
            self.s.z_range(b).for_each(|r| rs[r] = e);
            self.s.w_range(b).for_each(|c| cs[c] = 1.0 / e);
        }
        Mat::from_fn(p, m, |i, j| self.m[(i, j)] * (rs[i] * cs[j]))
    }

    /// lambda_max(H) at (x, g) and, with `grad`, its gradient in x (all blocks) and g. With
    /// `smooth = Some(t)` the value is the soft maximum
    /// `lambda_max + ln(sum_i exp(t (lambda_i - lambda_max))) / t` (within `ln(m) / t` of
    /// lambda_max, and smooth where eigenvalues coalesce) and the gradient its gradient.
    /// Last, lambda_max plus the bound on its rounding error of [`Problem::rounding`]: a
    /// certified value of the bound.
    fn eval(
        &self,
        x: &[f64],
        g: &[f64],
        grad: bool,
        smooth: Option<f64>,
    ) -> Option<(f64, Vec<f64>, Vec<f64>, f64)> {
        let n = self.scaled(x);
        let err = self.rounding(&n, g);
        let m = n.ncols();
        let mut h = cla::mul(n.adjoint(), n.as_ref(), self.par);
        for (k, &b) in self.real.iter().enumerate() {
            if g[k] == 0.0 {
                continue;
            }
            let (r, c) = (self.s.z_range(b).start, self.s.w_range(b).start);
            // j (X - X'), X = G N: row c of X is g_k times row r of N.
            for col in 0..m {
                let xv = n[(r, col)] * g[k];
                let jx = c64::new(-xv.im, xv.re);
                h[(c, col)] += jx;
                h[(col, c)] += jx.conj();
            }
        }
        if !grad && smooth.is_none() {
            let (vals, _) = cla::herm_eig(h.as_ref(), false, self.par)?;
            return Some((vals[m - 1], Vec::new(), Vec::new(), vals[m - 1] + err));
        }
        let (vals, vecs) = cla::herm_eig(h.as_ref(), true, self.par)?;
        let vecs = vecs?;
        let lmax = vals[m - 1];
        let (value, weights): (f64, Vec<(usize, f64)>) = match smooth {
            None => (lmax, vec![(m - 1, 1.0)]),
            Some(t) => {
                let e: Vec<f64> = vals.iter().map(|l| (t * (l - lmax)).exp()).collect();
                let sum: f64 = e.iter().sum();
                let w = (0..m)
                    .filter(|&i| e[i] / sum > 1e-12)
                    .map(|i| (i, e[i] / sum))
                    .collect();
                (lmax + sum.ln() / t, w)
            }
        };
        if !grad {
            return Some((value, Vec::new(), Vec::new(), lmax + err));
        }
        let p = n.nrows();
        let mut gx = vec![0.0; self.nb()];
        let mut gg = vec![0.0; self.real.len()];
        for (idx, wt) in weights {
            let vv: Vec<c64> = (0..m).map(|i| vecs[(i, idx)]).collect();
            let u: Vec<c64> = (0..p)
                .map(|i| (0..m).map(|j| n[(i, j)] * vv[j]).sum())
                .collect();
            // s = N v - j G' v; d lambda / d x_b = 2 (Re s_b' u_b - Re (N' s)_b' v_b).
            let mut sv = u.clone();
            for (k, &b) in self.real.iter().enumerate() {
                let (r, c) = (self.s.z_range(b).start, self.s.w_range(b).start);
                let t = vv[c] * g[k];
                sv[r] -= c64::new(-t.im, t.re);
            }
            let ws: Vec<c64> = (0..m)
                .map(|j| (0..p).map(|i| n[(i, j)].conj() * sv[i]).sum())
                .collect();
            for (b, gxb) in gx.iter_mut().enumerate() {
                let zpart: f64 = self.s.z_range(b).map(|r| (sv[r].conj() * u[r]).re).sum();
                let wpart: f64 = self.s.w_range(b).map(|c| (ws[c].conj() * vv[c]).re).sum();
                *gxb += wt * 2.0 * (zpart - wpart);
            }
            // d lambda / d g_k = -2 Im(conj(v_c) u_r).
            for (k, &b) in self.real.iter().enumerate() {
                let (r, c) = (self.s.z_range(b).start, self.s.w_range(b).start);
                gg[k] += wt * -2.0 * (vv[c].conj() * u[r]).im;
            }
        }
        Some((value, gx, gg, lmax + err))
    }

    /// A bound on the rounding error of lambda_max(H) at the scaled `n` and `g`: forming
    /// `H = N'N + j(GN - N'G)` errs by at most about
    /// `m eps (||N||_F^2 + 2 sum_k |g_k| ||N_(r_k,.)||)` in the 2-norm and the Hermitian
    /// eigensolver by `eps ||H||_F` more (Weyl's inequality; a factor 10 for the constants).
    /// It matters where the D-G search drives a block's d towards 0 and its g beyond 1e8:
    /// there the plain lambda_max fell 7.8e-8 (relative) below mu on a rank-one matrix.
    fn rounding(&self, n: &Mat<c64>, g: &[f64]) -> f64 {
        let m = n.ncols() as f64;
        let row_norm = |r: usize| -> f64 {
            (0..n.ncols())
                .map(|j| n[(r, j)].norm_sqr())
                .sum::<f64>()
                .sqrt()
        };
        let fro2: f64 = (0..n.nrows()).map(|r| row_norm(r).powi(2)).sum();
        let gpart: f64 = self
            .real
            .iter()
            .enumerate()
            .map(|(k, &b)| g[k].abs() * row_norm(self.s.z_range(b).start))
            .sum();
        10.0 * f64::EPSILON * (m + 1.0) * (fro2 + 2.0 * gpart)
    }

    /// lambda_max(H) at (x, g) plus the bound on its rounding error: its square root is an
    /// upper bound of mu however large g.
    fn certified(&self, x: &[f64], g: &[f64]) -> Option<f64> {
        self.eval(x, g, false, None).map(|v| v.3)
    }

    /// Minimises lambda_max(H) over the free variables `y` (log d of all blocks but the last,
    /// then g when `with_g`) by BFGS on soft maxima of increasing sharpness (t = k over the
    /// current lambda_max for k in `sharpness`), each warm-started from the last; with
    /// `to_tolerance`, further stages of 8 times the sharpness follow until the soft maximum's
    /// bias `ln(m) / k` (relative) is below `stop.rel_tol` or a stage no longer lowers the
    /// true lambda_max (the minimiser of a soft maximum lies off the nonsmooth minimum by
    /// about that bias). Returns the point with the smallest true lambda_max met at the ends
    /// of the stages.
    ///
    /// With `unscaled` (and `with_g`) the search runs in `(log d, g^)`, `g^_k = d_b^2 g_k` (b
    /// the real block of g_k), the scalings of the linear matrix inequality
    /// `M'D^2 M + j(G^ M - M'G^) <= beta^2 D^2` equivalent to the bound (Fan, Tits & Doyle
    /// 1991), with the d of the block largest at the start held (the bound is invariant
    /// under a common scaling of D). Its minimum often has a block's `d -> 0` relative to
    /// the others with `g^` finite, where the scaled `g` grows like `d^-2`: in `(log d, g)`
    /// a valley to infinity that BFGS descends ever more slowly (seen: 3.9e-4 above mu on a
    /// rank-one matrix of order 6, where the D-G bound is exact), while in `(log d, g^)`
    /// lambda_max approaches its infimum like `d^2`, about linearly in log d.
    fn search(
        &self,
        y0: Vec<f64>,
        with_g: bool,
        stop: &Stop,
        sharpness: &[f64],
        to_tolerance: bool,
        unscaled: bool,
    ) -> Option<(Vec<f64>, f64)> {
        let nb = self.nb();
        let nr = self.real.len();
        let hat = with_g && unscaled;
        // the start in full coordinates: x of every block (the last 0), scaled g
        let mut x0 = y0[..nb - 1].to_vec();
        x0.push(0.0);
        let g0: Vec<f64> = if with_g {
            y0[nb - 1..].to_vec()
        } else {
            vec![0.0; nr]
        };
        // the block whose d is held
        let pin = if hat {
            (0..nb).max_by(|&i, &j| x0[i].total_cmp(&x0[j])).unwrap()
        } else {
            nb - 1
        };
        let shift = x0[pin];
        let xs: Vec<f64> = x0.iter().map(|v| v - shift).collect();
        // d_b^2 of the block of each g (1 in the scaled coordinates)
        let d2 = |x: &[f64]| -> Vec<f64> {
            self.real
                .iter()
                .map(|&b| if hat { (2.0 * x[b]).exp() } else { 1.0 })
                .collect()
        };
        // u = (x of the blocks but pin, g or g^) <-> full (x, g)
        let full = |u: &[f64]| -> (Vec<f64>, Vec<f64>) {
            let mut x = u[..nb - 1].to_vec();
            x.insert(pin, 0.0);
            let g = if with_g {
                let dd = d2(&x);
                (0..nr).map(|k| u[nb - 1 + k] / dd[k]).collect()
            } else {
                vec![0.0; nr]
            };
            (x, g)
        };
        let mut u0: Vec<f64> = (0..nb).filter(|&i| i != pin).map(|i| xs[i]).collect();
        if with_g {
            let dd = d2(&xs);
            u0.extend((0..nr).map(|k| g0[k] * dd[k]));
        }
        // back to y: the last block's x 0 (g is invariant under a common scaling of D)
        let to_y = |u: &[f64]| -> Vec<f64> {
            let (x, g) = full(u);
            let last = x[nb - 1];
            let mut y: Vec<f64> = x[..nb - 1].iter().map(|v| v - last).collect();
            if with_g {
                y.extend(g);
            }
            y
        };
        let truth = |u: &[f64]| -> Option<f64> {
            let (x, g) = full(u);
            self.certified(&x, &g)
        };
        let mut best_u = u0.clone();
        let mut best = truth(&u0)?;
        if u0.is_empty() || best <= stop.below {
            return Some((to_y(&best_u), best));
        }
        let mut u = u0;
        let bias = (self.m.ncols().max(2) as f64).ln();
        let last = sharpness.last().copied().unwrap_or(1.0);
        // the listed stages, then (to_tolerance) sharper ones, at most 16 more
        let extra = (1..=16).map(|i| last * 8f64.powi(i));
        let stages = sharpness
            .iter()
            .copied()
            .chain(extra.take_while(|_| to_tolerance));
        for k in stages {
            if k > last && bias / (k / 8.0) <= stop.rel_tol {
                break;
            }
            let scale = best.abs().max(1e-300);
            let t = k / scale;
            // every point the search evaluates is a candidate: the best certified value
            // along the way, not only at the stage's end (towards d -> 0 the rounding bound
            // grows while lambda_max still falls)
            let mut seen: Option<(Vec<f64>, f64)> = None;
            let res = minimise(u.clone(), stop, |uu| {
                let (x, g) = full(uu);
                self.eval(&x, &g, true, Some(t)).map(|(f, gx, gg, cert)| {
                    if seen.as_ref().is_none_or(|s| cert < s.1) {
                        seen = Some((uu.to_vec(), cert));
                    }
                    let mut gxa = gx;
                    if hat {
                        // chain rule through g_k = g^_k exp(-2 x_b)
                        for (k, &b) in self.real.iter().enumerate() {
                            gxa[b] -= 2.0 * gg[k] * g[k];
                        }
                    }
                    let mut grad: Vec<f64> =
                        (0..nb).filter(|&i| i != pin).map(|i| gxa[i]).collect();
                    if with_g {
                        let dd = d2(&x);
                        grad.extend((0..nr).map(|k| gg[k] / dd[k]));
                    }
                    (f, grad)
                })
            })?;
            u = res.0;
            let before = best;
            if let Some((su, f)) = seen {
                if f < best {
                    best = f;
                    best_u = su;
                }
            }
            if best <= stop.below || (k > last && best >= before) {
                break;
            }
        }
        Some((to_y(&best_u), best))
    }

    /// Osborne balancing of the block norms: log-scalings, the last one 0.
    fn osborne(&self) -> Vec<f64> {
        let nb = self.nb();
        let a = Mat::from_fn(nb, nb, |i, j| {
            let (zr, wr) = (self.s.z_range(i), self.s.w_range(j));
            let mut s = 0.0;
            for r in zr.clone() {
                for c in wr.clone() {
                    s += self.m[(r, c)].norm_sqr();
                }
            }
            s
        });
        let mut d2 = vec![1.0f64; nb];
        for _ in 0..20 {
            let mut change = 0.0f64;
            for i in 0..nb {
                let row: f64 = (0..nb).filter(|&j| j != i).map(|j| a[(i, j)] / d2[j]).sum();
                let col: f64 = (0..nb).filter(|&j| j != i).map(|j| a[(j, i)] * d2[j]).sum();
                if row > 0.0 && col > 0.0 {
                    let new = (col / row).sqrt().clamp(1e-16, 1e16);
                    change = change.max((new / d2[i]).ln().abs());
                    d2[i] = new;
                }
            }
            if change < 1e-3 {
                break;
            }
        }
        let last = d2[nb - 1].ln();
        d2.iter().map(|v| 0.5 * (v.ln() - last)).collect()
    }
}

/// Soft-maximum sharpness of the precise searches, and of the quick complex one.
const PRECISE: [f64; 4] = [8.0, 64.0, 512.0, 4096.0];
const QUICK: [f64; 2] = [8.0, 64.0];

/// Bounds with an optional warm start; also returns the warm start for a neighbour. With
/// `precise` the complex search runs to the sharpest soft maximum and the D-G search follows;
/// without, the complex search stops two stages early, after at most 60 iterations a stage
/// or when five iterations gain less than 1e-4 (a valid, slightly looser bound), and `upper`
/// is that complex bound.
pub(crate) fn mu_bounds_warm(
    m: MatRef<'_, c64>,
    s: &BlockStructure,
    opts: &MuOptions,
    warm: Option<&Warm>,
    precise: bool,
) -> Result<(MuBounds, Warm), RobustError> {
    let pr = Problem::new(m, s, opts);
    let nb = s.len();
    let nr = pr.real.len();
    let fail = |what: &'static str| RobustError::Numerical {
        what,
        detail: "eigenvalue decomposition failed".into(),
    };
    let zeros_g = vec![0.0; nr];
    let value = |x: &[f64], g: &[f64]| pr.certified(x, g);

    // Complex bound: Osborne start (or the warm start when better), BFGS over log d.
    // Start from the best of D = I, Osborne's D and the warm start.
    let mut x0 = vec![0.0; nb];
    let mut f0 = value(&x0, &zeros_g).ok_or_else(|| fail("mu upper bound"))?;
    let candidates = [Some(pr.osborne()), warm.map(|w| w.x_complex.clone())];
    for x in candidates.into_iter().flatten().filter(|x| x.len() == nb) {
        if let Some(f) = value(&x, &zeros_g).filter(|&f| f < f0) {
            (x0, f0) = (x, f);
        }
    }
    let stop = Stop {
        max_iter: opts.max_iter,
        rel_tol: opts.rel_tol,
        below: f64::NEG_INFINITY,
    };
    // The last block's d stays 1. The quick search also stops sooner: it only has to be good
    // enough to rank the points.
    let free = nb - 1;
    let (sharpness, stop_c): (&[f64], Stop) = if precise {
        (&PRECISE, stop)
    } else {
        (
            &QUICK,
            Stop {
                max_iter: opts.max_iter.min(60),
                rel_tol: opts.rel_tol.max(1e-4),
                below: f64::NEG_INFINITY,
            },
        )
    };
    let (yc, _) = pr
        .search(
            x0[..free].to_vec(),
            false,
            &stop_c,
            sharpness,
            precise,
            false,
        )
        .ok_or_else(|| fail("mu upper bound"))?;
    let mut xc = yc;
    xc.push(0.0);
    let fc = value(&xc, &zeros_g).ok_or_else(|| fail("mu upper bound"))?;
    let complex_upper = fc.max(0.0).sqrt();

    // Lower bound by power iteration on the D-scaled matrix.
    let nmat = pr.scaled(&xc);
    let (lower, perturbation, direction) =
        lower_bound(m, nmat.as_ref(), s, opts.power_iter, pr.par);

    // Mixed bound: BFGS over (log d, g) from the complex optimum (or the warm start).
    let (mut xm, mut gm, mut fm) = (xc.clone(), zeros_g.clone(), fc);
    if precise && nr > 0 && opts.real_bound && fc > 0.0 {
        let (mut xs, mut gs) = (xc.clone(), zeros_g.clone());
        if let Some(w) = warm.filter(|w| w.x_mixed.len() == nb && w.g.len() == nr) {
            if value(&w.x_mixed, &w.g).is_some_and(|f| f < fc) {
                xs = w.x_mixed.clone();
                gs = w.g.clone();
            }
        }
        let mut y0 = xs[..free].to_vec();
        y0.extend_from_slice(&gs);
        let below = if lower > 0.0 {
            (lower * lower) * (1.0 + opts.rel_tol)
        } else {
            0.0
        };
        let stop_m = Stop { below, ..stop };
        let (ym, _) = pr
            .search(y0, true, &stop_m, &PRECISE, false, false)
            .ok_or_else(|| fail("mu upper bound (D-G)"))?;
        let (ym, f) = pr
            .search(ym, true, &stop_m, &PRECISE, true, true)
            .ok_or_else(|| fail("mu upper bound (D-G)"))?;
        if f < fm {
            let mut x = ym[..free].to_vec();
            x.push(0.0);
            (xm, gm, fm) = (x, ym[free..].to_vec(), f);
        }
    }
    let upper = fm.max(0.0).sqrt();
    // The lower bound is exact; an upper bound below it is rounding in a converged search.
    let upper = upper.max(lower);
    let bounds = MuBounds {
        upper,
        lower,
        complex_upper: complex_upper.max(upper),
        scaling: Scaling {
            d: xm.iter().map(|v| v.exp()).collect(),
            g: gm.clone(),
        },
        complex_d: xc.iter().map(|v| v.exp()).collect(),
        perturbation,
    };
    let warm = Warm {
        x_complex: xc,
        x_mixed: xm,
        g: gm,
        direction,
    };
    Ok((bounds, warm))
}

/// The stage of [`upper_below`] that settled a frequency.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stage {
    /// `sigma_max(D M D^-1)` at Osborne's D (or the warm start's D, G).
    Osborne,
    /// The quick complex search.
    Quick,
    /// The precise complex search and the D-G search.
    Precise,
}

/// The answer of [`upper_below`] at one matrix.
#[derive(Debug, Clone)]
pub(crate) enum Threshold {
    /// A valid upper bound below the threshold (not the tightest: the search stopped there).
    Below { bound: f64, stage: Stage },
    /// No bound below the threshold was found: the precise upper bound, the exact lower
    /// bound and its structured perturbation.
    NotBelow {
        upper: f64,
        lower: f64,
        perturbation: Option<Mat<c64>>,
    },
}

/// Whether `mu(m) < threshold`, the cheapest bound first: `sigma_max(D M D^-1)` at Osborne's
/// D and at the warm start's scalings, then the quick complex search, then the precise
/// complex and D-G searches of [`mu_bounds_warm`], each stopped as soon as its bound is below
/// the threshold (every (D, G) it visits is a valid bound, so stopping early is sound). Only
/// when none is below does it compute the lower bound.
pub(crate) fn upper_below(
    m: MatRef<'_, c64>,
    s: &BlockStructure,
    opts: &MuOptions,
    warm: Option<&Warm>,
    threshold: f64,
) -> Result<(Threshold, Warm), RobustError> {
    let pr = Problem::new(m, s, opts);
    let nb = s.len();
    let nr = pr.real.len();
    let fail = || RobustError::Numerical {
        what: "mu upper bound",
        detail: "eigenvalue decomposition failed".into(),
    };
    let t2 = threshold * threshold;
    let zeros_g = vec![0.0; nr];
    let value = |x: &[f64], g: &[f64]| pr.certified(x, g);
    let below = |f: f64| f < t2;
    // Osborne's D, the warm complex D and the warm D-G scalings.
    let mut x0 = pr.osborne();
    let mut f0 = value(&x0, &zeros_g).ok_or_else(fail)?;
    if let Some(w) = warm {
        if w.x_complex.len() == nb {
            if let Some(f) = value(&w.x_complex, &zeros_g).filter(|&f| f < f0) {
                (x0, f0) = (w.x_complex.clone(), f);
            }
        }
    }
    let mut warm_out = Warm {
        x_complex: x0.clone(),
        x_mixed: x0.clone(),
        g: zeros_g.clone(),
        direction: None,
    };
    if below(f0) {
        let bound = f0.max(0.0).sqrt();
        return Ok((
            Threshold::Below {
                bound,
                stage: Stage::Osborne,
            },
            warm_out,
        ));
    }
    if let Some(w) = warm.filter(|w| w.x_mixed.len() == nb && w.g.len() == nr && nr > 0) {
        if let Some(f) = value(&w.x_mixed, &w.g).filter(|&f| below(f)) {
            warm_out.x_mixed = w.x_mixed.clone();
            warm_out.g = w.g.clone();
            let bound = f.max(0.0).sqrt();
            return Ok((
                Threshold::Below {
                    bound,
                    stage: Stage::Osborne,
                },
                warm_out,
            ));
        }
    }
    // The quick complex search, stopped below the threshold.
    let free = nb - 1;
    let quick = Stop {
        max_iter: opts.max_iter.min(60),
        rel_tol: opts.rel_tol.max(1e-4),
        below: t2 * (1.0 - 1e-12),
    };
    let (yq, fq) = pr
        .search(x0[..free].to_vec(), false, &quick, &QUICK, false, false)
        .ok_or_else(fail)?;
    let mut xq = yq;
    xq.push(0.0);
    warm_out.x_complex = xq.clone();
    warm_out.x_mixed = xq;
    if below(fq) {
        let bound = fq.max(0.0).sqrt();
        return Ok((
            Threshold::Below {
                bound,
                stage: Stage::Quick,
            },
            warm_out,
        ));
    }
    // The precise complex search, then the D-G search for real blocks, each stopped below
    // the threshold.
    let precise = Stop {
        max_iter: opts.max_iter,
        rel_tol: opts.rel_tol,
        below: t2 * (1.0 - 1e-12),
    };
    let start = warm_out.x_complex[..free].to_vec();
    let (yc, fc) = pr
        .search(start, false, &precise, &PRECISE, true, false)
        .ok_or_else(fail)?;
    let mut xc = yc;
    xc.push(0.0);
    let (fc, xc) = if fc < fq {
        (fc, xc)
    } else {
        (fq, warm_out.x_complex.clone())
    };
    warm_out.x_complex = xc.clone();
    warm_out.x_mixed = xc.clone();
    if below(fc) {
        let bound = fc.max(0.0).sqrt();
        return Ok((
            Threshold::Below {
                bound,
                stage: Stage::Precise,
            },
            warm_out,
        ));
    }
    let mut upper2 = fc;
    if nr > 0 && opts.real_bound && fc > 0.0 {
        let (mut xs, mut gs) = (xc.clone(), zeros_g.clone());
        if let Some(w) = warm.filter(|w| w.x_mixed.len() == nb && w.g.len() == nr) {
            if value(&w.x_mixed, &w.g).is_some_and(|f| f < fc) {
                xs = w.x_mixed.clone();
                gs = w.g.clone();
            }
        }
        let mut y0 = xs[..free].to_vec();
        y0.extend_from_slice(&gs);
        // as in mu_bounds_warm: (log d, g), then the LMI's scalings (log d, d^2 g)
        let (ym, f1) = pr
            .search(y0, true, &precise, &PRECISE, false, false)
            .ok_or_else(fail)?;
        let (ym, fm) = if below(f1) {
            (ym, f1)
        } else {
            pr.search(ym, true, &precise, &PRECISE, true, true)
                .ok_or_else(fail)?
        };
        if fm < upper2 {
            upper2 = fm;
            let mut x = ym[..free].to_vec();
            x.push(0.0);
            warm_out.x_mixed = x;
            warm_out.g = ym[free..].to_vec();
        }
        if below(upper2) {
            let bound = upper2.max(0.0).sqrt();
            return Ok((
                Threshold::Below {
                    bound,
                    stage: Stage::Precise,
                },
                warm_out,
            ));
        }
    }
    // No bound below: the exact lower bound on the complex optimum's scaled matrix.
    let nmat = pr.scaled(&xc);
    let (lower, perturbation, direction) =
        lower_bound(m, nmat.as_ref(), s, opts.power_iter, pr.par);
    warm_out.direction = direction;
    let upper = upper2.max(0.0).sqrt().max(lower);
    Ok((
        Threshold::NotBelow {
            upper,
            lower,
            perturbation,
        },
        warm_out,
    ))
}

/// A deterministic small complex perturbation (to leave invariant directions).
fn wiggle(i: usize) -> c64 {
    let t = i as f64;
    c64::new((1.3 * t + 0.7).sin(), (2.1 * t + 0.3).cos()) * 0.01
}

fn unit(v: &mut [c64]) -> f64 {
    let nv = cla::norm2(v);
    if nv > 0.0 {
        v.iter_mut().for_each(|z| *z /= nv);
    }
    nv
}

const TINY: f64 = 1e-300;

/// Young & Doyle's real-scalar update: the magnitude ratio |b| / |a| with the other half-step's
/// sign, plus a step along Re(w' a), clipped to [-1, 1].
fn real_update(other: f64, b: c64, a: c64, w: c64, step: f64) -> f64 {
    let q = other.signum() * b.norm() / a.norm().max(TINY) + step * (w.conj() * a).re;
    q / q.abs().max(1.0)
}

/// `z / |z|` (0 for a vanishing z).
fn unit_phase(z: c64) -> c64 {
    let n = z.norm();
    if n > TINY {
        z / n
    } else {
        ZERO
    }
}

/// `|x| / |y|` (0 for a vanishing y).
fn norm_ratio(x: &[c64], y: &[c64]) -> f64 {
    let ny = cla::norm2(y);
    if ny > TINY {
        cla::norm2(x) / ny
    } else {
        0.0
    }
}

/// The power iteration on `n` (the scaled matrix); returns the structured direction Q
/// (m x p, each block of norm <= 1) and the iteration's estimate of mu.
fn power_iteration(
    n: MatRef<'_, c64>,
    s: &BlockStructure,
    b0: &[c64],
    w0: &[c64],
    iters: usize,
) -> (Mat<c64>, f64) {
    let (p, m) = n.shape();
    let nb = s.len();
    let step = (p.max(m) as f64) / 4.0;
    let mut b = b0.to_vec();
    let mut w = w0.to_vec();
    let mut a = vec![ZERO; p];
    let mut z = vec![ZERO; p];
    let mut qb = vec![1.0f64; nb];
    let mut qz = vec![1.0f64; nb];
    let mut beta = 0.0f64;
    // y = N x and y = N' x without allocation (N is small and dense).
    let matvec = |x: &[c64], y: &mut [c64]| {
        y.iter_mut().for_each(|v| *v = ZERO);
        for (j, &xj) in x.iter().enumerate() {
            if xj != ZERO {
                for (i, yi) in y.iter_mut().enumerate() {
                    *yi += n[(i, j)] * xj;
                }
            }
        }
    };
    let matvec_adj = |x: &[c64], y: &mut [c64]| {
        for (j, yj) in y.iter_mut().enumerate() {
            *yj = (0..x.len()).map(|i| n[(i, j)].conj() * x[i]).sum();
        }
    };
    let mut wn = vec![ZERO; m];
    let mut bn = vec![ZERO; m];
    for it in 0..iters {
        matvec(&b, &mut a);
        let beta1 = unit(&mut a);
        if !(beta1 > 1e-300) {
            break;
        }
        if it == 0 {
            for (k, blk) in s.blocks().iter().enumerate() {
                if blk.is_real() {
                    let (r, c) = (s.z_range(k).start, s.w_range(k).start);
                    let v = (b[c].conj() * a[r]).re;
                    qb[k] = if v < 0.0 { -1.0 } else { 1.0 };
                }
            }
        }
        for (k, blk) in s.blocks().iter().enumerate() {
            let (zr, wr) = (s.z_range(k), s.w_range(k));
            match blk {
                Block::Real => {
                    let (r, c) = (zr.start, wr.start);
                    qz[k] = real_update(qb[k], b[c], a[r], w[c], step);
                    z[r] = w[c] * qz[k];
                }
                Block::Complex => {
                    let (r, c) = (zr.start, wr.start);
                    z[r] = w[c] * unit_phase(w[c].conj() * a[r]);
                }
                Block::Full { .. } => {
                    let f = norm_ratio(&w[wr.clone()], &a[zr.clone()]);
                    for r in zr {
                        z[r] = a[r] * f;
                    }
                }
            }
        }
        matvec_adj(&z, &mut wn);
        let beta2 = unit(&mut wn);
        if !(beta2 > 1e-300) {
            break;
        }
        std::mem::swap(&mut w, &mut wn);
        bn.iter_mut().for_each(|v| *v = ZERO);
        for (k, blk) in s.blocks().iter().enumerate() {
            let (zr, wr) = (s.z_range(k), s.w_range(k));
            match blk {
                Block::Real => {
                    let (r, c) = (zr.start, wr.start);
                    qb[k] = real_update(qz[k], b[c], a[r], w[c], step);
                    bn[c] = a[r] * qb[k];
                }
                Block::Complex => {
                    let (r, c) = (zr.start, wr.start);
                    bn[c] = a[r] * unit_phase(a[r].conj() * w[c]);
                }
                Block::Full { .. } => {
                    let f = norm_ratio(&a[zr.clone()], &w[wr.clone()]);
                    for c in wr {
                        bn[c] = w[c] * f;
                    }
                }
            }
        }
        let new_beta = beta1.max(beta2);
        let change = bn
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).norm_sqr())
            .fold(0.0f64, f64::max);
        std::mem::swap(&mut b, &mut bn);
        let done = (new_beta - beta).abs() <= 1e-12 * new_beta && change <= 1e-20;
        beta = new_beta;
        if done {
            break;
        }
    }
    // Q: real blocks q_b, complex blocks the unit dyads b_k a_k' / (|b_k| |a_k|).
    let mut q = Mat::<c64>::zeros(m, p);
    for (k, blk) in s.blocks().iter().enumerate() {
        let (zr, wr) = (s.z_range(k), s.w_range(k));
        if blk.is_real() {
            q[(wr.start, zr.start)] = c64::new(qb[k], 0.0);
            continue;
        }
        let na = cla::norm2(&a[zr.clone()]);
        let nbk = cla::norm2(&b[wr.clone()]);
        if na > TINY && nbk > TINY {
            for c in wr.clone() {
                for r in zr.clone() {
                    q[(c, r)] = b[c] * a[r].conj() / (na * nbk);
                }
            }
        }
    }
    (q, beta)
}

/// Largest `|lambda|` over the eigenvalues of `qm` that are real (to 1e-9 relative).
fn largest_real_eigenvalue(qm: MatRef<'_, c64>, par: Par) -> Option<f64> {
    let ev = cla::eigvals(qm, par)?;
    ev.iter()
        .filter(|l| l.norm() > 0.0 && l.im.abs() <= 1e-9 * l.norm())
        .map(|l| l.re)
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
}

/// The exact lower bound of a direction Q (see the module docs): (lower, Delta).
fn lower_from_direction(
    m: MatRef<'_, c64>,
    s: &BlockStructure,
    q: &Mat<c64>,
    beta: f64,
    par: Par,
) -> (f64, Option<Mat<c64>>) {
    let real = s.real_blocks();
    let nr = real.len();
    if nr == 0 || nr == s.len() {
        let qm = cla::mul(q.as_ref(), m, par);
        let lam = if nr == 0 {
            cla::eigvals(qm.as_ref(), par)
                .and_then(|ev| ev.into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm())))
        } else {
            largest_real_eigenvalue(qm.as_ref(), par).map(|l| c64::new(l, 0.0))
        };
        return match lam {
            Some(l) if l.norm() > 0.0 => {
                let delta = Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] / l);
                let size = sigma_of_structured(&delta, s);
                if size > 0.0 {
                    (1.0 / size, Some(delta))
                } else {
                    (0.0, None)
                }
            }
            _ => (0.0, None),
        };
    }
    if !(beta > 0.0) {
        return (0.0, None);
    }
    // Mixed: hold the real part at Q_r / beta, close it, scale the complex blocks.
    let rz: Vec<usize> = real.iter().map(|&b| s.z_range(b).start).collect();
    let rw: Vec<usize> = real.iter().map(|&b| s.w_range(b).start).collect();
    let cz: Vec<usize> = (0..s.nz()).filter(|r| !rz.contains(r)).collect();
    let cw: Vec<usize> = (0..s.nw()).filter(|c| !rw.contains(c)).collect();
    let sub = |rows: &[usize], cols: &[usize]| {
        Mat::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])])
    };
    let dr = Mat::from_fn(nr, nr, |i, j| {
        if i == j {
            q[(rw[i], rz[i])] / beta
        } else {
            ZERO
        }
    });
    let (mrr, mrc, mcr, mcc) = (sub(&rz, &rw), sub(&rz, &cw), sub(&cz, &rw), sub(&cz, &cw));
    let lhs = Mat::from_fn(nr, nr, |i, j| {
        let id = if i == j { c64::new(1.0, 0.0) } else { ZERO };
        id - (0..nr).map(|k| mrr[(i, k)] * dr[(k, j)]).sum::<c64>()
    });
    let Some(x) = cla::solve(lhs.as_ref(), mrc.as_ref(), par) else {
        return (0.0, None);
    };
    // Mloop = Mcc + Mcr Dr (I - Mrr Dr)^-1 Mrc
    let mloop = &mcc
        + &cla::mul(
            cla::mul(mcr.as_ref(), dr.as_ref(), par).as_ref(),
            x.as_ref(),
            par,
        );
    let qc = Mat::from_fn(cw.len(), cz.len(), |i, j| q[(cw[i], cz[j])]);
    let mq = cla::mul(mloop.as_ref(), qc.as_ref(), par);
    let Some(lam) = cla::eigvals(mq.as_ref(), par)
        .and_then(|ev| ev.into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm())))
    else {
        return (0.0, None);
    };
    if !(lam.norm() > 0.0) {
        return (0.0, None);
    }
    let mut delta = Mat::<c64>::zeros(s.nw(), s.nz());
    for i in 0..nr {
        delta[(rw[i], rz[i])] = dr[(i, i)];
    }
    for (i, &c) in cw.iter().enumerate() {
        for (j, &r) in cz.iter().enumerate() {
            delta[(c, r)] = qc[(i, j)] / lam;
        }
    }
    let size = sigma_of_structured(&delta, s);
    if size > 0.0 {
        (1.0 / size, Some(delta))
    } else {
        (0.0, None)
    }
}

/// sigma_max of a structured Delta: the largest block norm.
fn sigma_of_structured(delta: &Mat<c64>, s: &BlockStructure) -> f64 {
    (0..s.len())
        .map(|k| {
            let (zr, wr) = (s.z_range(k), s.w_range(k));
            let blk = Mat::from_fn(wr.len(), zr.len(), |i, j| {
                delta[(wr.start + i, zr.start + j)]
            });
            cla::sigma_max(blk.as_ref(), Par::Seq).unwrap_or(f64::INFINITY)
        })
        .fold(0.0, f64::max)
}

/// The best exact lower bound over a few power-iteration starts (and, in a mixed structure,
/// the complex blocks alone), with the first start's direction Q.
fn lower_bound(
    m: MatRef<'_, c64>,
    scaled: MatRef<'_, c64>,
    s: &BlockStructure,
    iters: usize,
    par: Par,
) -> (f64, Option<Mat<c64>>, Option<Mat<c64>>) {
    let Some((_, _, v)) = cla::svd_thin(scaled, par) else {
        return (0.0, None, None);
    };
    let mw = scaled.ncols();
    let col = |k: usize| -> Vec<c64> {
        let k = k.min(v.ncols().saturating_sub(1));
        let mut x: Vec<c64> = (0..mw).map(|i| v[(i, k)] + wiggle(i + 7 * k)).collect();
        unit(&mut x);
        x
    };
    let starts = [(col(0), col(0)), (col(0), col(1))];
    let mut best: (f64, Option<Mat<c64>>) = (0.0, None);
    let mut first = None;
    for (b0, w0) in &starts {
        let (q, beta) = power_iteration(scaled, s, b0, w0, iters);
        let cand = lower_from_direction(m, s, &q, beta, par);
        if cand.0 > best.0 {
            best = cand;
        }
        first.get_or_insert(q);
    }
    // Mixed structure: the complex blocks alone (real blocks at zero) also bound mu.
    let real = s.real_blocks();
    if !real.is_empty() && real.len() < s.len() {
        let keep: Vec<usize> = (0..s.len()).filter(|k| !real.contains(k)).collect();
        let blocks: Vec<Block> = keep.iter().map(|&k| s.blocks()[k]).collect();
        if let Ok(cs) = BlockStructure::new(blocks) {
            let rows: Vec<usize> = keep.iter().flat_map(|&k| s.z_range(k)).collect();
            let cols: Vec<usize> = keep.iter().flat_map(|&k| s.w_range(k)).collect();
            let mc = Mat::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])]);
            let (lc, dc, _) = lower_bound(mc.as_ref(), mc.as_ref(), &cs, iters, par);
            if lc > best.0 {
                if let Some(dc) = dc {
                    let mut delta = Mat::<c64>::zeros(s.nw(), s.nz());
                    for (i, &c) in cols.iter().enumerate() {
                        for (j, &r) in rows.iter().enumerate() {
                            delta[(c, r)] = dc[(i, j)];
                        }
                    }
                    best = (lc, Some(delta));
                }
            }
        }
    }
    (best.0, best.1, first)
}

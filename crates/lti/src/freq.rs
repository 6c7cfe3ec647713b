//! Frequency response `G(jw) = C (jw I - A)^-1 B + D`.
//!
//! Every evaluation goes through [`FrequencyResponse`], Laub's method (A. J. Laub, "Efficient
//! multivariable frequency response computations", IEEE Trans. Automat. Control 26(2), 1981,
//! 407-408; SLICOT TB05AD): the system is balanced by a diagonal similarity (SLICOT TB01ID)
//! and A reduced once to Hessenberg form `A = Z H Z'` by orthogonal similarity, and at each point `s` the Hessenberg system `(s I - H) X = Z' B` is solved by
//! Gaussian elimination with partial pivoting between adjacent rows (O(n^2), the right-hand
//! sides updated alongside) and one triangular solve (faer's blocked kernel), O(n^2 m)
//! instead of the O(n^3) of a dense factorisation. Both steps are backward stable (the Hessenberg growth
//! factor is at most n).
//!
//! Normwise backward stable is not enough where A's time scales are far apart: the orthogonal
//! reduction perturbs A by `eps ||A||` spread over all its entries, so on a closed loop with
//! controller poles at 1e8-1e10 rad/s and building modes near 1 rad/s the slow part of A moved
//! by 1e-8-1e-6 of itself and the response came out 9.1e-7-1.6e-4 off. So each solve gets
//! one step of iterative refinement with the residual `B - (s I - A) X` computed from the balanced A itself (Higham,
//! Accuracy and Stability of Numerical Algorithms, 2nd ed., sec. 12.2: one step in working
//! precision makes the solution componentwise backward stable, as Gaussian elimination on
//! `s I - A` would be, at four more O(n^2 m) products a point; a test loop with poles at
//! 1e8-1e10 rad/s: 1.0e-7 -> 4.8e-14 against nalgebra's LU). A cheaper rule that refines
//! only such loops was tried (balanced A's row norms spanning 1e6) and missed that test loop,
//! whose balanced rows span 1e5.
//!
//! Backward stable still means off by `cond eps`, 6e-7 on an ill-conditioned 12-state loop;
//! [`FrequencyResponse::eval_s_accurate`] refines with residuals in twice the working precision
//! for a value that must be attained to working precision (`freq::accurate`).

mod accurate;

use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_upper_triangular_in_place;
use faer::{c64, Accum, Mat, Par};
use plumb_dense::{mul, singular_values, Parallelism};
use plumb_riccati::schur::hessenberg_form;

use crate::balance::balance_system;
use crate::{LtiError, StateSpace};

/// A frequency argument must be finite.
pub(crate) fn check_frequency(w: f64) -> Result<(), LtiError> {
    if !w.is_finite() {
        return Err(LtiError::InvalidArgument {
            what: "frequency w",
            value: w,
            expected: "a finite frequency in rad/s",
        });
    }
    Ok(())
}

/// A system prepared for evaluating its transfer matrix at many points: the Hessenberg form
/// of its state matrix and the input and output matrices in that basis (module docs).
/// Building it costs about one dense factorisation; each point after that O(n^2 m).
///
/// ```
/// use faer::{c64, mat};
/// use plumb_lti::StateSpace;
///
/// // 1 / (s + 2)
/// let sys = StateSpace::new(mat![[-2.0]], mat![[1.0]], mat![[1.0]], mat![[0.0]])?;
/// let fr = sys.frequency_response()?;
/// let g = fr.at(2.0)?; // 1 / (2 + 2j)
/// assert!((g[(0, 0)] - c64::new(0.25, -0.25)).norm() < 1e-15);
/// # Ok::<(), plumb_lti::LtiError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    /// `Z' A Z`, upper Hessenberg.
    h: Mat<f64>,
    /// `Z' B`.
    b: Mat<f64>,
    /// `C Z`, complex for the products with the solutions.
    c: Mat<c64>,
    d: Mat<f64>,
    /// Parallelism of the triangular solves and products (plumb's rule for the order).
    par: Par,
    /// The balanced system in its own basis, for the refinement step (module docs); `None`
    /// for a system without states.
    refine: Option<Refinement>,
}

/// The balanced system's `A`, `B`, `C` and the Hessenberg basis `Z`, complex for the
/// residual's products.
#[derive(Debug, Clone)]
struct Refinement {
    a: Mat<c64>,
    b: Mat<c64>,
    c: Mat<c64>,
    z: Mat<c64>,
}

/// `s I - H` after Gaussian elimination with adjacent-row pivoting: the upper triangle, the
/// swaps and the multipliers, to solve for more right-hand sides.
struct HessenbergLu {
    u: Mat<c64>,
    swapped: Vec<bool>,
    l: Vec<c64>,
}

impl HessenbergLu {
    /// `x <- (s I - H)^-1 x`.
    fn solve_in_place(&self, mut x: faer::MatMut<'_, c64>, par: Par) {
        let m = x.ncols();
        for (k, (&sw, &l)) in self.swapped.iter().zip(&self.l).enumerate() {
            if sw {
                swap_rows(x.as_mut(), k, 0..m);
            }
            for j in 0..m {
                let xkj = x[(k, j)];
                x[(k + 1, j)] -= l * xkj;
            }
        }
        solve_upper_triangular_in_place(self.u.as_ref(), x, par);
    }
}

fn complex(m: faer::MatRef<'_, f64>) -> Mat<c64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| c64::new(m[(i, j)], 0.0))
}

impl FrequencyResponse {
    /// The Hessenberg form of `sys` (errors when its matrices are not finite), faer's kernels
    /// run by [`Parallelism::Auto`].
    pub fn new(sys: &StateSpace) -> Result<Self, LtiError> {
        Self::with_parallelism(sys, Parallelism::Auto)
    }

    /// [`FrequencyResponse::new`] with a chosen parallelism of faer's kernels (the
    /// reduction, the triangular solves and the products of every point).
    pub fn with_parallelism(sys: &StateSpace, parallelism: Parallelism) -> Result<Self, LtiError> {
        let numerical = |e: plumb_riccati::RiccatiError| LtiError::Numerical {
            what: "Hessenberg form of A",
            detail: e.to_string(),
        };
        // balanced first (an exact diagonal similarity): the orthogonal reduction of a badly
        // scaled A would mix its scales (on an actuated 1-story building, 2e-4 relative error
        // in the static gain without it)
        let (sys, _) = balance_system(sys);
        let n = sys.nstates();
        let (h, z) = hessenberg_form(sys.a.as_ref(), parallelism).map_err(numerical)?;
        let par = parallelism.par(n);
        let c = mul(&sys.c, &z, par);
        let refine = (n > 0).then(|| Refinement {
            a: complex(sys.a.as_ref()),
            b: complex(sys.b.as_ref()),
            c: complex(sys.c.as_ref()),
            z: complex(z.as_ref()),
        });
        Ok(Self {
            b: mul(z.transpose(), &sys.b, par),
            c: complex(c.as_ref()),
            h,
            d: sys.d.clone(),
            par,
            refine,
        })
    }

    /// `G(s) = C (s I - A)^-1 B + D` at a complex point `s`. Errors when `s` is a pole (a
    /// zero pivot or a non-finite response).
    pub fn eval_s(&self, s: c64) -> Result<Mat<c64>, LtiError> {
        let (n, m, p) = (self.h.nrows(), self.b.ncols(), self.c.nrows());
        let mut g = Mat::from_fn(p, m, |i, j| c64::new(self.d[(i, j)], 0.0));
        if n > 0 {
            let (lu, xh) = self.solve(s)?;
            let one = c64::new(1.0, 0.0);
            match &self.refine {
                // G = D + (C Z) X
                None => matmul(g.as_mut(), Accum::Add, &self.c, &xh, one, self.par),
                Some(r) => {
                    // X = Z Xh in the balanced basis; residual B - s X + A X; X += Z (s I - H)^-1 Z' res
                    let mut x = Mat::<c64>::zeros(n, m);
                    matmul(x.as_mut(), Accum::Replace, &r.z, &xh, one, self.par);
                    let mut res = r.b.clone();
                    matmul(res.as_mut(), Accum::Add, &r.a, &x, one, self.par);
                    for j in 0..m {
                        for i in 0..n {
                            res[(i, j)] -= s * x[(i, j)];
                        }
                    }
                    let mut d = Mat::<c64>::zeros(n, m);
                    matmul(
                        d.as_mut(),
                        Accum::Replace,
                        r.z.transpose(),
                        &res,
                        one,
                        self.par,
                    );
                    lu.solve_in_place(d.as_mut(), self.par);
                    matmul(x.as_mut(), Accum::Add, &r.z, &d, one, self.par);
                    matmul(g.as_mut(), Accum::Add, &r.c, &x, one, self.par);
                }
            }
        }
        if g.col_iter()
            .flat_map(|c| c.iter())
            .any(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(pole_error());
        }
        Ok(g)
    }

    /// The frequency response `G(jw)` at `w` rad/s.
    pub fn at(&self, w: f64) -> Result<Mat<c64>, LtiError> {
        check_frequency(w)?;
        self.eval_s(c64::new(0.0, w))
    }

    /// The singular values of `G(jw)`, largest first.
    pub fn singular_values_at(&self, w: f64) -> Result<Vec<f64>, LtiError> {
        let g = self.at(w)?;
        let par = Parallelism::Auto.par(g.nrows().max(g.ncols()));
        singular_values(g.as_ref(), par).map_err(|e| LtiError::Numerical {
            what: "singular values of the frequency response",
            detail: e.to_string(),
        })
    }

    /// The largest singular value of `G(jw)`.
    pub fn sigma_max_at(&self, w: f64) -> Result<f64, LtiError> {
        Ok(self.singular_values_at(w)?.first().copied().unwrap_or(0.0))
    }

    /// `X = (s I - H)^-1 Z' B` by Gaussian elimination with partial pivoting on the
    /// Hessenberg matrix: row k is swapped only with row k + 1, the one row below it with a
    /// nonzero in column k (Golub & Van Loan, 4th ed., sec. 4.3.4).
    fn solve(&self, s: c64) -> Result<(HessenbergLu, Mat<c64>), LtiError> {
        let (n, m) = (self.h.nrows(), self.b.ncols());
        // s I - H, filled column by column on its Hessenberg part (the rest stays zero)
        let mut u = Mat::<c64>::zeros(n, n);
        for j in 0..n {
            let hc = self.h.col_as_slice(j);
            let uc = u.col_as_slice_mut(j);
            let top = (j + 2).min(n);
            for (x, &y) in uc[..top].iter_mut().zip(&hc[..top]) {
                *x = c64::new(-y, 0.0);
            }
            uc[j] += s;
        }
        let mut x = Mat::<c64>::zeros(n, m);
        for j in 0..m {
            for (xi, &bi) in x.col_as_slice_mut(j).iter_mut().zip(self.b.col_as_slice(j)) {
                *xi = c64::new(bi, 0.0);
            }
        }
        let mut swapped = Vec::with_capacity(n.saturating_sub(1));
        let mut ls = Vec::with_capacity(n.saturating_sub(1));
        for k in 0..n.saturating_sub(1) {
            let sw = u[(k + 1, k)].norm() > u[(k, k)].norm();
            if sw {
                swap_rows(u.as_mut(), k, k..n);
                swap_rows(x.as_mut(), k, 0..m);
            }
            let pivot = u[(k, k)];
            if pivot == c64::new(0.0, 0.0) {
                return Err(pole_error());
            }
            let l = u[(k + 1, k)] / pivot;
            swapped.push(sw);
            ls.push(l);
            u[(k + 1, k)] = c64::new(0.0, 0.0);
            for j in k + 1..n {
                let ukj = u[(k, j)];
                u[(k + 1, j)] -= l * ukj;
            }
            for j in 0..m {
                let xkj = x[(k, j)];
                x[(k + 1, j)] -= l * xkj;
            }
        }
        if n > 0 && u[(n - 1, n - 1)] == c64::new(0.0, 0.0) {
            return Err(pole_error());
        }
        solve_upper_triangular_in_place(u.as_ref(), x.as_mut(), self.par);
        Ok((HessenbergLu { u, swapped, l: ls }, x))
    }
}

/// Swaps rows k and k + 1 of `m` in the columns `cols`.
fn swap_rows(mut m: faer::MatMut<'_, c64>, k: usize, cols: std::ops::Range<usize>) {
    for j in cols {
        let t = m[(k, j)];
        m[(k, j)] = m[(k + 1, j)];
        m[(k + 1, j)] = t;
    }
}

fn pole_error() -> LtiError {
    LtiError::Singular {
        what: "s I - A (s is a pole)",
        rcond: 0.0,
        threshold: 0.0,
    }
}

impl StateSpace {
    /// The system prepared for evaluating its response at many points
    /// ([`FrequencyResponse`]); the single-point methods below build one each call.
    pub fn frequency_response(&self) -> Result<FrequencyResponse, LtiError> {
        FrequencyResponse::new(self)
    }

    /// The frequency response `G(jw)` (outputs x inputs, complex) at `w` rad/s. Errors when
    /// `jw` is a pole (the response is infinite).
    pub fn freqresp(&self, w: f64) -> Result<Mat<c64>, LtiError> {
        check_frequency(w)?;
        self.eval_s(c64::new(0.0, w))
    }

    /// The transfer matrix `G(s) = C (s I - A)^-1 B + D` at a complex point `s`.
    pub fn eval_s(&self, s: c64) -> Result<Mat<c64>, LtiError> {
        self.frequency_response()?.eval_s(s)
    }

    /// The singular values of `G(jw)`, largest first (python-control's
    /// `singular_values_response` at one frequency).
    pub fn singular_values_at(&self, w: f64) -> Result<Vec<f64>, LtiError> {
        self.frequency_response()?.singular_values_at(w)
    }

    /// The largest singular value of `G(jw)`.
    pub fn sigma_max_at(&self, w: f64) -> Result<f64, LtiError> {
        self.frequency_response()?.sigma_max_at(w)
    }

    /// The DC gain `G(0) = D - C A^-1 B`; errors when A is singular.
    pub fn dcgain(&self) -> Result<Mat<f64>, LtiError> {
        let g = self.freqresp(0.0)?;
        Ok(Mat::from_fn(g.nrows(), g.ncols(), |i, j| g[(i, j)].re))
    }
}

//! Model reduction by balancing: Hankel singular values (MATLAB `hsvd`), balanced truncation
//! and singular-perturbation approximation (MATLAB / python-control `balred`).
//!
//! # Square-root method
//! For a stable G = (A, B, C, D) the Gramians solve `A P + P A' + B B' = 0` and
//! `A' Q + Q A + C' C = 0` (plumb-riccati's Bartels-Stewart `lyap`, on the system after the
//! diagonal state balancing of [`crate::balance::balance_system`]). With factors `P = Lc Lc'`,
//! `Q = Lo Lo'` (from the symmetric eigendecompositions, negative round-off eigenvalues set to
//! zero) and the SVD `Lo' Lc = U S V'`, the Hankel singular values are the diagonal of S and
//!
//! ```text
//!   Tl = S1^-1/2 U1' Lo',   Tr = Lc V1 S1^-1/2,   (Tl Tr = I)
//! ```
//!
//! project onto the k dominant balanced states without forming the (possibly very
//! ill-conditioned) balancing transformation: the square-root method of M. S. Tombs and
//! I. Postlethwaite, "Truncated balanced realization of a stable non-minimal state-space
//! system", Int. J. Control 46(4), 1987, and A. J. Laub, M. T. Heath, C. C. Paige and
//! R. C. Ward, "Computation of system balancing transformations and other applications of
//! simultaneous diagonalization algorithms", IEEE TAC 32(2), 1987.
//!
//! - Truncation (Moore 1981): `(Tl A Tr, Tl B, C Tr, D)`; exact at infinite frequency.
//! - Singular-perturbation approximation (Y. Liu and B. D. O. Anderson, "Singular
//!   perturbation approximation of balanced systems", Int. J. Control 50(4), 1989): the
//!   minimal balanced realization (Hankel singular values above `n eps sigma_1`) partitioned
//!   into kept (1) and discarded (2) states, the discarded ones residualised,
//!   `A11 - A12 A22^-1 A21`, `B1 - A12 A22^-1 B2`, `C1 - C2 A22^-1 A21`, `D - C2 A22^-1 B2`;
//!   exact at s = 0 (the DC gain is kept).
//!
//! Both satisfy `||G - Gr||_inf <= 2 (sigma_(k+1) + ... + sigma_n)` (Glover 1984, Enns 1984;
//! Liu-Anderson 1989), the bound returned; and no order-k system does better than
//! `sigma_(k+1)`.
//!
//! # Unstable systems
//! The poles with non-negative real part are separated first ([`StateSpace::stabsep`]) and kept
//! unchanged; only the stable part is reduced, and the bound applies to it (and so to the
//! whole error, which it is). The order asked for counts the kept unstable states, and must
//! be at least their number.

use faer::{Mat, Par};
use plumb_dense::{inverse_checked, mul, mul3, self_adjoint_eigen, svd, Parallelism};

use crate::balance::balance_system;
use crate::{LtiError, StateSpace};

/// Hankel singular values at or below `HSV_ZERO * n * sigma_1` count as zero (the system is
/// not minimal there): they are never kept, since `S1^-1/2` would amplify round-off.
const HSV_ZERO: f64 = f64::EPSILON;

/// How [`StateSpace::balred`] removes the weak states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BalredMethod {
    /// Balanced truncation (MATLAB `'Truncate'`): exact at infinite frequency.
    Truncate,
    /// Singular-perturbation approximation (MATLAB `'MatchDC'`, the default there and here):
    /// exact at s = 0.
    #[default]
    MatchDc,
}

/// The order of the reduced system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReducedOrder {
    /// This many states (unstable ones included), below the full order.
    Order(usize),
    /// The smallest order whose error bound `2 sum(discarded sigma)` is at most this.
    ErrorBound(f64),
}

/// Hankel singular values of a system, from [`StateSpace::hsvd`].
#[derive(Debug, Clone, PartialEq)]
pub struct Hsv {
    /// Of the stable part, non-increasing.
    pub values: Vec<f64>,
    /// Number of poles with non-negative real part (MATLAB reports them as infinite values).
    pub unstable: usize,
}

/// A reduced system from [`StateSpace::balred`].
#[derive(Debug, Clone, PartialEq)]
pub struct Balred {
    /// The reduced system: states of the reduced stable part, then the unstable part's.
    pub system: StateSpace,
    /// Hankel singular values of the stable part, non-increasing.
    pub hsv: Vec<f64>,
    /// Number of unstable states kept as they are.
    pub unstable: usize,
    /// `||G - Gr||_inf <= bound = 2 * (sum of the discarded Hankel singular values)`.
    pub bound: f64,
}

/// The stable part and the antistable part (`None` when there is none).
fn stable_part(sys: &StateSpace) -> Result<(StateSpace, Option<StateSpace>), LtiError> {
    if sys.nstates() == 0 || sys.is_stable()? {
        return Ok((sys.clone(), None));
    }
    let sep = sys.stabsep()?;
    Ok((sep.selected, Some(sep.rest)))
}

/// `L` with `M = L L'` for a symmetric positive semidefinite M (from the eigendecomposition of
/// its symmetric part; negative eigenvalues from round-off set to zero).
fn psd_factor(m: &Mat<f64>, what: &'static str, par: Par) -> Result<Mat<f64>, LtiError> {
    let n = m.nrows();
    let (s, u) = self_adjoint_eigen(m, par).map_err(|e| LtiError::Numerical {
        what,
        detail: e.to_string(),
    })?;
    Ok(Mat::from_fn(n, n, |i, j| u[(i, j)] * s[j].max(0.0).sqrt()))
}

/// The square-root quantities of a stable system: `(system balanced by a diagonal scaling,
/// Lc, Lo, U, S, V)` with `Lo' Lc = U diag(S) V'`.
struct SquareRoot {
    sys: StateSpace,
    lc: Mat<f64>,
    lo: Mat<f64>,
    u: Mat<f64>,
    s: Vec<f64>,
    v: Mat<f64>,
    par: Par,
}

fn square_root(stable: &StateSpace) -> Result<SquareRoot, LtiError> {
    let (sys, _) = balance_system(stable);
    let n = sys.nstates();
    let par = Parallelism::Auto.par(n);
    let lyap = |a: &Mat<f64>, q: &Mat<f64>, what: &'static str| {
        plumb_riccati::lyap(a.as_ref(), q.as_ref()).map_err(|e| LtiError::Numerical {
            what,
            detail: e.to_string(),
        })
    };
    let bbt = mul(&sys.b, sys.b.transpose(), par);
    let ctc = mul(sys.c.transpose(), &sys.c, par);
    let p = lyap(
        &sys.a,
        &bbt,
        "controllability Gramian (A P + P A' + B B' = 0)",
    )?;
    let at = sys.a.transpose().to_owned();
    let q = lyap(&at, &ctc, "observability Gramian (A' Q + Q A + C' C = 0)")?;
    let lc = psd_factor(&p, "controllability Gramian factor", par)?;
    let lo = psd_factor(&q, "observability Gramian factor", par)?;
    let m = mul(lo.transpose(), &lc, par);
    let svd = svd(&m, par).map_err(|e| LtiError::Numerical {
        what: "SVD of Lo' Lc (Hankel singular values)",
        detail: e.to_string(),
    })?;
    Ok(SquareRoot {
        sys,
        lc,
        lo,
        u: svd.u,
        s: svd.s,
        v: svd.v,
        par,
    })
}

impl SquareRoot {
    /// Number of numerically nonzero Hankel singular values.
    fn minimal_order(&self) -> usize {
        let n = self.s.len();
        let floor = HSV_ZERO * n.max(1) as f64 * self.s.first().copied().unwrap_or(0.0);
        self.s.iter().take_while(|&&x| x > floor).count()
    }

    /// The balanced realization of the `k` dominant states: `(Tl A Tr, Tl B, C Tr)`.
    fn project(&self, k: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        let n = self.s.len();
        let w = |i: usize| 1.0 / self.s[i].sqrt();
        // Tl = S1^-1/2 U1' Lo' (k x n), Tr = Lc V1 S1^-1/2 (n x k)
        let u1 = self.u.as_ref().subcols(0, k);
        let v1 = self.v.as_ref().subcols(0, k);
        let par = self.par;
        let tl0 = mul(u1.transpose(), self.lo.transpose(), par);
        let tl = Mat::from_fn(k, n, |i, j| w(i) * tl0[(i, j)]);
        let tr0 = mul(&self.lc, v1, par);
        let tr = Mat::from_fn(n, k, |i, j| tr0[(i, j)] * w(j));
        let a = mul3(&tl, &self.sys.a, &tr, par);
        let b = mul(&tl, &self.sys.b, par);
        let c = mul(&self.sys.c, &tr, par);
        (a, b, c)
    }
}

/// The kept order of the stable part for a target, and the bound.
fn stable_order(
    hsv: &[f64],
    unstable: usize,
    full: usize,
    target: ReducedOrder,
) -> Result<usize, LtiError> {
    match target {
        ReducedOrder::Order(k) => {
            if k >= full || k < unstable {
                return Err(LtiError::ReductionOrder {
                    requested: k,
                    full,
                    unstable,
                });
            }
            Ok(k - unstable)
        }
        ReducedOrder::ErrorBound(tol) => {
            if !(tol.is_finite() && tol >= 0.0) {
                return Err(LtiError::InvalidArgument {
                    what: "error bound",
                    value: tol,
                    expected: "a finite bound >= 0 on ||G - Gr||_inf",
                });
            }
            // smallest k with 2 * sum(hsv[k..]) <= tol
            let mut tail = 0.0;
            let mut k = hsv.len();
            while k > 0 && 2.0 * (tail + hsv[k - 1]) <= tol {
                tail += hsv[k - 1];
                k -= 1;
            }
            Ok(k)
        }
    }
}

impl StateSpace {
    /// The Hankel singular values of the stable part (square-root method), and the number of
    /// unstable poles (MATLAB's `hsvd`, which lists those as infinite).
    pub fn hsvd(&self) -> Result<Hsv, LtiError> {
        let (stable, anti) = stable_part(self)?;
        let values = if stable.nstates() == 0 {
            Vec::new()
        } else {
            square_root(&stable)?.s
        };
        Ok(Hsv {
            values,
            unstable: anti.map_or(0, |a| a.nstates()),
        })
    }

    /// Balanced reduction (python-control / MATLAB `balred`) to an order or an error bound;
    /// see the module documentation. States with numerically zero Hankel singular values are
    /// never kept, so the order may come out below the one asked for. Errors: an order at or
    /// above the full order, or below the number of unstable poles
    /// ([`LtiError::ReductionOrder`]); a negative or non-finite bound.
    pub fn balred(&self, target: ReducedOrder, method: BalredMethod) -> Result<Balred, LtiError> {
        let full = self.nstates();
        let (stable, anti) = stable_part(self)?;
        let unstable = anti.as_ref().map_or(0, |a| a.nstates());
        let sr = if stable.nstates() == 0 {
            None
        } else {
            Some(square_root(&stable)?)
        };
        let hsv = sr.as_ref().map_or(Vec::new(), |s| s.s.clone());
        let ks = stable_order(&hsv, unstable, full, target)?;
        let reduced = match &sr {
            None => stable.clone(),
            Some(sr) => {
                let kmin = sr.minimal_order();
                let ks = ks.min(kmin);
                let (a, b, c, d) = match method {
                    BalredMethod::Truncate => {
                        let (a, b, c) = sr.project(ks);
                        (a, b, c, stable.d.clone())
                    }
                    BalredMethod::MatchDc => residualise(sr.project(kmin), &stable.d, ks)?,
                };
                let (a, b, c) = sign_normalised(a, b, c);
                StateSpace::new(a, b, c, d)?
            }
        };
        let kept = reduced.nstates();
        let bound = 2.0 * hsv.iter().skip(kept).sum::<f64>();
        let reduced = match anti {
            Some(anti) => reduced.parallel(&anti)?,
            None => reduced,
        };
        let system = reduced
            .with_input_names(self.input_names.clone())?
            .with_output_names(self.output_names.clone())?;
        Ok(Balred {
            system,
            hsv,
            unstable,
            bound,
        })
    }
}

/// The balanced realization with each state's sign chosen so that the entry of largest
/// magnitude in its row of B (of its column of C where that row is zero) is positive: a
/// balanced realization is unique only up to the sign of each state (for distinct Hankel
/// singular values), and this fixes it (the convention of MATLAB's `balred` on the examples
/// python-control tests against).
fn sign_normalised(
    mut a: Mat<f64>,
    mut b: Mat<f64>,
    mut c: Mat<f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let dominant = |v: &mut dyn Iterator<Item = f64>| {
        v.fold(0.0_f64, |m, x| if x.abs() > m.abs() { x } else { m })
    };
    for i in 0..n {
        let mut s = dominant(&mut (0..b.ncols()).map(|j| b[(i, j)]));
        if s == 0.0 {
            s = dominant(&mut (0..c.nrows()).map(|j| c[(j, i)]));
        }
        if s < 0.0 {
            for j in 0..n {
                a[(i, j)] = -a[(i, j)];
                a[(j, i)] = -a[(j, i)];
            }
            for j in 0..b.ncols() {
                b[(i, j)] = -b[(i, j)];
            }
            for j in 0..c.nrows() {
                c[(j, i)] = -c[(j, i)];
            }
        }
    }
    (a, b, c)
}

/// The matrices (A, B, C, D) of a realization.
type Abcd = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// Residualises states `k..` of a balanced realization (Liu-Anderson).
fn residualise(
    (a, b, c): (Mat<f64>, Mat<f64>, Mat<f64>),
    d: &Mat<f64>,
    k: usize,
) -> Result<Abcd, LtiError> {
    let n = a.nrows();
    let r = n - k;
    if r == 0 {
        return Ok((a, b, c, d.clone()));
    }
    let sub = |m: &Mat<f64>, r0, nr, c0, nc| m.as_ref().submatrix(r0, c0, nr, nc).to_owned();
    let (a11, a12, a21, a22) = (
        sub(&a, 0, k, 0, k),
        sub(&a, 0, k, k, r),
        sub(&a, k, r, 0, k),
        sub(&a, k, r, k, r),
    );
    let (b1, b2) = (sub(&b, 0, k, 0, b.ncols()), sub(&b, k, r, 0, b.ncols()));
    let (c1, c2) = (sub(&c, 0, c.nrows(), 0, k), sub(&c, 0, c.nrows(), k, r));
    let par = Parallelism::Auto.par(n);
    let a22_inv = inverse_checked(&a22, "discarded block A22 of the balanced realization", par)?;
    let xa = mul(&a22_inv, &a21, par);
    let xb = mul(&a22_inv, &b2, par);
    Ok((
        &a11 - &mul(&a12, &xa, par),
        &b1 - &mul(&a12, &xb, par),
        &c1 - &mul(&c2, &xa, par),
        d - &mul(&c2, &xb, par),
    ))
}

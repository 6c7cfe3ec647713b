//! The continuous algebraic Riccati equation `A'X + XA - XGX + Q = 0` (G, Q symmetric, either
//! possibly indefinite) and its LQR form.
//!
//! Both methods find the stable invariant subspace `[U1; U2]` of the Hamiltonian
//! `H = [[A, -G], [-Q, -A']]`; the stabilising solution is `X = U2 U1^{-1}`:
//! - [`CareMethod::Schur`]: ordered real Schur form of H (Laub 1979, "A Schur method for solving
//!   algebraic Riccati equations", IEEE TAC 24(6), sec. III);
//! - [`CareMethod::Sign`]: the matrix sign function W = sign(H) (Roberts 1980; Byers 1987
//!   determinantal scaling), iterated on the symmetric `J H` (Byers 1987; each step one
//!   symmetric indefinite inverse), X from the overdetermined system
//!   `[W12; W22 + I] X = -[W11 + I; W21]` (Gardiner & Laub 1986, "A generalization of the
//!   matrix-sign-function solution for algebraic Riccati equations", Int. J. Control 44, eq. 15).
//!
//! Either result is refined by Newton's method on the Riccati equation (Kleinman 1968, IEEE TAC
//! 13; Benner & Byers 1998, IEEE TAC 43, "An exact line search method for solving generalized
//! continuous-time algebraic Riccati equations" for the correction form): with
//! `Ac = A - G X` and residual `R(X)`, solve `Ac' D + D Ac + R(X) = 0`, `X <- X + D`.
//!
//! Before solving, the Hamiltonian is balanced by a symplectic diagonal similarity
//! `diag(D, D^{-1})` (Benner 2000, "Symplectic balancing of Hamiltonian matrices", SIAM J. Sci.
//! Comput. 22(5), Alg. 3, without permutations), and X is scaled `X = s X~` so that the norms of
//! `s G` and `Q / s` agree (Gardiner & Laub 1986, sec. 4; Laub 1979 sec. V remarks on scaling).

use faer::{c64, Mat, MatRef, Par};
use plumb_dense::{
    check_finite, check_shape, check_square, check_symmetric, fro, mul, symmetrise, ColPivQr, Llt,
    Parallelism,
};

use crate::care_schur::{axis_distance_of, explain_failure, hamiltonian};
use crate::dense::{care_relative_residual, care_residual};
use crate::sign::sign_hamiltonian_symmetric;
use crate::RiccatiError;

/// Which algorithm solves the Riccati equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CareMethod {
    /// Ordered real Schur form of the Hamiltonian (Laub 1979).
    Schur,
    /// Matrix sign function of the Hamiltonian (Roberts 1980, Byers 1987).
    Sign,
}

/// Options of [`care_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct CareOptions {
    /// Algorithm (default [`CareMethod::Sign`], the faster one by measurement, see the crate docs).
    pub method: CareMethod,
    /// Symplectic balancing and X scaling of the Hamiltonian before solving (default true).
    pub balance: bool,
    /// Accepted relative asymmetry `||M - M'||_F / ||M||_F` of G and Q (default 1e-10);
    /// within it, the symmetric parts are used.
    pub symmetry_tol: f64,
    /// Hamiltonian eigenvalues with `|Re lambda| / ||H||_F` below this count as on the imaginary
    /// axis (default 1e-8, about sqrt(eps): a defective eigenvalue on the axis, as at the
    /// optimal H-infinity level, is perturbed by about sqrt(eps) ||H|| in floating point);
    /// ||H|| is that of the balanced Hamiltonian when balancing.
    pub axis_tol: f64,
    /// Maximum number of Newton refinement steps after the direct solve (default 3).
    pub refine_steps: usize,
    /// Newton refinement stops, or does not start, once the relative residual (on the
    /// balanced data) is at most this (default `4 eps`: refine to rounding level). A caller
    /// that needs X only to a known accuracy sets it higher and saves the refinement's
    /// Lyapunov solves where the direct solve already meets it.
    pub refine_tol: f64,
    /// A solution whose relative residual exceeds this is an error
    /// [`RiccatiError::Inaccurate`] (default 1e-8).
    pub residual_tol: f64,
    /// Parallelism of the dense kernels, chosen for the Hamiltonian's order 2n
    /// (default [`Parallelism::Auto`]).
    pub parallelism: Parallelism,
    /// Compute the eigenvalues of `A - G X` and reject X by them when they are not all in the
    /// open left half plane or lie within `axis_tol` of the imaginary axis (default true).
    /// Off, [`Care::closed_loop_eigenvalues`] is empty, [`Care::axis_distance`] is `None`, and
    /// X is the stable-subspace solution of a converged sign iteration (or of the ordered Schur
    /// form) whose stability the caller verifies itself: for callers that check the loop X
    /// builds anyway (each level of `hinfsyn`'s gamma search is accepted only on its own
    /// closed loop's eigenvalues and norm), the eigenvalues cost 10-30 % of a CARE.
    pub closed_loop_eigenvalues: bool,
}

impl Default for CareOptions {
    fn default() -> Self {
        Self {
            method: CareMethod::Sign,
            balance: true,
            symmetry_tol: 1e-10,
            axis_tol: 1e-8,
            refine_steps: 3,
            refine_tol: 4.0 * f64::EPSILON,
            residual_tol: 1e-8,
            parallelism: Parallelism::Auto,
            closed_loop_eigenvalues: true,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl CareOptions {
    /// Sets [`method`](Self::method).
    #[must_use]
    pub fn with_method(mut self, method: CareMethod) -> Self {
        self.method = method;
        self
    }

    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Sets [`refine_tol`](Self::refine_tol).
    #[must_use]
    pub fn with_refine_tol(mut self, refine_tol: f64) -> Self {
        self.refine_tol = refine_tol;
        self
    }

    /// Sets [`closed_loop_eigenvalues`](Self::closed_loop_eigenvalues).
    #[must_use]
    pub fn with_closed_loop_eigenvalues(mut self, on: bool) -> Self {
        self.closed_loop_eigenvalues = on;
        self
    }
}

/// The stabilising solution of a CARE with its diagnostics.
#[derive(Debug, Clone)]
pub struct Care {
    /// The symmetric stabilising solution X.
    pub x: Mat<f64>,
    /// `||A'X + XA - XGX + Q||_F / (||Q||_F + 2||A'X||_F + ||XGX||_F)`.
    pub residual: f64,
    /// Eigenvalues of `A - G X` (the stable half of the Hamiltonian's spectrum); empty when
    /// [`CareOptions::closed_loop_eigenvalues`] is off.
    pub closed_loop_eigenvalues: Vec<c64>,
    /// `min |Re lambda(H)| / ||H||_F` (of the balanced Hamiltonian when balancing); `None`
    /// when [`CareOptions::closed_loop_eigenvalues`] is off.
    pub axis_distance: Option<f64>,
    /// The method that produced X ([`CareMethod::Schur`] also when the sign iteration did not
    /// converge and the Schur method took over).
    pub method: CareMethod,
    /// Newton refinement steps taken.
    pub refine_steps: usize,
    /// Steps of the sign iteration (0 when the Schur method produced X).
    pub sign_steps: usize,
}

/// The LQR-form solution: X, the gain `K = R^{-1}(B'X + S')` and the underlying [`Care`].
#[derive(Debug, Clone)]
pub struct CareLqr {
    pub x: Mat<f64>,
    pub k: Mat<f64>,
    pub care: Care,
}

/// Solves `A'X + XA - XGX + Q = 0` for the stabilising X with default options.
///
/// The double integrator with `G = B B'`, `B = [0; 1]`, `Q = I` has the closed-form solution
/// `X = [[sqrt 3, 1], [1, sqrt 3]]`:
///
/// ```
/// use faer::mat;
/// use plumb_riccati::care;
///
/// let a = mat![[0.0, 1.0], [0.0, 0.0]];
/// let g = mat![[0.0, 0.0], [0.0, 1.0]];
/// let q = mat![[1.0, 0.0], [0.0, 1.0]];
/// let sol = care(a.as_ref(), g.as_ref(), q.as_ref())?;
/// let s3 = 3f64.sqrt();
/// let exact = mat![[s3, 1.0], [1.0, s3]];
/// for i in 0..2 {
///     for j in 0..2 {
///         assert!((sol.x[(i, j)] - exact[(i, j)]).abs() < 1e-12);
///     }
/// }
/// assert!(sol.residual < 1e-14); // scale-free
/// assert!(sol.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
/// # Ok::<(), plumb_riccati::RiccatiError>(())
/// ```
pub fn care(a: MatRef<f64>, g: MatRef<f64>, q: MatRef<f64>) -> Result<Care, RiccatiError> {
    care_with(a, g, q, &CareOptions::default())
}

/// Solves `A'X + XA - (XB + S) R^{-1} (B'X + S') + Q = 0` (R symmetric positive definite,
/// S optional cross weight, n x m), returning X and `K = R^{-1}(B'X + S')`, so that
/// `A - B K` is stable. Reduced to [`care`] with `A - B R^{-1} S'`, `G = B R^{-1} B'`,
/// `Q - S R^{-1} S'`.
///
/// LQR of the double integrator `x'' = u` with `Q = I`, `R = 1`: the optimal gain is
/// `K = [1, sqrt 3]` (closed-loop poles `(-sqrt 3 +- j) / 2`):
///
/// ```
/// use faer::mat;
/// use plumb_riccati::care_lqr;
///
/// let a = mat![[0.0, 1.0], [0.0, 0.0]];
/// let b = mat![[0.0], [1.0]];
/// let q = mat![[1.0, 0.0], [0.0, 1.0]];
/// let r = mat![[1.0]];
/// let lqr = care_lqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None)?;
/// assert!((lqr.k[(0, 0)] - 1.0).abs() < 1e-12);
/// assert!((lqr.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
/// assert!(lqr.care.residual < 1e-14);
/// # Ok::<(), plumb_riccati::RiccatiError>(())
/// ```
pub fn care_lqr(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
    s: Option<MatRef<f64>>,
) -> Result<CareLqr, RiccatiError> {
    care_lqr_with(a, b, q, r, s, &CareOptions::default())
}

/// [`care_lqr`] with options.
pub fn care_lqr_with(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
    s: Option<MatRef<f64>>,
    opts: &CareOptions,
) -> Result<CareLqr, RiccatiError> {
    let n = check_square(a, "A")?;
    let m = b.ncols();
    check_shape(b, "B", n, m)?;
    check_shape(q, "Q", n, n)?;
    check_shape(r, "R", m, m)?;
    for (mat, name) in [(a, "A"), (b, "B"), (q, "Q"), (r, "R")] {
        check_finite(mat, name)?;
    }
    if let Some(s) = s {
        check_shape(s, "S", n, m)?;
        check_finite(s, "S")?;
    }
    check_symmetric(r, "R", opts.symmetry_tol)?;
    check_symmetric(q, "Q", opts.symmetry_tol)?;
    let par = opts.parallelism.par(2 * n);
    let r = symmetrise(r);
    let llt = Llt::new(&r, "R", par).map_err(|_| RiccatiError::Singular {
        what: "R is not positive definite".into(),
    })?;
    // R^{-1} B' and R^{-1} S'
    let rib = llt.solve(b.transpose());
    let g = symmetrise(mul(b, &rib, par));
    let (ar, qr) = match s {
        Some(s) => {
            let ris = llt.solve(s.transpose());
            let ar = a - mul(b, &ris, par);
            let qr = symmetrise(q - mul(s, &ris, par));
            (ar, qr)
        }
        None => (a.to_owned(), symmetrise(q)),
    };
    let care = care_with(ar.as_ref(), g.as_ref(), qr.as_ref(), opts)?;
    let mut rhs = mul(b.transpose(), &care.x, par);
    if let Some(s) = s {
        rhs += s.transpose();
    }
    let k = llt.solve(&rhs);
    Ok(CareLqr {
        x: care.x.clone(),
        k,
        care,
    })
}

/// Solves `A'X + XA - XGX + Q = 0` for the stabilising X.
pub fn care_with(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    opts: &CareOptions,
) -> Result<Care, RiccatiError> {
    let n = check_square(a, "A")?;
    check_shape(g, "G", n, n)?;
    check_shape(q, "Q", n, n)?;
    check_finite(a, "A")?;
    check_finite(g, "G")?;
    check_finite(q, "Q")?;
    check_symmetric(g, "G", opts.symmetry_tol)?;
    check_symmetric(q, "Q", opts.symmetry_tol)?;
    let g = symmetrise(g);
    let q = symmetrise(q);
    let par = opts.parallelism.par(2 * n);
    if n == 0 {
        return Ok(Care {
            x: Mat::zeros(0, 0),
            residual: 0.0,
            closed_loop_eigenvalues: vec![],
            axis_distance: Some(f64::INFINITY),
            method: opts.method,
            refine_steps: 0,
            sign_steps: 0,
        });
    }

    // balancing: A~ = D^-1 A D, G~ = s D^-1 G D^-1, Q~ = D Q D / s, X = s D^-1 X~ D^-1
    let (d, s) = if opts.balance {
        crate::balance::symplectic_balance(a, g.as_ref(), q.as_ref())
    } else {
        (vec![1.0; n], 1.0)
    };
    let ab = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let gb = Mat::from_fn(n, n, |i, j| s * g[(i, j)] / (d[i] * d[j]));
    let qb = Mat::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j] / s);
    let hnorm =
        (2.0 * fro(ab.as_ref()).powi(2) + fro(gb.as_ref()).powi(2) + fro(qb.as_ref()).powi(2))
            .sqrt();

    let mut method = opts.method;
    let mut sign_steps = 0;
    let schur = || {
        crate::care_schur::solve_schur(
            ab.as_ref(),
            gb.as_ref(),
            qb.as_ref(),
            hnorm,
            opts.axis_tol,
            par,
        )
    };
    let xb = match opts.method {
        CareMethod::Sign => {
            match solve_sign(ab.as_ref(), gb.as_ref(), qb.as_ref(), hnorm, opts, par) {
                Ok((x, steps)) => {
                    sign_steps = steps;
                    x
                }
                // a sign iteration that does not converge, or meets a singular iterate (an
                // eigenvalue of H near +-j times Byers' scale maps onto 0), falls back to the
                // Schur method, whose axis test decides
                Err(RiccatiError::Convergence { .. } | RiccatiError::Singular { .. }) => {
                    method = CareMethod::Schur;
                    schur()?
                }
                Err(e) => return Err(e),
            }
        }
        CareMethod::Schur => schur()?,
    };
    let finish = |xb: Mat<f64>, method: CareMethod| -> Result<Care, RiccatiError> {
        let (xb, steps) = newton_refine(
            ab.as_ref(),
            gb.as_ref(),
            qb.as_ref(),
            xb,
            opts.refine_steps,
            opts.refine_tol,
            par,
        );

        let x = Mat::from_fn(n, n, |i, j| s * xb[(i, j)] / (d[i] * d[j]));
        let x = symmetrise(&x);
        check_finite(x.as_ref(), "X").map_err(|_| RiccatiError::NoStabilizingSolution {
            detail: "the computed X is not finite".into(),
        })?;
        let residual = care_relative_residual(a, g.as_ref(), q.as_ref(), x.as_ref(), par);

        let (eigs, axis_distance) = if opts.closed_loop_eigenvalues {
            let (eigs, distance) =
                closed_loop_check(ab.as_ref(), gb.as_ref(), xb.as_ref(), hnorm, opts, par)?;
            (eigs, Some(distance))
        } else {
            (Vec::new(), None)
        };
        if !(residual <= opts.residual_tol) {
            return Err(RiccatiError::Inaccurate {
                residual,
                tol: opts.residual_tol,
            });
        }
        Ok(Care {
            x,
            residual,
            closed_loop_eigenvalues: eigs,
            axis_distance,
            method,
            refine_steps: steps,
            sign_steps,
        })
    };
    match finish(xb, method) {
        // A converged sign iteration whose X misses the residual tolerance even after the
        // refinement (seen with Q = 0 and an indefinite G whose stabilising solution is X = 0:
        // the H-infinity Y equation of python-control's mixsyn example, residual 0.95) is
        // solved again by the Schur method, which is exact there.
        Err(RiccatiError::Inaccurate { .. }) if method == CareMethod::Sign => {
            finish(schur()?, CareMethod::Schur)
        }
        other => other,
    }
}

/// The eigenvalues of `A - G X` (on the balanced data: same spectrum, better conditioned)
/// and their distance from the imaginary axis relative to `hnorm`; an error when one is
/// within `axis_tol` of the axis or in the closed right half plane.
fn closed_loop_check(
    a: MatRef<f64>,
    g: MatRef<f64>,
    x: MatRef<f64>,
    hnorm: f64,
    opts: &CareOptions,
    par: Par,
) -> Result<(Vec<c64>, f64), RiccatiError> {
    let acl = a - mul(g, x, par);
    let eigs = crate::schur::eigvals_with(acl.as_ref(), opts.parallelism)?;
    let min_re = eigs
        .iter()
        .map(|l| l.re.abs())
        .fold(f64::INFINITY, f64::min);
    let axis_distance = min_re / hnorm.max(f64::MIN_POSITIVE);
    if axis_distance < opts.axis_tol {
        return Err(RiccatiError::ImaginaryAxis {
            distance: axis_distance,
        });
    }
    if let Some(bad) = eigs.iter().find(|l| !(l.re < 0.0)) {
        return Err(RiccatiError::NoStabilizingSolution {
            detail: format!(
                "A - G X has the eigenvalue {:.6e} {:+.6e}i in the closed right half plane",
                bad.re, bad.im
            ),
        });
    }
    Ok((eigs, axis_distance))
}

/// Sign-function solve on (already balanced) data.
fn solve_sign(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    hnorm: f64,
    opts: &CareOptions,
    par: Par,
) -> Result<(Mat<f64>, usize), RiccatiError> {
    let n = a.nrows();
    // Y = J H = [[-Q, -A'], [-A, G]], symmetric; the iteration runs on it (sign.rs)
    let y = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => -q[(i, j)],
        (true, false) => -a[(j - n, i)],
        (false, true) => -a[(i - n, j)],
        (false, false) => g[(i - n, j - n)],
    });
    let h = || hamiltonian(a, g, q);
    // a Hamiltonian with eigenvalues on the imaginary axis (an infeasible H-infinity level)
    // keeps them there under the structured iteration, which never converges: a slow
    // iteration is checked once by the eigenvalues instead of running to the step limit
    let probe = || match axis_distance_of(h().as_ref(), hnorm, par) {
        Some(distance) if distance < opts.axis_tol.max(1e3 * f64::EPSILON) => {
            Err(RiccatiError::ImaginaryAxis { distance })
        }
        _ => Ok(()),
    };
    let (y, steps) = match sign_hamiltonian_symmetric(y, par, probe) {
        Ok(r) => r,
        Err(e) => return Err(explain_failure(h().as_ref(), hnorm, opts.axis_tol, e, par)),
    };
    // W = sign(H) = J^-1 Y: W11 = -Y21, W12 = -Y22, W21 = Y11, W22 = Y12, so
    // [W12; W22 + I] X = -[W11 + I; W21] is [-Y22; Y12 + I] X = [Y21 - I; -Y11]
    let lhs = Mat::from_fn(2 * n, n, |i, j| {
        if i < n {
            -y[(n + i, n + j)]
        } else {
            y[(i - n, n + j)] + if i - n == j { 1.0 } else { 0.0 }
        }
    });
    let rhs = Mat::from_fn(2 * n, n, |i, j| {
        if i < n {
            y[(n + i, j)] - if i == j { 1.0 } else { 0.0 }
        } else {
            -y[(i - n, j)]
        }
    });
    let qr = ColPivQr::new(&lhs, par);
    let rr = qr.r();
    let rmax = rr[(0, 0)].abs();
    let rmin = (0..n)
        .map(|i| rr[(i, i)].abs())
        .fold(f64::INFINITY, f64::min);
    if !(rmin > 1e2 * (n as f64) * f64::EPSILON * rmax) {
        let e = RiccatiError::NoStabilizingSolution {
            detail: format!(
                "stable invariant subspace is not a graph: [W12; W22+I] rank deficient (pivot ratio {:.3e})",
                rmin / rmax
            ),
        };
        return Err(explain_failure(h().as_ref(), hnorm, opts.axis_tol, e, par));
    }
    let x = qr.solve_lstsq(&rhs);
    Ok((symmetrise(&x), steps))
}

/// Newton refinement (correction form), keeping a step only while it lowers the residual.
/// It stops once the relative residual is at most `floor` (at least `4 eps`), and after a step
/// that gains less than a factor 2 (Newton's method gains far more per step until rounding
/// dominates, Kleinman 1968), so that no further Lyapunov solve is spent on rounding noise.
/// (The least floor is not `n eps`, the rounding level of the residual's own evaluation: that
/// leaves residuals above SB02MD's on the H-infinity benchmark problems.)
pub(crate) fn newton_refine(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    x0: Mat<f64>,
    max_steps: usize,
    floor: f64,
    par: Par,
) -> (Mat<f64>, usize) {
    let mut x = x0;
    let (mut r, scale) = care_residual(a, g, q, x.as_ref(), par);
    let mut res = fro(r.as_ref()) / scale.max(f64::MIN_POSITIVE);
    let mut steps = 0;
    let floor = floor.max(4.0 * f64::EPSILON);
    for _ in 0..max_steps {
        if res <= floor {
            break;
        }
        let acl = a - mul(g, &x, par);
        // Ac' D + D Ac + R = 0 is lyap(Ac', R). Ac is stable (X is stabilising), so the
        // sign-function solver applies: one inverse and two products per step, somewhat
        // cheaper than Bartels-Stewart on our unblocked Schur form; Bartels-Stewart remains
        // the fallback. Either
        // way a step is kept only if it lowers the residual.
        let dx = match crate::sylvester_sign::lyap_sign(acl.transpose(), r.as_ref(), par) {
            Ok(dx) => dx,
            Err(_) => match crate::lyap_unchecked(acl.transpose(), r.as_ref(), par) {
                Ok(dx) => dx,
                Err(_) => break,
            },
        };
        let xn = symmetrise(&x + &dx);
        let (rn, scale_n) = care_residual(a, g, q, xn.as_ref(), par);
        let resn = fro(rn.as_ref()) / scale_n.max(f64::MIN_POSITIVE);
        if !(resn < res) {
            break;
        }
        let gain = res / resn;
        x = xn;
        r = rn;
        res = resn;
        steps += 1;
        if gain < 2.0 {
            break;
        }
    }
    (x, steps)
}

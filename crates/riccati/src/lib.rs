//! plumb-riccati: real Schur forms, Lyapunov and Sylvester equations and continuous algebraic
//! Riccati equations on faer.
//!
//! - [`care`], [`care_with`], [`care_lqr`]: the stabilising solution of
//!   `A'X + XA - XGX + Q = 0` (G, Q symmetric, either possibly indefinite, as in the
//!   H-infinity X and Y equations), by the ordered Schur method (Laub 1979) or the matrix sign
//!   function (Roberts 1980, Byers 1987), each refined by Newton steps; see [`care`](mod@care).
//! - [`lyap`]: `A X + X A' + Q = 0`; [`sylvester`]: `A X + X B + C = 0`, by Bartels-Stewart
//!   on the real Schur form (default) or by the matrix sign function (stable A, B only);
//!   [`sylvester_quasi_triangular`]: the same back substitution on given Schur forms.
//! - [`schur`]: the real Schur form with reordering (LAPACK dlahqr / dtrexc / dlaexc), and
//!   eigenvalues alone ([`schur::eigvals`], plumb's one eigenvalue entry point: dlahqr
//!   without Schur vectors below order 128, faer's blocked QR above).
//! - [`hamiltonian`]: the eigenvalues of a Hamiltonian matrix by the structure-preserving
//!   symplectic URV decomposition and periodic Schur form (Benner, Mehrmann and Xu 1998), which
//!   keeps the pairs `(lambda, -lambda)` and leaves a simple imaginary pair exactly on the axis:
//!   the level tests of the H-infinity norm and of hinfsyn use it.
//!
//! ## Default CARE method
//!
//! [`CareMethod::Sign`] is the default: it is as fast as the Schur method at n = 10 and
//! faster from n = 50 on, by a factor growing with n (`cargo bench -p plumb-riccati --bench
//! care`; the numbers are in `benches/results/kernel-choices.md`). The sign iteration runs on
//! the symmetric `J H` with one Bunch-Kaufman LBL' inverse per step (faer's blocked
//! factorisation and triangular kernels), the Schur method on the scalar double-shift QR and
//! block swaps of [`schur`]; both reach residuals near machine precision after refinement and
//! agree to ~1e-13 on the tests, so the Schur method is kept as the independent cross-check
//! (`CareOptions::default().with_method(CareMethod::Schur)`).

// `!(x < y)` is deliberate throughout: it is true for NaN. Index loops mirror LAPACK.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod balance;
mod bartels_stewart;
mod care;
mod care_schur;
mod dense;
mod error;
pub mod hamiltonian;
pub mod schur;
mod sign;
mod small;
mod sylvester_sign;
mod sym_inverse;

pub use care::{care, care_lqr, care_lqr_with, care_with, Care, CareLqr, CareMethod, CareOptions};
pub use error::RiccatiError;

use faer::{Mat, MatRef, Par};
use plumb_dense::{check_finite, check_shape, check_square, Parallelism};

/// Method for [`lyap_with`] and [`sylvester_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SylvesterMethod {
    /// Bartels-Stewart on the real Schur forms (any A, B with `lambda_i(A) + lambda_j(B) != 0`).
    #[default]
    BartelsStewart,
    /// Matrix sign function of `[[A, C], [0, -B]]` (A and B must both be stable).
    Sign,
}

/// Options of [`lyap_with`] and [`sylvester_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct SylvesterOptions {
    /// The method (default [`SylvesterMethod::BartelsStewart`]).
    pub method: SylvesterMethod,
    /// Parallelism of the Schur forms, products and sign iterations (default
    /// [`Parallelism::Auto`], sequential at every order at present).
    pub parallelism: Parallelism,
}

impl SylvesterOptions {
    /// Sets [`method`](Self::method).
    #[must_use]
    pub fn with_method(mut self, method: SylvesterMethod) -> Self {
        self.method = method;
        self
    }

    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

/// Solves the Lyapunov equation `A X + X A' + Q = 0`.
///
/// The solution is unique when no two eigenvalues of A sum to zero; for symmetric Q it is
/// symmetric (and returned exactly symmetric).
pub fn lyap(a: MatRef<f64>, q: MatRef<f64>) -> Result<Mat<f64>, RiccatiError> {
    let n = check_square(a, "A")?;
    check_shape(q, "Q", n, n)?;
    check_finite(a, "A")?;
    check_finite(q, "Q")?;
    lyap_unchecked(a, q, Parallelism::Auto.par(n))
}

/// [`lyap`] with chosen options (method, parallelism).
pub fn lyap_with(
    a: MatRef<f64>,
    q: MatRef<f64>,
    opts: &SylvesterOptions,
) -> Result<Mat<f64>, RiccatiError> {
    let n = check_square(a, "A")?;
    check_shape(q, "Q", n, n)?;
    check_finite(a, "A")?;
    check_finite(q, "Q")?;
    let par = opts.parallelism.par(n);
    match opts.method {
        SylvesterMethod::BartelsStewart => lyap_unchecked(a, q, par),
        SylvesterMethod::Sign => {
            if a.nrows() == 0 {
                return Ok(Mat::zeros(0, 0));
            }
            let x = sylvester_sign::lyap_sign(a, q, par)?;
            Ok(symmetrise_if(q, x))
        }
    }
}

/// [`sylvester`] with chosen options (method, parallelism).
pub fn sylvester_with(
    a: MatRef<f64>,
    b: MatRef<f64>,
    c: MatRef<f64>,
    opts: &SylvesterOptions,
) -> Result<Mat<f64>, RiccatiError> {
    let n = check_square(a, "A")?;
    let m = check_square(b, "B")?;
    check_shape(c, "C", n, m)?;
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    check_finite(c, "C")?;
    if n == 0 || m == 0 {
        return Ok(Mat::zeros(n, m));
    }
    let par = opts.parallelism.par(n.max(m));
    match opts.method {
        SylvesterMethod::BartelsStewart => bartels_stewart::sylvester_bs(a, b, c, par),
        SylvesterMethod::Sign => sylvester_sign::sylvester_sign(a, b, c, par),
    }
}

fn symmetrise_if(q: MatRef<f64>, x: Mat<f64>) -> Mat<f64> {
    if plumb_dense::asymmetry(q) == 0.0 {
        plumb_dense::symmetrise(&x)
    } else {
        x
    }
}

/// Solves the Sylvester equation `A X + X B + C = 0` (A n x n, B m x m, C n x m).
///
/// The solution is unique when `lambda_i(A) + lambda_j(B) != 0` for all i, j.
pub fn sylvester(a: MatRef<f64>, b: MatRef<f64>, c: MatRef<f64>) -> Result<Mat<f64>, RiccatiError> {
    let n = check_square(a, "A")?;
    let m = check_square(b, "B")?;
    check_shape(c, "C", n, m)?;
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    check_finite(c, "C")?;
    if n == 0 || m == 0 {
        return Ok(Mat::zeros(n, m));
    }
    bartels_stewart::sylvester_bs(a, b, c, Parallelism::Auto.par(n.max(m)))
}

/// Solves `S Y + Y T = F` for S (n x n) and T (m x m) already upper quasi-triangular (real
/// Schur forms, 2x2 diagonal blocks for complex pairs): the back substitution of
/// Bartels-Stewart without the Schur factorisations (LAPACK dtrsyl), O(n m (n + m)), its
/// block updates run with `parallelism`.
///
/// Errors when an eigenvalue of S and one of -T (nearly) coincide, or on bad shapes.
pub fn sylvester_quasi_triangular(
    s: MatRef<f64>,
    t: MatRef<f64>,
    f: MatRef<f64>,
    parallelism: Parallelism,
) -> Result<Mat<f64>, RiccatiError> {
    let n = check_square(s, "S")?;
    let m = check_square(t, "T")?;
    check_shape(f, "F", n, m)?;
    check_finite(s, "S")?;
    check_finite(t, "T")?;
    check_finite(f, "F")?;
    let mut y = f.to_owned();
    if n > 0 && m > 0 {
        bartels_stewart::solve_upper(s, t, &mut y, parallelism.par(n.max(m)))?;
    }
    Ok(y)
}

pub(crate) fn lyap_unchecked(
    a: MatRef<f64>,
    q: MatRef<f64>,
    par: Par,
) -> Result<Mat<f64>, RiccatiError> {
    if a.nrows() == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let x = bartels_stewart::lyap_bs(a, q, par)?;
    Ok(symmetrise_if(q, x))
}

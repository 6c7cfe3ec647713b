//! The standard assumptions of H-infinity and H2 synthesis (Zhou, Doyle and Glover 1996,
//! sec. 14.1 and 17.1), checked on the normalised plant (`D12 = [0; I]`, `D21 = [0 I]`):
//!
//! - (A1) (A, B2) stabilisable and (C2, A) detectable: Popov-Belevitch-Hautus rank test
//!   `[A - lambda I, B2]` full row rank (resp. `[A - lambda I; C2]` full column rank) at every
//!   eigenvalue of A with Re >= 0;
//! - (A2) D12 full column rank, D21 full row rank (checked by the normalisation);
//! - (A3) `[A - jwI, B2; C1, D12]` full column rank for all w. With `D12 = [0; I]` and
//!   `C1 = [C1a; C1b]` this holds iff `(A - B2 C1b, C1a)` has no unobservable mode on the
//!   imaginary axis (eliminate `u = -C1b x`), which is tested by PBH on the eigenvalues of
//!   `A - B2 C1b` that lie on the axis;
//! - (A4) dually `[A - jwI, B1; C2, D21]` full row rank for all w iff `(A - B1b C2, B1a)` has
//!   no uncontrollable mode on the axis, `B1 = [B1a B1b]`.

use faer::{c64, Mat};

use faer::Par;
use plumb_dense::{cols, fro, hcat, mul, rows, sigma_min as sigma_min_c};

use crate::linalg::eigenvalues;
use crate::normalise::Normalised;
use crate::SynthesisError;

/// PBH tolerance: sigma_min([A - lambda I, B]) / ||[A B]||_F below it is rank deficient.
pub(crate) const PBH_TOL: f64 = 1e-9;
/// An eigenvalue is "on the imaginary axis" when |Re| <= AXIS_TOL * max(1, |lambda|, ||A||)
/// for the axis conditions, and "unstable" when Re >= -AXIS_TOL * max(1, ||A||).
pub(crate) const AXIS_TOL: f64 = 1e-8;

fn complex_shift(a: &Mat<f64>, lambda: c64) -> Mat<c64> {
    let n = a.nrows();
    Mat::from_fn(n, n, |i, j| {
        let v = c64::new(a[(i, j)], 0.0);
        if i == j {
            v - lambda
        } else {
            v
        }
    })
}

fn to_c(a: &Mat<f64>) -> Mat<c64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c64::new(a[(i, j)], 0.0))
}

fn hcat_c(a: &Mat<c64>, b: &Mat<c64>) -> Mat<c64> {
    let na = a.ncols();
    Mat::from_fn(a.nrows(), na + b.ncols(), |i, j| {
        if j < na {
            a[(i, j)]
        } else {
            b[(i, j - na)]
        }
    })
}

/// Smallest relative singular value of `[A - lambda I, B]` (controllability of lambda).
fn pbh_control(a: &Mat<f64>, b: &Mat<f64>, lambda: c64, par: Par) -> Result<f64, SynthesisError> {
    let m = hcat_c(&complex_shift(a, lambda), &to_c(b));
    let scale = fro(hcat(a, b)).max(f64::MIN_POSITIVE);
    Ok(sigma_min_c(&m, par)? / scale)
}

/// Eigenvalues of `a` that fail the PBH controllability test with `b`, filtered by `select`.
fn uncontrollable(
    a: &Mat<f64>,
    b: &Mat<f64>,
    select: impl Fn(c64, f64) -> bool,
    par: Par,
) -> Result<Option<(c64, f64)>, SynthesisError> {
    let na = fro(a).max(1.0);
    for lambda in eigenvalues(a, par)? {
        if !select(lambda, na) {
            continue;
        }
        let sigma = if b.ncols() == 0 {
            0.0
        } else {
            pbh_control(a, b, lambda, par)?
        };
        if sigma <= PBH_TOL {
            return Ok(Some((lambda, sigma)));
        }
    }
    Ok(None)
}

fn unstable(lambda: c64, na: f64) -> bool {
    lambda.re >= -AXIS_TOL * na
}

fn on_axis(lambda: c64, na: f64) -> bool {
    lambda.re.abs() <= AXIS_TOL * na.max(lambda.norm())
}

/// (A1a): (A, B2) stabilisable.
pub(crate) fn check_stabilisable(
    a: &Mat<f64>,
    b2: &Mat<f64>,
    par: Par,
) -> Result<(), SynthesisError> {
    if let Some((l, sigma)) = uncontrollable(a, b2, unstable, par)? {
        return Err(SynthesisError::NotStabilisable {
            re: l.re,
            im: l.im,
            sigma,
        });
    }
    Ok(())
}

/// (A1b): (C2, A) detectable (PBH on the dual pair).
pub(crate) fn check_detectable(
    a: &Mat<f64>,
    c2: &Mat<f64>,
    par: Par,
) -> Result<(), SynthesisError> {
    let at = a.transpose().to_owned();
    let ct = c2.transpose().to_owned();
    if let Some((l, sigma)) = uncontrollable(&at, &ct, unstable, par)? {
        return Err(SynthesisError::NotDetectable {
            re: l.re,
            im: l.im,
            sigma,
        });
    }
    Ok(())
}

/// (A3) on the normalised plant.
pub(crate) fn check_control_axis(n: &Normalised) -> Result<(), SynthesisError> {
    control_axis(&n.a, &n.b2, &n.c1, n.par)
}

/// (A3) for `D12 = [0; I]` (nu = columns of `b2`).
pub(crate) fn control_axis(
    a: &Mat<f64>,
    b2: &Mat<f64>,
    c1: &Mat<f64>,
    par: Par,
) -> Result<(), SynthesisError> {
    let (nz, nu) = (c1.nrows(), b2.ncols());
    let c1a = rows(c1, 0, nz - nu);
    let c1b = rows(c1, nz - nu, nu);
    let ac = a - mul(b2, &c1b, par);
    let at = ac.transpose().to_owned();
    let ct = c1a.transpose().to_owned();
    if let Some((l, _)) = uncontrollable(&at, &ct, on_axis, par)? {
        return Err(SynthesisError::ControlAxisZero {
            frequency: l.im.abs(),
        });
    }
    Ok(())
}

/// (A4) on the normalised plant.
pub(crate) fn check_measurement_axis(n: &Normalised) -> Result<(), SynthesisError> {
    let par = n.par;
    let (nw, ny) = (n.nw(), n.ny());
    let b1a = cols(&n.b1, 0, nw - ny);
    let b1b = cols(&n.b1, nw - ny, ny);
    let ao = &n.a - mul(&b1b, &n.c2, par);
    if let Some((l, _)) = uncontrollable(&ao, &b1a, on_axis, par)? {
        return Err(SynthesisError::MeasurementAxisZero {
            frequency: l.im.abs(),
        });
    }
    Ok(())
}

/// All four assumptions, in the order (A1a), (A1b), (A3), (A4) ((A2) is checked by the
/// normalisation).
pub(crate) fn check_all(n: &Normalised) -> Result<(), SynthesisError> {
    check_stabilisable(&n.a, &n.b2, n.par)?;
    check_detectable(&n.a, &n.c2, n.par)?;
    check_control_axis(n)?;
    check_measurement_axis(n)?;
    Ok(())
}

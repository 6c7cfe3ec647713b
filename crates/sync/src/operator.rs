//! The drift operator T and the coupling matrix I + alpha T (the seed's eq. 3-4).

use faer::Mat;
use plumb_dense::{check_shape, mul, singular_values, Parallelism};

use crate::SyncError;

/// The drift operator T of the seed's eq. 3 for `n` stories: lower bidiagonal, ones on the
/// diagonal and -1 below, so (T q)_j = q_j - q_{j-1} with q_0 = 0 (the ground). Note the seed
/// prints the transpose under its eq. 5; eq. 3 is the right one (docs/SEED.md).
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

/// The coupling weight alpha of E_c = (I + alpha T) e (the seed's eq. 4).
#[derive(Debug, Clone, PartialEq)]
pub enum Alpha {
    /// alpha I (the seed's example: alpha = 1; alpha = 0 gives E_c = e).
    Scalar(f64),
    /// diag(alpha_1 .. alpha_n), one value per story.
    PerStory(Vec<f64>),
    /// A full n x n matrix.
    Matrix(Mat<f64>),
}

impl Alpha {
    /// The n x n matrix of this alpha.
    pub fn matrix(&self, n: usize) -> Result<Mat<f64>, SyncError> {
        let m = match self {
            Alpha::Scalar(a) => Mat::from_fn(n, n, |i, j| if i == j { *a } else { 0.0 }),
            Alpha::PerStory(v) => {
                if v.len() != n {
                    return Err(SyncError::Length {
                        what: "alpha per story",
                        expected: n,
                        found: v.len(),
                    });
                }
                Mat::from_fn(n, n, |i, j| if i == j { v[i] } else { 0.0 })
            }
            Alpha::Matrix(m) => {
                check_shape(m, "alpha matrix", n, n)?;
                m.clone()
            }
        };
        for j in 0..n {
            for i in 0..n {
                if !m[(i, j)].is_finite() {
                    return Err(SyncError::NonFinite { what: "alpha" });
                }
            }
        }
        Ok(m)
    }
}

/// Largest 2-norm condition number of I + alpha T accepted by plumb (the one rule for "is
/// I + alpha T singular": past it, E_c = (I + alpha T) e loses about 12 of its 16 digits
/// when inverted).
pub const MAX_COUPLING_CONDITION: f64 = 1e12;

/// The 2-norm condition number sigma_max / sigma_min of I + alpha T (infinite when singular).
pub fn coupling_condition(n: usize, alpha: &Alpha) -> Result<f64, SyncError> {
    let c = coupling_unchecked(n, alpha)?;
    condition(&c)
}

/// The coupling check of plumb: the condition number of I + alpha T for `n` stories, or
/// [`SyncError::Singular`] when it exceeds [`MAX_COUPLING_CONDITION`] (or is NaN). Config
/// validation and [`coupling_matrix`] both decide with it.
pub fn check_coupling(n: usize, alpha: &Alpha) -> Result<f64, SyncError> {
    let c = coupling_unchecked(n, alpha)?;
    check_condition(&c)
}

fn check_condition(c: &Mat<f64>) -> Result<f64, SyncError> {
    let cond = condition(c)?;
    if cond.is_nan() || cond > MAX_COUPLING_CONDITION {
        return Err(SyncError::Singular { condition: cond });
    }
    Ok(cond)
}

fn condition(c: &Mat<f64>) -> Result<f64, SyncError> {
    let par = Parallelism::Auto.par(c.nrows());
    let s = singular_values(c, par).map_err(|e| SyncError::Numerical {
        what: "singular values of I + alpha T",
        detail: e.to_string(),
    })?;
    let smax = s.first().copied().unwrap_or(0.0);
    let smin = s.last().copied().unwrap_or(0.0);
    Ok(if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    })
}

fn coupling_unchecked(n: usize, alpha: &Alpha) -> Result<Mat<f64>, SyncError> {
    if n == 0 {
        return Err(SyncError::Empty {
            what: "number of stories",
        });
    }
    let a = alpha.matrix(n)?;
    let t = drift_operator(n);
    let at = mul(&a, &t, Parallelism::Auto.par(n));
    Ok(Mat::from_fn(n, n, |i, j| {
        at[(i, j)] + if i == j { 1.0 } else { 0.0 }
    }))
}

/// The coupling matrix I + alpha T of E_c = (I + alpha T) e, checked invertible by
/// [`check_coupling`]'s rule.
/// With scalar alpha it is singular exactly at alpha = -1.
///
/// ```
/// use plumb_sync::{check_coupling, coupling_matrix, Alpha};
///
/// // alpha = 1 on 3 stories: (I + T) q = [2 q1, 2 q2 - q1, 2 q3 - q2]
/// let c = coupling_matrix(3, &Alpha::Scalar(1.0))?;
/// assert_eq!((c[(0, 0)], c[(1, 0)], c[(1, 1)], c[(2, 0)]), (2.0, -1.0, 2.0, 0.0));
/// // singular at alpha = -1; at -0.5 it is (I + S) / 2, S the shift below the diagonal,
/// // whose singular values are cos(k pi / (2 n + 1)), k = 1..n: a condition number of
/// // cos(2 t) / sin(t), t = pi / (4 n + 2), about 52 on 40 stories
/// assert!(coupling_matrix(5, &Alpha::Scalar(-1.0)).is_err());
/// let t = std::f64::consts::PI / 162.0;
/// let exact = (2.0 * t).cos() / t.sin();
/// assert!((check_coupling(40, &Alpha::Scalar(-0.5))? - exact).abs() < 1e-9 * exact);
/// # Ok::<(), plumb_sync::SyncError>(())
/// ```
pub fn coupling_matrix(n: usize, alpha: &Alpha) -> Result<Mat<f64>, SyncError> {
    let c = coupling_unchecked(n, alpha)?;
    check_condition(&c)?;
    Ok(c)
}

/// The coupled error E_c = (I + alpha T) e of one error vector (the seed's eq. 4).
pub fn coupled_error(e: &[f64], alpha: &Alpha) -> Result<Vec<f64>, SyncError> {
    if e.iter().any(|v| !v.is_finite()) {
        return Err(SyncError::NonFinite {
            what: "error vector",
        });
    }
    let c = coupling_matrix(e.len(), alpha)?;
    Ok((0..e.len())
        .map(|i| (0..e.len()).map(|j| c[(i, j)] * e[j]).sum())
        .collect())
}

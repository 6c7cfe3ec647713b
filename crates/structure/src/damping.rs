//! The damping rules shared by [`crate::ShearBuilding`] and [`crate::Building`]: one
//! implementation of [`Damping`] over any mass and stiffness matrices.

use faer::Mat;

use plumb_dense::{check_finite, check_shape, max_abs, mul, symmetrise, Parallelism};

use crate::la::{check_list, check_symmetric, sym_eigen};
use crate::StructureError;

/// How the damping matrix C of a [`crate::ShearBuilding`] or a [`crate::Building`] is made.
///
/// Modes are numbered from 1 (the fundamental mode) in ascending frequency.
#[derive(Debug, Clone, PartialEq)]
pub enum Damping {
    /// No damping: C = 0.
    None,
    /// An explicit symmetric positive semidefinite C (N s/m), floor 1 first.
    Matrix(Mat<f64>),
    /// Rayleigh damping C = a0 M + a1 K with ratio `ratio_i` in mode `mode_i` and `ratio_j`
    /// in mode `mode_j` (Chopra, *Dynamics of Structures*, 4th ed., section 11.4.1, eq. 11.4.5:
    /// zeta_n = a0 / (2 w_n) + a1 w_n / 2).
    Rayleigh {
        ratio_i: f64,
        mode_i: usize,
        ratio_j: f64,
        mode_j: usize,
    },
    /// Modal damping, one ratio per mode, or a single ratio for all modes:
    /// C = M Phi diag(2 zeta_n w_n) Phi' M with mass-normalised Phi
    /// (Chopra, section 11.5, eq. 11.5.6).
    Modal(Vec<f64>),
}

/// Modes and frequencies of (K, M), computed only when a rule needs them.
pub(crate) type Eigen = (Vec<f64>, Mat<f64>);

/// The damping matrix `d` produces for (M, K); `eigen` gives the frequencies (rad/s,
/// ascending) and mass-normalised shapes when the rule needs them.
pub(crate) fn damping_matrix(
    m: &Mat<f64>,
    k: &Mat<f64>,
    d: &Damping,
    eigen: impl Fn() -> Result<Eigen, StructureError>,
) -> Result<Mat<f64>, StructureError> {
    let n = m.nrows();
    let c = match d {
        Damping::None => Mat::zeros(n, n),
        Damping::Matrix(c) => {
            check_shape(c.as_ref(), "C", n, n)?;
            check_finite(c.as_ref(), "C")?;
            check_symmetric(c.as_ref(), "C")?;
            symmetrise(c.as_ref())
        }
        Damping::Rayleigh {
            ratio_i,
            mode_i,
            ratio_j,
            mode_j,
        } => {
            let (a0, a1) =
                rayleigh_coefficients(n, *ratio_i, *mode_i, *ratio_j, *mode_j, || Ok(eigen()?.0))?;
            Mat::from_fn(n, n, |r, s| a0 * m[(r, s)] + a1 * k[(r, s)])
        }
        Damping::Modal(ratios) => modal_damping(m, ratios, eigen)?,
    };
    check_psd(&c, "C")?;
    Ok(c)
}

/// Rayleigh coefficients (a0 in 1/s, a1 in s) of C = a0 M + a1 K giving ratio `zi` in mode
/// `i` and `zj` in mode `j` (1-based) of a model with `n` modes: a1 = 2 (zj wj - zi wi) /
/// (wj^2 - wi^2), a0 = 2 wi wj (zi wj - zj wi) / (wj^2 - wi^2) (Chopra, *Dynamics of
/// Structures*, eq. 11.4.9 generalised to two ratios).
pub(crate) fn rayleigh_coefficients(
    n: usize,
    zi: f64,
    i: usize,
    zj: f64,
    j: usize,
    frequencies: impl FnOnce() -> Result<Vec<f64>, StructureError>,
) -> Result<(f64, f64), StructureError> {
    check_list(&[zi, zj], "Rayleigh ratios")?;
    for (idx, z) in [zi, zj].into_iter().enumerate() {
        if z < 0.0 {
            return Err(StructureError::Negative {
                what: "Rayleigh ratios",
                index: idx + 1,
                value: z,
            });
        }
    }
    for mode in [i, j] {
        if mode == 0 || mode > n {
            return Err(StructureError::Mode {
                what: "Rayleigh damping",
                mode,
                nmodes: n,
            });
        }
    }
    if i == j {
        return Err(StructureError::SameModes { mode: i });
    }
    let w = frequencies()?;
    let (wi, wj) = (w[i - 1], w[j - 1]);
    let den = wj * wj - wi * wi;
    if den.abs() <= 1e-12 * wj * wj.max(wi * wi) {
        return Err(StructureError::Numerical {
            what: "Rayleigh damping",
            detail: format!("modes {i} and {j} have the same frequency"),
        });
    }
    let a1 = 2.0 * (zj * wj - zi * wi) / den;
    let a0 = 2.0 * wi * wj * (zi * wj - zj * wi) / den;
    Ok((a0, a1))
}

/// Modal damping C = M Phi diag(2 zeta_n w_n) Phi' M with mass-normalised Phi (Chopra,
/// section 11.5, eq. 11.5.6); one ratio per mode or one for all.
fn modal_damping(
    m: &Mat<f64>,
    ratios: &[f64],
    eigen: impl Fn() -> Result<Eigen, StructureError>,
) -> Result<Mat<f64>, StructureError> {
    let n = m.nrows();
    if ratios.len() != 1 && ratios.len() != n {
        return Err(StructureError::Length {
            what: "modal damping ratios (1 or one per mode)",
            expected: n,
            found: ratios.len(),
        });
    }
    check_list(ratios, "modal damping ratios")?;
    for (i, &z) in ratios.iter().enumerate() {
        if z < 0.0 {
            return Err(StructureError::Negative {
                what: "modal damping ratios",
                index: i + 1,
                value: z,
            });
        }
    }
    let (w, phi) = eigen()?;
    // M Phi, then C = (M Phi) diag(2 zeta w) (M Phi)'.
    let mphi = mul(m, &phi, Parallelism::Auto.par(m.nrows()));
    let d: Vec<f64> = (0..n)
        .map(|r| 2.0 * ratios[if ratios.len() == 1 { 0 } else { r }] * w[r])
        .collect();
    let c = Mat::from_fn(n, n, |r, s| {
        (0..n).map(|p| mphi[(r, p)] * d[p] * mphi[(s, p)]).sum()
    });
    Ok(symmetrise(c.as_ref()))
}

/// Rejects a symmetric matrix with an eigenvalue below `-1e-12 max|lambda|`.
pub(crate) fn check_psd(c: &Mat<f64>, what: &'static str) -> Result<(), StructureError> {
    if max_abs(c.as_ref()) == 0.0 {
        return Ok(());
    }
    let (lam, _) = sym_eigen(c.as_ref(), "damping check")?;
    let lmax = lam.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let lmin = lam[0];
    if lmin < -1e-12 * lmax {
        return Err(StructureError::NotPositiveSemidefinite {
            what,
            min_eigenvalue: lmin,
        });
    }
    Ok(())
}

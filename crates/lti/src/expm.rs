//! The matrix exponential by scaling and squaring.
//!
//! N. J. Higham, "The scaling and squaring method for the matrix exponential revisited",
//! SIAM J. Matrix Anal. Appl. 26(4):1179-1193, 2005, Algorithm 2.3: with `theta_m` the
//! largest 1-norm for which the degree-m diagonal Pade approximant r_m meets unit roundoff
//! (Table 2.3), use r_3, r_5, r_7 or r_9 when `||A||_1 <= theta_m`; otherwise scale
//! `A / 2^s` with `s = ceil(log2(||A||_1 / theta_13))`, apply r_13 (evaluated as in eq. 2.2
//! with six matrix products) and square s times.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

use crate::statespace::check_finite;
use crate::util::{all_finite, norm1};
use crate::LtiError;

/// Table 2.3 of Higham (2005): theta_m for m = 3, 5, 7, 9, 13 (IEEE double).
const THETA: [(usize, f64); 5] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068e0),
    (13, 5.371_920_351_148_152e0),
];

/// Coefficients b_0..b_m of the numerator p_m(x) = sum b_j x^j of the [m/m] Pade
/// approximant of e^x (the denominator is p_m(-x)); Higham (2005), eq. 2.1.
fn pade_coefficients(m: usize) -> &'static [f64] {
    match m {
        3 => &[120.0, 60.0, 12.0, 1.0],
        5 => &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
        7 => &[
            17_297_280.0,
            8_648_640.0,
            1_995_840.0,
            277_200.0,
            25_200.0,
            1_512.0,
            56.0,
            1.0,
        ],
        9 => &[
            17_643_225_600.0,
            8_821_612_800.0,
            2_075_673_600.0,
            302_702_400.0,
            30_270_240.0,
            2_162_160.0,
            110_880.0,
            3_960.0,
            90.0,
            1.0,
        ],
        _ => &[
            64_764_752_532_480_000.0,
            32_382_376_266_240_000.0,
            7_771_770_303_897_600.0,
            1_187_353_796_428_800.0,
            129_060_195_264_000.0,
            10_559_470_521_600.0,
            670_442_572_800.0,
            33_522_128_640.0,
            1_323_241_920.0,
            40_840_800.0,
            960_960.0,
            16_380.0,
            182.0,
            1.0,
        ],
    }
}

/// `sum_k c_k M_k` for matrices of equal shape.
fn lincomb(n: usize, terms: &[(f64, MatRef<'_, f64>)]) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| terms.iter().map(|(c, m)| c * m[(i, j)]).sum())
}

/// The matrix exponential e^A of a square matrix (Higham 2005, Algorithm 2.3).
///
/// Errors on a non-square or non-finite A, and when the result overflows.
pub fn expm(a: MatRef<'_, f64>) -> Result<Mat<f64>, LtiError> {
    let n = a.nrows();
    let owned = a.to_owned();
    crate::statespace::check_shape(&owned, "expm argument", n, n)?;
    check_finite(&owned, "expm argument")?;
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let norm = norm1(a);
    let eye = Mat::<f64>::identity(n, n);

    // Low degrees: no scaling needed.
    for &(m, theta) in &THETA[..4] {
        if norm <= theta {
            return pade_low(a, m, &eye);
        }
    }

    // Degree 13 with scaling.
    let theta13 = THETA[4].1;
    let s = ((norm / theta13).log2().ceil()).max(0.0);
    if s > 1100.0 {
        return Err(LtiError::Numerical {
            what: "expm",
            detail: format!("1-norm {norm:e} too large: e^A overflows"),
        });
    }
    let s = s as i32;
    let scale = 2f64.powi(-s);
    let a1 = Mat::from_fn(n, n, |i, j| a[(i, j)] * scale);
    let b = pade_coefficients(13);
    let a2 = &a1 * &a1;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_inner = lincomb(
        n,
        &[
            (b[13], a6.as_ref()),
            (b[11], a4.as_ref()),
            (b[9], a2.as_ref()),
        ],
    );
    let u_tail = lincomb(
        n,
        &[
            (b[7], a6.as_ref()),
            (b[5], a4.as_ref()),
            (b[3], a2.as_ref()),
            (b[1], eye.as_ref()),
        ],
    );
    let u_sum = &(&a6 * &u_inner) + &u_tail;
    let u = &a1 * &u_sum;
    let v_inner = lincomb(
        n,
        &[
            (b[12], a6.as_ref()),
            (b[10], a4.as_ref()),
            (b[8], a2.as_ref()),
        ],
    );
    let v_tail = lincomb(
        n,
        &[
            (b[6], a6.as_ref()),
            (b[4], a4.as_ref()),
            (b[2], a2.as_ref()),
            (b[0], eye.as_ref()),
        ],
    );
    let v = &(&a6 * &v_inner) + &v_tail;
    let mut r = solve_pade(&u, &v)?;
    for _ in 0..s {
        r = &r * &r;
    }
    finish(r)
}

/// r_m(A) for m in {3, 5, 7, 9} (Higham 2005, eq. 2.1, even/odd splitting).
fn pade_low(a: MatRef<'_, f64>, m: usize, eye: &Mat<f64>) -> Result<Mat<f64>, LtiError> {
    let n = a.nrows();
    let b = pade_coefficients(m);
    let a2 = a * a;
    // Even powers I, A^2, A^4, ... up to A^(m-1).
    let mut powers = vec![eye.clone(), a2.clone()];
    while powers.len() < m.div_ceil(2) {
        let next = powers.last().expect("non-empty") * &a2;
        powers.push(next);
    }
    let odd: Vec<(f64, MatRef<'_, f64>)> = powers
        .iter()
        .enumerate()
        .map(|(k, p)| (b[2 * k + 1], p.as_ref()))
        .collect();
    let even: Vec<(f64, MatRef<'_, f64>)> = powers
        .iter()
        .enumerate()
        .map(|(k, p)| (b[2 * k], p.as_ref()))
        .collect();
    let u = a * lincomb(n, &odd);
    let v = lincomb(n, &even);
    finish(solve_pade(&u, &v)?)
}

/// Solves (V - U) R = (V + U).
fn solve_pade(u: &Mat<f64>, v: &Mat<f64>) -> Result<Mat<f64>, LtiError> {
    let p = v + u;
    let q = v - u;
    let r = q.partial_piv_lu().solve(&p);
    if !all_finite(r.as_ref()) {
        return Err(LtiError::Numerical {
            what: "expm",
            detail: "Pade denominator q_m(A) is singular".into(),
        });
    }
    Ok(r)
}

fn finish(r: Mat<f64>) -> Result<Mat<f64>, LtiError> {
    if all_finite(r.as_ref()) {
        Ok(r)
    } else {
        Err(LtiError::Numerical {
            what: "expm",
            detail: "the exponential overflows".into(),
        })
    }
}

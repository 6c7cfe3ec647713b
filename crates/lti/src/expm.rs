//! The matrix exponential by scaling and squaring.
//!
//! A. H. Al-Mohy, N. J. Higham, "A new scaling and squaring algorithm for the matrix
//! exponential", SIAM J. Matrix Anal. Appl. 31(3):970-989, 2009, Algorithm 6.1: the degree m of
//! the diagonal Pade approximant r_m and the scaling 2^-s are chosen from
//! `d_k = ||A^k||_1^{1/k}` (k = 4, 6, 8, 10) instead of `||A||_1` (Higham 2005, Algorithm 2.3),
//! which avoids the overscaling, and the loss of accuracy in the squaring phase, that `||A||_1`
//! causes for strongly non-normal matrices (a stiff closed loop with a badly scaled
//! controller realisation is one); `ell(A, m)` adds squarings only where the backward-error
//! bound of `|A|` says they are needed (eq. 5.1 and sec. 5). theta_m are those of Higham,
//! "The scaling and squaring method for the matrix exponential revisited", SIAM J. Matrix Anal.
//! Appl. 26(4):1179-1193, 2005, Table 2.3; r_13 is evaluated as in its eq. 2.2 (six products).
//!
//! A is not balanced first: on the stiff seed closed loop (benches, `lsim_seed`) balancing
//! doubled the error against a 60-digit reference (1.2e-8 against 6.5e-9, both at the
//! problem's own conditioning: a half-ulp perturbation of the data moves the result by 3e-9 to
//! 8e-9).
//!
//! The 1-norms of the powers not formed anyway (`A^6` early, `A^8`, `A^10`) are exact from
//! explicit products up to order 48 and beyond that estimated from matrix-vector products (Hager 1984,
//! "Condition estimates", SIAM J. Sci. Stat. Comput. 5; Higham 1988, ACM TOMS 14, Algorithm 4.1,
//! the estimator of LAPACK `dlacon`); `||(|A|)^{2m+1}||_1` is exact from products with the
//! vector of ones, since the matrix is nonnegative, one sequence of at most 27 serving every
//! degree.

use faer::{Mat, MatRef, Par};
use plumb_dense::{all_finite, check_finite, check_square, mul, norm1, Lu, Parallelism};

use crate::LtiError;

/// Table 2.3 of Higham (2005): theta_m for m = 3, 5, 7, 9, 13 (IEEE double).
const THETA: [(usize, f64); 5] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068e0),
    (13, 5.371_920_351_148_152e0),
];

/// `1 / |c_{2m+1}| = (2m)! (2m+1)! / (m!)^2`, the reciprocal of the leading coefficient of the
/// Pade backward-error series (Al-Mohy and Higham 2009, eq. 5.1), for m = 3, 5, 7, 9, 13.
fn c_recip(m: usize) -> f64 {
    match m {
        3 => 100_800.0,
        5 => 10_059_033_600.0,
        7 => 4_487_938_430_976_000.0,
        9 => 5.914_384_781_877_412e21,
        _ => 1.132_507_756_060_211_1e35,
    }
}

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

/// The matrix exponential e^A of a square matrix (Al-Mohy and Higham 2009, Algorithm 6.1).
///
/// Errors on a non-square or non-finite A, and when the result overflows.
pub fn expm(a: MatRef<'_, f64>) -> Result<Mat<f64>, LtiError> {
    expm_par(a, Parallelism::Auto.par(a.nrows()))
}

/// [`expm`] with the parallelism of its products and solve.
pub(crate) fn expm_par(a: MatRef<'_, f64>, par: Par) -> Result<Mat<f64>, LtiError> {
    let n = check_square(a, "expm argument")?;
    check_finite(a, "expm argument")?;
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    expm_al_mohy_higham(a, par)
}

/// Up to this order the 1-norms of matrix powers are computed exactly from the explicit
/// products (cheaper than the estimator's vector sweeps at these sizes, and exact).
const EXACT_NORM_MAX_N: usize = 48;

/// `||B_1 B_2 ... B_k||_1`: exact for small orders, else estimated ([`normest_product`]).
fn product_norm(factors: &[MatRef<'_, f64>], par: Par) -> f64 {
    if factors[0].nrows() <= EXACT_NORM_MAX_N {
        let mut p = factors[0].to_owned();
        for f in &factors[1..] {
            p = mul(&p, *f, par);
        }
        norm1(&p)
    } else {
        normest_product(factors, par)
    }
}

/// `||B_1 B_2 ... B_k||_1` estimated from products with vectors (Hager 1984; Higham 1988,
/// Algorithm 4.1): a lower bound, exact in most cases after two or three sweeps.
fn normest_product(factors: &[MatRef<'_, f64>], par: Par) -> f64 {
    let n = factors[0].nrows();
    let apply = |x: &Mat<f64>| {
        let mut y = x.clone();
        for f in factors.iter().rev() {
            y = mul(*f, &y, par);
        }
        y
    };
    let apply_t = |x: &Mat<f64>| {
        let mut y = x.clone();
        for f in factors {
            y = mul(f.transpose(), &y, par);
        }
        y
    };
    let col_norm1 = |y: &Mat<f64>| (0..n).map(|i| y[(i, 0)].abs()).sum::<f64>();
    let mut x = Mat::from_fn(n, 1, |_, _| 1.0 / n as f64);
    let mut y = apply(&x);
    let mut est = col_norm1(&y);
    for _ in 0..5 {
        let xi = Mat::from_fn(n, 1, |i, _| if y[(i, 0)] >= 0.0 { 1.0 } else { -1.0 });
        let z = apply_t(&xi);
        let (j, zmax) = (0..n)
            .map(|i| (i, z[(i, 0)].abs()))
            .fold((0, -1.0), |b, c| if c.1 > b.1 { c } else { b });
        let ztx: f64 = (0..n).map(|i| z[(i, 0)] * x[(i, 0)]).sum();
        if zmax <= ztx {
            break;
        }
        x = Mat::from_fn(n, 1, |i, _| if i == j { 1.0 } else { 0.0 });
        y = apply(&x);
        let e = col_norm1(&y);
        if e <= est {
            break;
        }
        est = e;
    }
    // Higham's extra test vector, against the estimator's known worst cases.
    if n > 1 {
        let alt = Mat::from_fn(n, 1, |i, _| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            sign * (1.0 + i as f64 / (n - 1) as f64)
        });
        est = est.max(2.0 * col_norm1(&apply(&alt)) / (3.0 * n as f64));
    }
    est
}

/// `log2 ||(|A|)^k||_1` for growing k, for [`AbsPowerNorms::ell`]. `||B||_1 = max_j (B' 1)_j`
/// for the nonnegative `B = |A|^k`, so one sequence `v <- |A|' v` from the vector of ones gives
/// every k: the k = 2m + 1 that ell needs for m = 3, 5, 7, 9 and 13 are prefixes of one another,
/// and the scaled `2^-s A` of degree 13 shifts the norms exactly by powers of two. |A| is built
/// once per exponential and at most 27 products are made.
struct AbsPowerNorms {
    abs_a: Mat<f64>,
    /// `log2 ||A||_1` (-inf for A = 0).
    log2_norm_a: f64,
    par: Par,
    /// The last vector of the sequence, renormalised to max 1 (so that no power overflows).
    v: Vec<f64>,
    w: Vec<f64>,
    /// `log2 ||(|A|)^k||_1` for k = 1, 2, ... as far as computed; the sequence stops early at
    /// a zero power.
    log2_norms: Vec<f64>,
    zero_power: bool,
}

impl AbsPowerNorms {
    fn new(a: MatRef<'_, f64>, par: Par) -> Self {
        let n = a.nrows();
        Self {
            par,
            abs_a: Mat::from_fn(n, n, |i, j| a[(i, j)].abs()),
            log2_norm_a: norm1(a).log2(),
            v: vec![1.0; n],
            w: vec![0.0; n],
            log2_norms: Vec::new(),
            zero_power: false,
        }
    }

    /// `log2 ||(|A|)^k||_1`, k >= 1, or None when that power is zero.
    fn log2_norm(&mut self, k: usize) -> Option<f64> {
        let n = self.v.len();
        while self.log2_norms.len() < k && !self.zero_power {
            // w = |A|' v (faer's product for large orders; plain loops avoid its set-up
            // cost for small ones)
            if n <= EXACT_NORM_MAX_N {
                for (j, wj) in self.w.iter_mut().enumerate() {
                    *wj = self
                        .abs_a
                        .col(j)
                        .iter()
                        .zip(&self.v)
                        .map(|(x, y)| x * y)
                        .sum();
                }
            } else {
                let vm = MatRef::from_column_major_slice(&self.v, n, 1);
                let wm = mul(self.abs_a.transpose(), vm, self.par);
                for (i, wi) in self.w.iter_mut().enumerate() {
                    *wi = wm[(i, 0)];
                }
            }
            let top = self.w.iter().fold(0.0_f64, |acc, &x| acc.max(x));
            if top == 0.0 {
                self.zero_power = true;
                break;
            }
            let prev = self.log2_norms.last().copied().unwrap_or(0.0);
            self.log2_norms.push(prev + top.log2());
            for (vi, wi) in self.v.iter_mut().zip(&self.w) {
                *vi = wi / top;
            }
        }
        self.log2_norms.get(k - 1).copied()
    }

    /// `ell(2^-s A, m) = max(ceil(log2(alpha / u) / (2m)), 0)` with
    /// `alpha = |c_{2m+1}| ||(|B|)^{2m+1}||_1 / ||B||_1`, `B = 2^-s A` (Al-Mohy and Higham
    /// 2009, eq. 5.1 and Algorithm 6.1): the extra squarings the backward-error bound asks
    /// for.
    fn ell(&mut self, m: usize, s: i32) -> i32 {
        if self.log2_norm_a == f64::NEG_INFINITY {
            return 0;
        }
        let k = 2 * m + 1;
        let Some(log2_power) = self.log2_norm(k) else {
            return 0;
        };
        // log2(alpha / u), u = 2^-53; ||(|B|)^k|| = 2^(-s k) ||(|A|)^k||, ||B|| = 2^-s ||A||
        let s = f64::from(s);
        let log2_alpha_over_u =
            (log2_power - s * k as f64) - (self.log2_norm_a - s) - c_recip(m).log2() + 53.0;
        (log2_alpha_over_u / (2 * m) as f64).ceil().max(0.0) as i32
    }
}

/// Algorithm 6.1 of Al-Mohy and Higham (2009) (without its triangular-matrix refinement).
fn expm_al_mohy_higham(a: MatRef<'_, f64>, par: Par) -> Result<Mat<f64>, LtiError> {
    let n = a.nrows();
    let eye = Mat::<f64>::identity(n, n);
    let mut abs_powers = AbsPowerNorms::new(a, par);
    let a2 = mul(a, a, par);
    let d6_est = product_norm(&[a2.as_ref(), a2.as_ref(), a2.as_ref()], par).powf(1.0 / 6.0);
    let eta1 = product_norm(&[a2.as_ref(), a2.as_ref()], par)
        .powf(0.25)
        .max(d6_est);
    if eta1 <= THETA[0].1 && abs_powers.ell(3, 0) == 0 {
        return pade_low(a, 3, &[&eye, &a2], par);
    }
    let a4 = mul(&a2, &a2, par);
    let d4 = norm1(&a4).powf(0.25);
    let eta2 = d4.max(d6_est);
    if eta2 <= THETA[1].1 && abs_powers.ell(5, 0) == 0 {
        return pade_low(a, 5, &[&eye, &a2, &a4], par);
    }
    let a6 = mul(&a4, &a2, par);
    let d6 = norm1(&a6).powf(1.0 / 6.0);
    let d8 = product_norm(&[a4.as_ref(), a4.as_ref()], par).powf(0.125);
    let eta3 = d6.max(d8);
    if eta3 <= THETA[2].1 && abs_powers.ell(7, 0) == 0 {
        return pade_low(a, 7, &[&eye, &a2, &a4, &a6], par);
    }
    if eta3 <= THETA[3].1 && abs_powers.ell(9, 0) == 0 {
        let a8 = mul(&a4, &a4, par);
        return pade_low(a, 9, &[&eye, &a2, &a4, &a6, &a8], par);
    }
    let d10 = product_norm(&[a4.as_ref(), a6.as_ref()], par).powf(0.1);
    let eta5 = eta3.min(d8.max(d10));

    // Degree 13 with scaling.
    let theta13 = THETA[4].1;
    let s0 = (eta5 / theta13).log2().ceil().max(0.0);
    if s0.is_nan() || s0 > 1100.0 {
        return Err(LtiError::Numerical {
            what: "expm",
            detail: format!("||A^k||^(1/k) = {eta5:e} too large: e^A overflows"),
        });
    }
    let s0 = s0 as i32;
    let s = s0 + abs_powers.ell(13, s0);
    let scale = 2f64.powi(-s);
    let a1 = Mat::from_fn(n, n, |i, j| a[(i, j)] * scale);
    let a2 = Mat::from_fn(n, n, |i, j| a2[(i, j)] * scale * scale);
    let a4 = Mat::from_fn(n, n, |i, j| a4[(i, j)] * scale.powi(4));
    let a6 = Mat::from_fn(n, n, |i, j| a6[(i, j)] * scale.powi(6));
    let b = pade_coefficients(13);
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
    let u_sum = mul(&a6, &u_inner, par) + &u_tail;
    let u = mul(&a1, &u_sum, par);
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
    let v = mul(&a6, &v_inner, par) + &v_tail;
    let mut r = solve_pade(&u, &v, par)?;
    for _ in 0..s {
        r = mul(&r, &r, par);
    }
    finish(r)
}

/// r_m(A) for m in {3, 5, 7, 9} from the even powers I, A^2, ..., A^(m-1) (Higham 2005,
/// eq. 2.1, even/odd splitting).
fn pade_low(
    a: MatRef<'_, f64>,
    m: usize,
    even_powers: &[&Mat<f64>],
    par: Par,
) -> Result<Mat<f64>, LtiError> {
    let n = a.nrows();
    let b = pade_coefficients(m);
    let odd: Vec<(f64, MatRef<'_, f64>)> = even_powers
        .iter()
        .enumerate()
        .map(|(k, p)| (b[2 * k + 1], p.as_ref()))
        .collect();
    let even: Vec<(f64, MatRef<'_, f64>)> = even_powers
        .iter()
        .enumerate()
        .map(|(k, p)| (b[2 * k], p.as_ref()))
        .collect();
    let u = mul(a, lincomb(n, &odd), par);
    let v = lincomb(n, &even);
    finish(solve_pade(&u, &v, par)?)
}

/// Solves (V - U) R = (V + U).
fn solve_pade(u: &Mat<f64>, v: &Mat<f64>, par: Par) -> Result<Mat<f64>, LtiError> {
    let p = v + u;
    let q = v - u;
    let r = Lu::new(&q, par).solve(&p);
    if !all_finite(&r) {
        return Err(LtiError::Numerical {
            what: "expm",
            detail: "Pade denominator q_m(A) is singular".into(),
        });
    }
    Ok(r)
}

fn finish(r: Mat<f64>) -> Result<Mat<f64>, LtiError> {
    if all_finite(&r) {
        Ok(r)
    } else {
        Err(LtiError::Numerical {
            what: "expm",
            detail: "the exponential overflows".into(),
        })
    }
}

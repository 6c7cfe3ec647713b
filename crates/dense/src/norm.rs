//! Matrix norms.

use crate::AsRealMat;

/// Frobenius norm `sqrt(sum m_ij^2)`: one pass of plain squares (four independent sums,
/// vectorisable) where they can neither overflow nor lose digits to gradual underflow, else a
/// second pass on the entries divided by the largest modulus (the concern of LAPACK's dlassq,
/// met by max-scaling). NaN entries give NaN, infinite ones infinity.
///
/// Not faer's `norm_l2`: it keeps three differently scaled sums of every entry, and a unit-size
/// entry times its small scale (the root of the least normal number), squared, is subnormal,
/// which costs a microcode assist on x86 processors at each entry (measured:
/// benches/results/kernel-choices.md).
pub fn fro(m: impl AsRealMat) -> f64 {
    let m = m.as_mat_ref();
    // below this, squares of the largest entries may have lost digits to gradual underflow
    const LEAST_ACCURATE: f64 = f64::MIN_POSITIVE / f64::EPSILON;
    let s = sum_of_squares(m, |x| x);
    if s.is_nan() {
        return f64::NAN;
    }
    if s.is_finite() && s >= LEAST_ACCURATE {
        return s.sqrt();
    }
    let amax = max_abs(m);
    if amax == 0.0 || !amax.is_finite() {
        return amax;
    }
    // divided, not multiplied by 1 / amax, which overflows for a subnormal amax
    amax * sum_of_squares(m, |x| x / amax).sqrt()
}

/// `sum f(m_ij)^2`, column by column, contiguous columns in four independent sums.
#[inline(always)]
fn sum_of_squares(m: faer::MatRef<f64>, f: impl Fn(f64) -> f64) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut tail = 0.0;
    for j in 0..m.ncols() {
        match m.col(j).try_as_col_major() {
            Some(col) => {
                let col = col.as_slice();
                let split = col.len() / 4 * 4;
                for x in col[..split].chunks_exact(4) {
                    for l in 0..4 {
                        let v = f(x[l]);
                        acc[l] += v * v;
                    }
                }
                for &x in &col[split..] {
                    let v = f(x);
                    tail += v * v;
                }
            }
            None => {
                for i in 0..m.nrows() {
                    let v = f(m[(i, j)]);
                    tail += v * v;
                }
            }
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// 1-norm: the largest absolute column sum (0 for an empty matrix).
pub fn norm1(m: impl AsRealMat) -> f64 {
    let m = m.as_mat_ref();
    let mut best = 0.0f64;
    for j in 0..m.ncols() {
        let mut s = 0.0;
        for i in 0..m.nrows() {
            s += m[(i, j)].abs();
        }
        best = best.max(s);
    }
    best
}

/// Infinity norm: the largest absolute row sum (0 for an empty matrix).
pub fn norm_inf(m: impl AsRealMat) -> f64 {
    norm1(m.as_mat_ref().transpose())
}

/// The largest absolute entry (0 for an empty matrix).
pub fn max_abs(m: impl AsRealMat) -> f64 {
    let m = m.as_mat_ref();
    let mut best = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            best = best.max(m[(i, j)].abs());
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// Against the definition on ordinary entries, on entries whose squares overflow or
    /// underflow (the scaled pass: the same relative result at 1e+-200 as at 1), on a
    /// transposed (strided) view, an empty matrix, and with NaN / infinite entries.
    #[test]
    fn frobenius_norm_is_scale_safe() {
        let m = Mat::from_fn(7, 5, |i, j| ((i * 5 + j * 3) % 11) as f64 - 4.5);
        let exact = (0..7)
            .flat_map(|i| (0..5).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)] * m[(i, j)])
            .sum::<f64>()
            .sqrt();
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        assert!(rel(fro(&m), exact) < 4.0 * f64::EPSILON);
        assert!(rel(fro(m.transpose()), exact) < 4.0 * f64::EPSILON);
        for scale in [1e200, 1e-200, 1e-310] {
            let ms = Mat::from_fn(7, 5, |i, j| m[(i, j)] * scale);
            let r = fro(&ms) / scale;
            let tol = if scale < f64::MIN_POSITIVE {
                1e-3
            } else {
                8.0 * f64::EPSILON
            };
            assert!(rel(r, exact) < tol, "scale {scale:e}: {r} vs {exact}");
        }
        assert_eq!(fro(Mat::<f64>::zeros(0, 3)), 0.0);
        assert_eq!(fro(Mat::<f64>::zeros(4, 3)), 0.0);
        let mut bad = m.clone();
        bad[(2, 3)] = f64::NAN;
        assert!(fro(&bad).is_nan());
        bad[(2, 3)] = f64::INFINITY;
        assert_eq!(fro(&bad), f64::INFINITY);
    }
}

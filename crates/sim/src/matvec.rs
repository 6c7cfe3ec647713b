//! The dense matrix-vector product of the step loop, `y = A v` with A column-major and
//! contiguous, compiled twice: portable, and with AVX2 + FMA for x86-64 processors that have
//! them (chosen at run time, so the binary stays portable).
//!
//! Rows go in register blocks of 16 and 4: each block's accumulators stay in registers over all
//! columns (one load and one fused multiply-add per entry of A), instead of a column axpy that
//! loads and stores y once per column. At step-loop sizes (tens of states) this beats a call
//! into a general matrix-multiply routine, whose set-up costs about as much as the product
//! (measured in crates/sim/benches/lsim.rs).

/// Rows `i .. i + W` of `A v`.
#[inline(always)]
fn row_block<const W: usize, const FMA: bool>(
    a: &[f64],
    rows: usize,
    i: usize,
    v: &[f64],
) -> [f64; W] {
    let mut acc = [0.0; W];
    for (j, &vj) in v.iter().enumerate() {
        let col: &[f64; W] = a[j * rows + i..j * rows + i + W]
            .try_into()
            .expect("block inside the column");
        for t in 0..W {
            acc[t] = if FMA {
                col[t].mul_add(vj, acc[t])
            } else {
                acc[t] + col[t] * vj
            };
        }
    }
    acc
}

/// `y = A v`, A column-major with `y.len()` rows and `v.len()` columns.
#[inline(always)]
fn matvec_body<const FMA: bool>(y: &mut [f64], a: &[f64], v: &[f64]) {
    let rows = y.len();
    debug_assert_eq!(a.len(), rows * v.len());
    let mut i = 0;
    while i + 16 <= rows {
        y[i..i + 16].copy_from_slice(&row_block::<16, FMA>(a, rows, i, v));
        i += 16;
    }
    while i + 4 <= rows {
        y[i..i + 4].copy_from_slice(&row_block::<4, FMA>(a, rows, i, v));
        i += 4;
    }
    while i < rows {
        y[i] = row_block::<1, FMA>(a, rows, i, v)[0];
        i += 1;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn matvec_avx2_fma(y: &mut [f64], a: &[f64], v: &[f64]) {
    matvec_body::<true>(y, a, v)
}

/// `y = A v` for a column-major contiguous A (`y.len()` x `v.len()`).
pub(crate) fn matvec(y: &mut [f64], a: &[f64], v: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor has AVX2 and FMA (checked just above), the only
            // requirement of the target-feature function.
            unsafe { matvec_avx2_fma(y, a, v) };
            return;
        }
    }
    matvec_body::<false>(y, a, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_definition() {
        for (rows, cols) in [(1, 1), (3, 2), (7, 5), (20, 21), (37, 9)] {
            let a: Vec<f64> = (0..rows * cols).map(|k| (k as f64 * 0.37).sin()).collect();
            let v: Vec<f64> = (0..cols).map(|k| 1.0 / (k as f64 + 1.5)).collect();
            let mut y = vec![f64::NAN; rows];
            matvec(&mut y, &a, &v);
            let mut z = vec![f64::NAN; rows];
            matvec_body::<false>(&mut z, &a, &v);
            for i in 0..rows {
                let exact: f64 = (0..cols).map(|j| a[j * rows + i] * v[j]).sum();
                let scale = (0..cols)
                    .map(|j| (a[j * rows + i] * v[j]).abs())
                    .sum::<f64>();
                assert!((y[i] - exact).abs() <= 4.0 * f64::EPSILON * cols as f64 * scale);
                assert!((z[i] - exact).abs() <= 4.0 * f64::EPSILON * cols as f64 * scale);
            }
        }
    }
}

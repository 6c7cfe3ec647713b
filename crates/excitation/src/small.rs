//! Tiny dense linear algebra for the 2- and 4-state ground-motion filters (row-major n x n
//! `Vec<f64>`): products, the matrix exponential, Cholesky, a Lyapunov solve. The crate stays
//! free of a linear-algebra dependency.

pub(crate) type M = Vec<f64>;

pub(crate) fn zeros(n: usize) -> M {
    vec![0.0; n * n]
}

pub(crate) fn identity(n: usize) -> M {
    let mut m = zeros(n);
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m
}

pub(crate) fn mul(a: &M, b: &M, n: usize) -> M {
    let mut c = zeros(n);
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..n {
                c[i * n + j] += aik * b[k * n + j];
            }
        }
    }
    c
}

pub(crate) fn transpose(a: &M, n: usize) -> M {
    let mut t = zeros(n);
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = a[i * n + j];
        }
    }
    t
}

pub(crate) fn matvec(a: &M, x: &[f64], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum())
        .collect()
}

fn norm1(a: &M, n: usize) -> f64 {
    (0..n)
        .map(|j| (0..n).map(|i| a[i * n + j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// exp(A) by scaling and squaring with a Taylor polynomial (Moler & Van Loan 2003, "Nineteen
/// dubious ways...", method 3): scale so ||A/2^s||_1 <= 1/2, sum 30 terms, square s times.
/// Adequate for the small, well-conditioned filter matrices here.
pub(crate) fn expm(a: &M, n: usize) -> M {
    let nrm = norm1(a, n);
    let s = if nrm > 0.5 {
        (nrm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scale = 0.5f64.powi(s);
    let a_s: M = a.iter().map(|v| v * scale).collect();
    let mut result = identity(n);
    let mut term = identity(n);
    for k in 1..=30 {
        term = mul(&term, &a_s, n);
        let inv = 1.0 / k as f64;
        for v in term.iter_mut() {
            *v *= inv;
        }
        for (r, t) in result.iter_mut().zip(&term) {
            *r += t;
        }
        if term.iter().all(|t| t.abs() < 1e-18) {
            break;
        }
    }
    for _ in 0..s {
        result = mul(&result, &result, n);
    }
    result
}

/// Lower Cholesky factor L (L L' = A) of a symmetric positive semidefinite A; pivots below
/// 1e-14 of the largest diagonal are treated as zero (their column of L is zero).
pub(crate) fn cholesky_psd(a: &M, n: usize) -> M {
    let mut l = zeros(n);
    let dmax = (0..n).map(|i| a[i * n + i].abs()).fold(0.0, f64::max);
    let tol = 1e-14 * dmax;
    for j in 0..n {
        let mut d = 0.5 * (a[j * n + j] + a[j * n + j]);
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d <= tol {
            continue;
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        for i in j + 1..n {
            let mut s = 0.5 * (a[i * n + j] + a[j * n + i]);
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / ljj;
        }
    }
    l
}

/// Solves A X + X A' + Q = 0 (A stable, n small) through the Kronecker form
/// (I (x) A + A (x) I) vec X = -vec Q, by Gaussian elimination with partial pivoting.
/// Returns None if the system is singular (A has eigenvalues summing to zero).
pub(crate) fn lyap(a: &M, q: &M, n: usize) -> Option<M> {
    let nn = n * n;
    let mut k = vec![0.0; nn * nn];
    let mut rhs: Vec<f64> = q.iter().map(|v| -v).collect();
    // unknown index p = i*n + j for X[i][j]; equation (i,j): sum_m A[i][m] X[m][j] + X[i][m] A[j][m]
    for i in 0..n {
        for j in 0..n {
            let row = i * n + j;
            for m in 0..n {
                k[row * nn + (m * n + j)] += a[i * n + m];
                k[row * nn + (i * n + m)] += a[j * n + m];
            }
        }
    }
    let scale = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for col in 0..nn {
        let piv = (col..nn).max_by(|&x, &y| {
            k[x * nn + col]
                .abs()
                .partial_cmp(&k[y * nn + col].abs())
                .unwrap_or(std::cmp::Ordering::Equal)
        })?;
        if k[piv * nn + col].abs() <= 1e-14 * scale {
            return None;
        }
        if piv != col {
            for c in 0..nn {
                k.swap(piv * nn + c, col * nn + c);
            }
            rhs.swap(piv, col);
        }
        for r in col + 1..nn {
            let f = k[r * nn + col] / k[col * nn + col];
            if f == 0.0 {
                continue;
            }
            for c in col..nn {
                k[r * nn + c] -= f * k[col * nn + c];
            }
            rhs[r] -= f * rhs[col];
        }
    }
    let mut x = vec![0.0; nn];
    for r in (0..nn).rev() {
        let mut s = rhs[r];
        for c in r + 1..nn {
            s -= k[r * nn + c] * x[c];
        }
        x[r] = s / k[r * nn + r];
    }
    // symmetrise
    let xt = transpose(&x, n);
    Some(x.iter().zip(&xt).map(|(u, v)| 0.5 * (u + v)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_oscillator_matches_closed_form() {
        // A = [[0, 1], [-w^2, -2 z w]]: underdamped oscillator, closed form from the eigenvalues
        let (w, z, t) = (15.6f64, 0.6f64, 0.37f64);
        let a: M = vec![0.0, t, -w * w * t, -2.0 * z * w * t];
        let e = expm(&a, 2);
        let wd = w * (1.0 - z * z).sqrt();
        let ex = (-z * w * t).exp();
        let (c, s) = ((wd * t).cos(), (wd * t).sin());
        let want = [
            ex * (c + z * w / wd * s),
            ex * s / wd,
            -ex * w * w / wd * s,
            ex * (c - z * w / wd * s),
        ];
        for (g, w) in e.iter().zip(&want) {
            assert!((g - w).abs() < 1e-13, "{g} vs {w}");
        }
    }

    #[test]
    fn lyap_residual_is_tiny() {
        // the Clough-Penzien filter matrix (wg = 15.6, zg = 0.6, wf = 1.6, zf = 0.6)
        let a: M = vec![
            0.0, 1.0, 0.0, 0.0, //
            -243.36, -18.72, 0.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            -243.36, -18.72, -2.56, -1.92,
        ];
        let mut q = zeros(4);
        q[5] = 2.0;
        let x = lyap(&a, &q, 4).unwrap();
        let r1 = mul(&a, &x, 4);
        let r2 = mul(&x, &transpose(&a, 4), 4);
        let res: f64 = (0..16)
            .map(|i| (r1[i] + r2[i] + q[i]).abs())
            .fold(0.0, f64::max);
        let scale: f64 = x.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 243.36;
        assert!(res < 1e-12 * scale, "residual {res}");
    }
}

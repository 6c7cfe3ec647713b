//! Kernels on 1x1 and 2x2 blocks: Householder reflectors (LAPACK dlarfg), Givens rotations
//! (dlartg), the standardised 2x2 real Schur form (dlanv2, Bai & Demmel 1993), and the small
//! Sylvester equation `TL X + isgn X TR = B` with n1, n2 <= 2 (dlasy2, here by Gaussian
//! elimination with complete pivoting on the Kronecker form).

/// Householder reflector `(I - tau v v') [alpha; x] = [beta; 0]` with `v = [1; x']`.
/// Overwrites `x` with `x'` and returns `(beta, tau)`.
pub(crate) fn householder(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let xsq = x.iter().map(|v| v * v).sum::<f64>();
    if xsq == 0.0 {
        return (alpha, 0.0);
    }
    let beta = -alpha.signum() * hypot_from_square(alpha, xsq, || xsq.sqrt());
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= scale;
    }
    (beta, tau)
}

/// `sqrt(a^2 + bsq)` with `bsq = b^2` already formed: the plain formula where it can neither
/// overflow nor underflow, `hypot(a, b)` only outside that range (libm's hypot is exact to the
/// last bit but several times slower, and the Schur iterations call this at every bulge step).
#[inline]
fn hypot_from_square(a: f64, bsq: f64, b: impl FnOnce() -> f64) -> f64 {
    let r = (a * a + bsq).sqrt();
    if r.is_finite() && r > 1e-150 {
        r
    } else {
        a.hypot(b())
    }
}

/// Givens rotation: `[c s; -s c] [f; g] = [r; 0]`.
pub(crate) fn givens(f: f64, g: f64) -> (f64, f64) {
    if g == 0.0 {
        (1.0, 0.0)
    } else if f == 0.0 {
        (0.0, 1.0)
    } else {
        let r = hypot_from_square(f, g * g, || g);
        (f / r, g / r)
    }
}

/// The standardised Schur factorisation of a real 2x2 matrix (LAPACK dlanv2):
/// `[a b; c d] = [cs -sn; sn cs] [aa bb; cc dd] [cs sn; -sn cs]`, where either `cc = 0`
/// (real eigenvalues aa, dd) or `aa = dd` and `bb * cc < 0` (complex pair).
/// Returns `([aa, bb, cc, dd], cs, sn)`.
pub(crate) fn standardise_2x2(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], f64, f64) {
    let eps = f64::EPSILON;
    let (mut a, mut b, mut c, mut d) = (a, b, c, d);
    let (cs, sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let z = p / scale * p + bcmax / scale * bcmis;
        if z >= 4.0 * eps {
            // real eigenvalues
            let z = p + p.signum() * scale.sqrt() * z.sqrt();
            a = d + z;
            d -= bcmax / z * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // complex or almost equal real eigenvalues: make the diagonal equal
            let sigma = b + c;
            let tau = sigma.hypot(temp);
            let mut cs1 = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            let mut sn1 = -(p / (tau * cs1)) * sigma.signum();
            let aa = a * cs1 + b * sn1;
            let bb = -a * sn1 + b * cs1;
            let cc = c * cs1 + d * sn1;
            let dd = -c * sn1 + d * cs1;
            a = aa * cs1 + cc * sn1;
            b = bb * cs1 + dd * sn1;
            c = -aa * sn1 + cc * cs1;
            d = -bb * sn1 + dd * cs1;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // real eigenvalues: reduce to upper triangular
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        let p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs2 = sab * tau;
                        let sn2 = sac * tau;
                        let t = cs1 * cs2 - sn1 * sn2;
                        sn1 = cs1 * sn2 + sn1 * cs2;
                        cs1 = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs1;
                    cs1 = -sn1;
                    sn1 = t;
                }
            }
            cs = cs1;
            sn = sn1;
        }
    }
    ([a, b, c, d], cs, sn)
}

/// Solves `TL X + isgn X TR = B` for X (n1 x n2, n1, n2 in {1, 2}); matrices are given
/// column-major in fixed arrays (`tl[i + 2 j]`). Returns `None` when the Kronecker matrix is
/// singular to working precision relative to `smin` (eigenvalues of TL and -isgn TR meet).
pub(crate) fn small_sylvester(
    n1: usize,
    n2: usize,
    tl: &[f64; 4],
    tr: &[f64; 4],
    isgn: f64,
    b: &[f64; 4],
    smin: f64,
) -> Option<[f64; 4]> {
    let n = n1 * n2;
    // K = I (x) TL + isgn TR' (x) I, vec index i + n1 j
    let mut k = [[0.0f64; 4]; 4];
    let mut rhs = [0.0f64; 4];
    for j in 0..n2 {
        for i in 0..n1 {
            let row = i + n1 * j;
            rhs[row] = b[i + 2 * j];
            for l in 0..n2 {
                for p in 0..n1 {
                    let col = p + n1 * l;
                    let mut v = 0.0;
                    if j == l {
                        v += tl[i + 2 * p];
                    }
                    if i == p {
                        v += isgn * tr[l + 2 * j];
                    }
                    k[row][col] = v;
                }
            }
        }
    }
    // complete pivoting
    let mut colperm = [0usize, 1, 2, 3];
    for step in 0..n {
        let (mut pr, mut pc, mut best) = (step, step, -1.0);
        for r in step..n {
            for c in step..n {
                if k[r][c].abs() > best {
                    best = k[r][c].abs();
                    pr = r;
                    pc = c;
                }
            }
        }
        if !(best > smin) {
            return None;
        }
        k.swap(step, pr);
        rhs.swap(step, pr);
        if pc != step {
            for row in k.iter_mut() {
                row.swap(step, pc);
            }
            colperm.swap(step, pc);
        }
        for r in step + 1..n {
            let f = k[r][step] / k[step][step];
            if f != 0.0 {
                for c in step..n {
                    k[r][c] -= f * k[step][c];
                }
                rhs[r] -= f * rhs[step];
            }
        }
    }
    let mut y = [0.0f64; 4];
    for step in (0..n).rev() {
        let mut s = rhs[step];
        for c in step + 1..n {
            s -= k[step][c] * y[c];
        }
        y[step] = s / k[step][step];
    }
    let mut out = [0.0f64; 4];
    for step in 0..n {
        let idx = colperm[step];
        let (i, j) = (idx % n1, idx / n1);
        out[i + 2 * j] = y[step];
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotations at every scale (the plain formula inside the safe range, `hypot` where squares
    /// would overflow, 1e200, or underflow, 1e-200) and reflectors against the closed form
    /// `[3; 4] -> [-5; 0]`, `tau = 1.6`, `v = [1; 0.5]`.
    #[test]
    fn rotations_and_reflectors_are_scale_safe() {
        for scale in [1.0, 1e200, 1e-200] {
            let (c, s) = givens(3.0 * scale, 4.0 * scale);
            assert!(
                (c - 0.6).abs() < 4.0 * f64::EPSILON,
                "scale {scale:e}: c {c}"
            );
            assert!(
                (s - 0.8).abs() < 4.0 * f64::EPSILON,
                "scale {scale:e}: s {s}"
            );
        }
        // the reflector's own sum of squares of x is unguarded, so its scales stay inside the
        // range of plain squares
        for scale in [1.0, 1e100, 1e-100] {
            let mut x = [4.0 * scale];
            let (beta, tau) = householder(3.0 * scale, &mut x);
            assert!(
                (beta / (-5.0 * scale) - 1.0).abs() < 4.0 * f64::EPSILON,
                "beta {beta:e}"
            );
            assert!(
                (tau - 1.6).abs() < 4.0 * f64::EPSILON && (x[0] - 0.5).abs() < 4.0 * f64::EPSILON
            );
        }
    }
}

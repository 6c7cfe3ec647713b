//! Symplectic balancing of the Hamiltonian `H = [[A, -G], [-Q, -A']]`.
//!
//! A similarity with `T = diag(D, D^{-1})`, D diagonal with powers of two, keeps H Hamiltonian:
//! `T^{-1} H T` has blocks `D^{-1} A D`, `D^{-1} G D^{-1}`, `D Q D`. By the Hamiltonian
//! structure, row i and column n+i of H carry the same magnitudes, as do column i and row n+i,
//! so balancing the pairs (row i, column i) balances the whole matrix (Benner 2000, "Symplectic
//! balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22(5), Alg. 3, scaling part; the
//! sweep and the 0.95 acceptance rule are those of Parlett & Reinsch 1969 / LAPACK dgebal).
//! Then X is scaled, `X = s X~`, with s a power of two equilibrating `||s G~||_F` and
//! `||Q~ / s||_F`.

use faer::MatRef;

/// Returns `(d, s)`: the diagonal of D and the X scale s.
pub(crate) fn symplectic_balance(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
) -> (Vec<f64>, f64) {
    let n = a.nrows();
    let mut d = vec![1.0f64; n];
    const LIMIT: f64 = 1e100;
    for _sweep in 0..40 {
        let mut changed = false;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs() * d[i] / d[j];
                    r += a[(i, j)].abs() * d[j] / d[i];
                }
                c += q[(j, i)].abs() * d[i] * d[j];
                r += g[(i, j)].abs() / (d[i] * d[j]);
            }
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < 0.5 * rr && d[i] * f < LIMIT {
                f *= 2.0;
                cc *= 2.0;
                rr *= 0.5;
            }
            while cc > 2.0 * rr && d[i] * f > 1.0 / LIMIT {
                f *= 0.5;
                cc *= 0.5;
                rr *= 2.0;
            }
            if f != 1.0 && cc + rr < 0.95 * total {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut ng = 0.0;
    let mut nq = 0.0;
    for j in 0..n {
        for i in 0..n {
            ng += (g[(i, j)] / (d[i] * d[j])).powi(2);
            nq += (q[(i, j)] * d[i] * d[j]).powi(2);
        }
    }
    let s = if ng > 0.0 && nq > 0.0 && ng.is_finite() && nq.is_finite() {
        let s = (nq.sqrt() / ng.sqrt()).sqrt();
        2f64.powi(s.log2().round() as i32)
    } else {
        1.0
    };
    (d, s)
}

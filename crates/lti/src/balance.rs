//! Diagonal balancing by powers of two (no rounding error is introduced).
//!
//! - [`balance_matrix`]: the scaling step of LAPACK's `dgebal` (B. N. Parlett, C. Reinsch,
//!   "Balancing a matrix for calculation of eigenvalues and eigenvectors", Numer. Math. 13,
//!   1969; E. E. Osborne, J. ACM 7, 1960), used before eigenvalue computations.
//! - [`balance_system`]: the state scaling of SLICOT `TB01ID`, which balances the system
//!   matrix `[[A, B], [C, 0]]` by a diagonal similarity on the states, used before the
//!   frequency-response and Hamiltonian computations. It keeps the transfer matrix exactly.

use faer::Mat;

use crate::StateSpace;

const RADIX: f64 = 2.0;
const MAX_SWEEPS: usize = 100;

/// One Osborne scaling factor: a power of two `f` with `c f ~ r / f`, or 1 when scaling
/// does not reduce `c + r` by at least 5 % (the `dgebal` rule).
fn factor(c: f64, r: f64) -> f64 {
    if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
        return 1.0;
    }
    let s = c + r;
    let (mut c, mut r, mut f) = (c, r, 1.0);
    let mut g = r / RADIX;
    while c < g && f < 1e100 {
        f *= RADIX;
        c *= RADIX;
        r /= RADIX;
        g /= RADIX;
    }
    g = c / RADIX;
    while g >= r && f > 1e-100 {
        f /= RADIX;
        c /= RADIX;
        g /= RADIX;
        r *= RADIX;
    }
    if c + r < 0.95 * s {
        f
    } else {
        1.0
    }
}

/// Balances a square matrix in place by a diagonal similarity `D^-1 M D` (powers of two) and
/// returns the diagonal `d`.
pub fn balance_matrix(m: &mut Mat<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut d = vec![1.0; n];
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for (i, di) in d.iter_mut().enumerate() {
            // column i contiguous, row i one entry per column (in the same order as before)
            let c: f64 = m
                .col_as_slice(i)
                .iter()
                .enumerate()
                .filter(|&(k, _)| k != i)
                .map(|(_, v)| v.abs())
                .sum();
            let r: f64 = (0..n)
                .filter(|&k| k != i)
                .map(|k| m.col_as_slice(k)[i].abs())
                .sum();
            let f = factor(c, r);
            if f != 1.0 {
                changed = true;
                *di *= f;
                m.col_as_slice_mut(i).iter_mut().for_each(|v| *v *= f);
                for k in 0..n {
                    m.col_as_slice_mut(k)[i] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// Balances a system by a diagonal state scaling `x = D x~`: `A~ = D^-1 A D`,
/// `B~ = D^-1 B`, `C~ = C D` (SLICOT TB01ID with `JOB = 'A'`). The transfer matrix is
/// unchanged; the diagonal is returned.
pub fn balance_system(sys: &StateSpace) -> (StateSpace, Vec<f64>) {
    let n = sys.nstates();
    let (mut a, mut b, mut c) = (sys.a.clone(), sys.b.clone(), sys.c.clone());
    let mut d = vec![1.0; n];
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n)
                .filter(|&k| k != i)
                .map(|k| a[(k, i)].abs())
                .sum::<f64>()
                + (0..c.nrows()).map(|k| c[(k, i)].abs()).sum::<f64>();
            let row: f64 = (0..n)
                .filter(|&k| k != i)
                .map(|k| a[(i, k)].abs())
                .sum::<f64>()
                + (0..b.ncols()).map(|k| b[(i, k)].abs()).sum::<f64>();
            let f = factor(col, row);
            if f != 1.0 {
                changed = true;
                d[i] *= f;
                for k in 0..n {
                    a[(k, i)] *= f;
                    a[(i, k)] /= f;
                }
                for k in 0..c.nrows() {
                    c[(k, i)] *= f;
                }
                for k in 0..b.ncols() {
                    b[(i, k)] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut out = sys.clone();
    out.a = a;
    out.b = b;
    out.c = c;
    (out, d)
}

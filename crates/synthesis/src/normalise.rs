//! Scaling of a general generalised plant to the normalised form of Zhou, Doyle and Glover,
//! *Robust and Optimal Control* (1996), sec. 17.2 (Safonov, Limebeer and Chiang 1989):
//!
//! ```text
//!   D12 = U [0; R12]  (U orthogonal, R12 invertible)   z~ = U' z,   u~ = R12 u
//!   D21 = [0  R21] V' (V orthogonal, R21 invertible)   w  = V w~,   y~ = R21^-1 y
//! ```
//!
//! so that the scaled plant has `D12 = [0; I]` and `D21 = [0 I]`; orthogonal changes of w and
//! z leave every closed-loop norm unchanged, and a controller `K~` of the scaled plant gives
//! `K = R12^-1 K~ R21^-1` for the original one. D22 is removed here and put back by
//! [`crate::hinf`] (`K = K0 (I + D22 K0)^-1`). The states are then balanced by a diagonal
//! similarity (powers of two, the Osborne/Parlett-Reinsch iteration of LAPACK's DGEBAL applied
//! to the system matrix `[A B; C 0]` as SLICOT TB01ID does), which the badly scaled building
//! models need before the Hamiltonians are formed.

use faer::Mat;
use plumb_lti::Partitioned;

use crate::SynthesisError;
use faer::Par;
use plumb_dense::{check_finite, cols, hcat, mul, svd, transposed as t, vcat};

/// Relative rank tolerance for D12 and D21: sigma_min / sigma_max below it is rank deficient.
pub(crate) const RANK_TOL: f64 = 1e-10;

/// A plant in normalised coordinates, with the transformations back.
#[derive(Debug, Clone)]
pub(crate) struct Normalised {
    pub a: Mat<f64>,
    pub b1: Mat<f64>,
    pub b2: Mat<f64>,
    pub c1: Mat<f64>,
    pub c2: Mat<f64>,
    pub d11: Mat<f64>,
    /// D22 of the original plant (original units).
    pub d22: Mat<f64>,
    /// `R12^-1` (nu x nu): u = R12^-1 u~.
    pub r12_inv: Mat<f64>,
    /// `R21^-1` (ny x ny): y~ = R21^-1 y.
    pub r21_inv: Mat<f64>,
    /// Diagonal state scaling: x = diag(s) x_balanced.
    pub state_scale: Vec<f64>,
    /// Parallelism of the dense kernels of the synthesis.
    pub par: Par,
}

impl Normalised {
    pub fn nw(&self) -> usize {
        self.b1.ncols()
    }
    pub fn nu(&self) -> usize {
        self.b2.ncols()
    }
    pub fn nz(&self) -> usize {
        self.c1.nrows()
    }
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }
    /// `D12 = [0; I]`.
    pub fn d12(&self) -> Mat<f64> {
        let (nz, nu) = (self.nz(), self.nu());
        Mat::from_fn(nz, nu, |i, j| {
            if i >= nz - nu && i - (nz - nu) == j {
                1.0
            } else {
                0.0
            }
        })
    }
    /// `D21 = [0 I]`.
    pub fn d21(&self) -> Mat<f64> {
        let (ny, nw) = (self.ny(), self.nw());
        Mat::from_fn(ny, nw, |i, j| {
            if j >= nw - ny && j - (nw - ny) == i {
                1.0
            } else {
                0.0
            }
        })
    }
}

/// Checks the plant's matrices, the ranks of D12 and D21, and builds the normalised, balanced
/// plant.
pub(crate) fn normalise(
    p: &Partitioned,
    balance: bool,
    par: Par,
) -> Result<Normalised, SynthesisError> {
    for (m, what) in [
        (&p.a, "A"),
        (&p.b1, "B1"),
        (&p.b2, "B2"),
        (&p.c1, "C1"),
        (&p.c2, "C2"),
        (&p.d11, "D11"),
        (&p.d12, "D12"),
        (&p.d21, "D21"),
        (&p.d22, "D22"),
    ] {
        check_finite(m, what)?;
    }
    let (nw, nu, nz, ny) = (p.nw(), p.nu(), p.nz(), p.ny());
    if nu == 0 {
        return Err(SynthesisError::Empty {
            what: "control input (ncon >= 1)",
        });
    }
    if ny == 0 {
        return Err(SynthesisError::Empty {
            what: "measurement (nmeas >= 1)",
        });
    }
    // D12 = U S V' (full SVD), U = [U1 U2] with U1 the first nu columns.
    let d12_rank_err = |ratio: f64| SynthesisError::D12RankDeficient {
        rows: nz,
        cols: nu,
        ratio,
    };
    if nz < nu {
        return Err(d12_rank_err(0.0));
    }
    let svd12 = svd(&p.d12, par).map_err(|_| SynthesisError::Numerical { what: "SVD of D12" })?;
    let s12: Vec<f64> = (0..nu).map(|i| svd12.s[i]).collect();
    let ratio12 = if s12[0] > 0.0 {
        s12[nu - 1] / s12[0]
    } else {
        0.0
    };
    if !(ratio12 > RANK_TOL) {
        return Err(d12_rank_err(ratio12));
    }
    let u = svd12.u;
    let u_new = hcat(cols(&u, nu, nz - nu), cols(&u, 0, nu));
    let v12 = svd12.v;
    let r12_inv = Mat::from_fn(nu, nu, |i, j| v12[(i, j)] / s12[j]);

    // D21 = U S V' (full SVD), V = [V1 V2] with V1 the first ny columns.
    let d21_rank_err = |ratio: f64| SynthesisError::D21RankDeficient {
        rows: ny,
        cols: nw,
        ratio,
    };
    if nw < ny {
        return Err(d21_rank_err(0.0));
    }
    let svd21 = svd(&p.d21, par).map_err(|_| SynthesisError::Numerical { what: "SVD of D21" })?;
    let s21: Vec<f64> = (0..ny).map(|i| svd21.s[i]).collect();
    let ratio21 = if s21[0] > 0.0 {
        s21[ny - 1] / s21[0]
    } else {
        0.0
    };
    if !(ratio21 > RANK_TOL) {
        return Err(d21_rank_err(ratio21));
    }
    let v = svd21.v;
    let v_new = hcat(cols(&v, ny, nw - ny), cols(&v, 0, ny));
    let u21 = svd21.u;
    let r21_inv = Mat::from_fn(ny, ny, |i, j| u21[(j, i)] / s21[i]);

    let mut n = Normalised {
        a: p.a.clone(),
        b1: mul(&p.b1, &v_new, par),
        b2: mul(&p.b2, &r12_inv, par),
        c1: mul(t(&u_new), &p.c1, par),
        c2: mul(&r21_inv, &p.c2, par),
        d11: mul(mul(t(&u_new), &p.d11, par), &v_new, par),
        d22: p.d22.clone(),
        r12_inv,
        r21_inv,
        state_scale: vec![1.0; p.a.nrows()],
        par,
    };
    // Exact zeros where the scaling makes them so in exact arithmetic: D11 stays as computed.
    if balance {
        let b = hcat(&n.b1, &n.b2);
        let c = vcat(&n.c1, &n.c2);
        let s = balance_states(&n.a, &b, &c);
        apply_state_scaling(&mut n.a, &s);
        scale_rows_inv(&mut n.b1, &s);
        scale_rows_inv(&mut n.b2, &s);
        scale_cols(&mut n.c1, &s);
        scale_cols(&mut n.c2, &s);
        n.state_scale = s;
    }
    Ok(n)
}

/// `A <- D^-1 A D` for `D = diag(s)`.
pub(crate) fn apply_state_scaling(a: &mut Mat<f64>, s: &[f64]) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            a[(i, j)] *= s[j] / s[i];
        }
    }
}

/// `B <- D^-1 B`.
pub(crate) fn scale_rows_inv(b: &mut Mat<f64>, s: &[f64]) {
    for j in 0..b.ncols() {
        for i in 0..b.nrows() {
            b[(i, j)] /= s[i];
        }
    }
}

/// `C <- C D`.
pub(crate) fn scale_cols(c: &mut Mat<f64>, s: &[f64]) {
    for j in 0..c.ncols() {
        for i in 0..c.nrows() {
            c[(i, j)] *= s[j];
        }
    }
}

/// Diagonal balancing of the system matrix `[A B; C 0]` by state scaling only: powers of two
/// `s` with `x = diag(s) x~`, iterated until no row/column pair changes by more than the
/// factor 0.95 (LAPACK DGEBAL's criterion; SLICOT TB01ID applies it to `[A B; C 0]`). 1-norms
/// of the off-diagonal parts are used.
pub(crate) fn balance_states(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut s = vec![1.0f64; n];
    let radix = 2.0f64;
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            // column i of [A; C] (scaled) excluding the diagonal, row i of [A B] likewise
            let mut col = 0.0;
            let mut row = 0.0;
            for k in 0..n {
                if k != i {
                    col += (a[(k, i)] * s[i] / s[k]).abs();
                    row += (a[(i, k)] * s[k] / s[i]).abs();
                }
            }
            for k in 0..c.nrows() {
                col += (c[(k, i)] * s[i]).abs();
            }
            for k in 0..b.ncols() {
                row += (b[(i, k)] / s[i]).abs();
            }
            if col == 0.0 || row == 0.0 || !col.is_finite() || !row.is_finite() {
                continue;
            }
            let total = col + row;
            let mut f = 1.0;
            let (mut cc, mut rr) = (col, row);
            while cc < rr / radix {
                cc *= radix;
                rr /= radix;
                f *= radix;
            }
            while cc >= rr * radix {
                cc /= radix;
                rr *= radix;
                f /= radix;
            }
            if (cc + rr) < 0.95 * total {
                s[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    s
}

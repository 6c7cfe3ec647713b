//! Well-posedness of a feedback loop: the one test of plumb for "can the algebraic loop
//! through the feedthroughs D22 (plant) and Dk (controller) be closed".
//!
//! Closing `u = Dk y`, `y = ... + D22 u` needs `L = I - D22 Dk` invertible (Zhou, Doyle and
//! Glover, *Robust and Optimal Control*, 1996, sec. 10.1; `I - Dk D22` is invertible exactly
//! when L is). The measure is the reciprocal condition number
//! `sigma_min(L) / max(sigma_max(L), 1 + ||D22|| ||Dk||)`, which also counts cancellation in
//! forming L (a scalar loop `1 - d22 k = 1e-13` is ill-posed although a 1x1 matrix has
//! condition 1); the loop is well posed when it exceeds [`WELL_POSED_RCOND`].

use faer::{Mat, MatRef};
use plumb_dense::{eye, mul, sigma_max, singular_values, DenseError, Parallelism};

use crate::LtiError;

/// Reciprocal condition number (see the module docs) at or below which a feedback loop is
/// ill-posed.
pub const WELL_POSED_RCOND: f64 = 1e-10;

fn numerical(what: &'static str) -> impl Fn(plumb_dense::DenseError) -> LtiError {
    move |e| LtiError::Numerical {
        what,
        detail: e.to_string(),
    }
}

/// The loop matrix `L = I - D22 Dk` (D22 p x m, Dk m x p) and its well-posedness measure
/// (see the module docs; 1 for an empty loop).
pub fn loop_rcond(d22: MatRef<'_, f64>, dk: MatRef<'_, f64>) -> Result<(Mat<f64>, f64), LtiError> {
    let p = d22.nrows();
    if dk.nrows() != d22.ncols() || dk.ncols() != p {
        return Err(DenseError::Dimension {
            what: "loop: Dk against D22'",
            expected_rows: d22.ncols(),
            expected_cols: p,
            rows: dk.nrows(),
            cols: dk.ncols(),
        }
        .into());
    }
    let par = Parallelism::Auto.par(p.max(d22.ncols()));
    let l = &eye(p) - &mul(d22, dk, par);
    if p == 0 {
        return Ok((l, 1.0));
    }
    let what = "singular values of the loop matrix I - D22 Dk";
    let scale = 1.0
        + sigma_max(d22, par).map_err(numerical(what))?
            * sigma_max(dk, par).map_err(numerical(what))?;
    let s = singular_values(l.as_ref(), par).map_err(numerical(what))?;
    let (hi, lo) = (s[0], s[s.len() - 1]);
    let denom = hi.max(scale);
    let rc = if denom > 0.0 { lo / denom } else { 0.0 };
    Ok((l, rc))
}

/// `L = I - D22 Dk` when the loop is well posed ([`loop_rcond`] above [`WELL_POSED_RCOND`]),
/// else [`LtiError::Singular`] naming `what`.
pub fn well_posed_loop(
    d22: MatRef<'_, f64>,
    dk: MatRef<'_, f64>,
    what: &'static str,
) -> Result<Mat<f64>, LtiError> {
    let (l, rcond) = loop_rcond(d22, dk)?;
    if rcond.is_nan() || rcond <= WELL_POSED_RCOND {
        return Err(LtiError::Singular {
            what,
            rcond,
            threshold: WELL_POSED_RCOND,
        });
    }
    Ok(l)
}

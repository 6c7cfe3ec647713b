//! `care`, `lqr`, `lqe` (python-control's names; plumb-riccati and plumb-synthesis).

use faer::Mat;
use numpy::PyReadonlyArray2;
use plumb_dense::{check_shape, inverse_checked, mul, symmetrise, Llt, Parallelism};
use plumb_riccati::{care_lqr_with, care_with, schur, CareMethod, CareOptions, RiccatiError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{arr, complex1, mat, opt_mat};
use crate::errors::{raise, riccati_err, synthesis_err};

fn method(name: &str) -> PyResult<CareMethod> {
    match name {
        "sign" => Ok(CareMethod::Sign),
        "schur" => Ok(CareMethod::Schur),
        other => Err(raise(
            "InvalidOptionError",
            format!("method = {other:?}: expected 'sign' or 'schur'"),
        )),
    }
}

fn method_name(m: CareMethod) -> &'static str {
    match m {
        CareMethod::Sign => "sign",
        CareMethod::Schur => "schur",
    }
}

/// What `care` computes, in the reduced coordinates `Y = E'XE` when E is given.
struct CareOut {
    x: Mat<f64>,
    g: Mat<f64>,
    poles: Vec<faer::c64>,
    residual: f64,
    method: CareMethod,
    sign_steps: usize,
    refine_steps: usize,
    axis_distance: Option<f64>,
}

/// The stabilising (or, with `stabilizing = false`, the anti-stabilising) solution of
/// `A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q = 0`. With E invertible the substitution
/// `Y = E'XE`, `A~ = E^-1 A`, `B~ = E^-1 B` gives the standard equation in Y; the
/// anti-stabilising solution of `F'Y + YF - YGY + Q = 0` is `-Y0` with Y0 the stabilising
/// solution for `-F` (same G and Q).
#[allow(clippy::too_many_arguments)]
fn care_solve(
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Option<Mat<f64>>,
    e: Option<Mat<f64>>,
    stabilizing: bool,
    opts: &CareOptions,
) -> Result<CareOut, RiccatiError> {
    let n = a.nrows();
    let par = Parallelism::Auto.par(2 * n);
    let (a, b, ei) = match &e {
        None => (a, b, None),
        Some(e) => {
            check_shape(e, "E", n, n)?;
            let ei = inverse_checked(e, "E", par).map_err(|err| RiccatiError::Singular {
                what: format!("{err} (plumb's descriptor form needs an invertible E)"),
            })?;
            (mul(&ei, &a, par), mul(&ei, &b, par), Some(ei))
        }
    };
    let (y, k, care) = if stabilizing {
        let sol = care_lqr_with(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            s.as_ref().map(|s| s.as_ref()),
            opts,
        )?;
        (sol.x, sol.k, sol.care)
    } else {
        // the LQR form reduced to A'X + XA - XGX + Q = 0 as care_lqr does, then -A
        let m = b.ncols();
        check_shape(&r, "R", m, m)?;
        let rs = symmetrise(&r);
        let llt = Llt::new(&rs, "R", par).map_err(|_| RiccatiError::Singular {
            what: "R is not positive definite".into(),
        })?;
        let rib = llt.solve(b.transpose());
        let g = symmetrise(mul(&b, &rib, par));
        let (ar, qr) = match &s {
            Some(s) => {
                let ris = llt.solve(s.transpose());
                (
                    &a - mul(&b, &ris, par),
                    symmetrise(&(&q - mul(s, &ris, par))),
                )
            }
            None => (a.clone(), symmetrise(&q)),
        };
        let neg = Mat::from_fn(n, n, |i, j| -ar[(i, j)]);
        let sol = care_with(neg.as_ref(), g.as_ref(), qr.as_ref(), opts)?;
        let y = Mat::from_fn(n, n, |i, j| -sol.x[(i, j)]);
        let mut rhs = mul(b.transpose(), &y, par);
        if let Some(s) = &s {
            rhs += s.transpose();
        }
        let k = llt.solve(&rhs);
        (y, k, sol)
    };
    // eigenvalues of A~ - B~ K, i.e. of the pencil (A - B K, E)
    let poles = if stabilizing && !care.closed_loop_eigenvalues.is_empty() {
        care.closed_loop_eigenvalues.clone()
    } else {
        let acl = &a - mul(&b, &k, par);
        schur::eigvals(acl.as_ref())?
    };
    let x = match &ei {
        None => y,
        Some(ei) => symmetrise(mul(mul(ei.transpose(), &y, par), ei, par)),
    };
    Ok(CareOut {
        x,
        g: k,
        poles,
        residual: care.residual,
        method: care.method,
        sign_steps: care.sign_steps,
        refine_steps: care.refine_steps,
        axis_distance: care.axis_distance,
    })
}

/// `care(A, B, Q, R, S, E, stabilizing, method)` -> (X, L, G, certificate) with the
/// certificate a dict (residual, method, sign_steps, refine_steps, axis_distance). A tuple and
/// interned keys: the result of a small problem costs less to build than its solve.
#[pyfunction]
#[pyo3(signature = (a, b, q, r, s=None, e=None, stabilizing=true, method="sign"))]
#[allow(clippy::too_many_arguments)]
pub fn care<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
    s: Option<PyReadonlyArray2<'py, f64>>,
    e: Option<PyReadonlyArray2<'py, f64>>,
    stabilizing: bool,
    method: &str,
) -> PyResult<Bound<'py, PyTuple>> {
    let opts = CareOptions::default().with_method(self::method(method)?);
    let (a, b, q, r) = (mat("A", &a)?, mat("B", &b)?, mat("Q", &q)?, mat("R", &r)?);
    let (s, e) = (opt_mat("S", &s)?, opt_mat("E", &e)?);
    let out = py
        .detach(|| care_solve(a, b, q, r, s, e, stabilizing, &opts))
        .map_err(|e| riccati_err(e, "care"))?;
    let d = PyDict::new(py);
    d.set_item(intern!(py, "residual"), out.residual)?;
    d.set_item(intern!(py, "method"), method_name(out.method))?;
    d.set_item(intern!(py, "sign_steps"), out.sign_steps)?;
    d.set_item(intern!(py, "refine_steps"), out.refine_steps)?;
    d.set_item(intern!(py, "axis_distance"), out.axis_distance)?;
    d.set_item(intern!(py, "stabilizing"), stabilizing)?;
    (
        arr(py, &out.x),
        complex1(py, &out.poles),
        arr(py, &out.g),
        d,
    )
        .into_pyobject(py)
}

/// `lqr(A, B, Q, R, N)` -> (K, S, E, dict(residual)) by plumb-synthesis's `lqr`.
#[pyfunction]
#[pyo3(signature = (a, b, q, r, n=None))]
pub fn lqr<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
    n: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (a, b, q, r) = (mat("A", &a)?, mat("B", &b)?, mat("Q", &q)?, mat("R", &r)?);
    let n = opt_mat("N", &n)?;
    let sol = py
        .detach(|| {
            plumb_synthesis::lqr(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                n.as_ref().map(|n| n.as_ref()),
            )
        })
        .map_err(|e| synthesis_err(e, ""))?;
    let d = PyDict::new(py);
    d.set_item(intern!(py, "residual"), sol.residual)?;
    (
        arr(py, &sol.k),
        arr(py, &sol.x),
        complex1(py, &sol.poles),
        d,
    )
        .into_pyobject(py)
}

/// `lqe(A, G, C, QN, RN, NN)` -> (L, P, E, dict(residual)) by plumb-synthesis's `lqe`.
#[pyfunction]
#[pyo3(signature = (a, g, c, qn, rn, nn=None))]
pub fn lqe<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    g: PyReadonlyArray2<'py, f64>,
    c: PyReadonlyArray2<'py, f64>,
    qn: PyReadonlyArray2<'py, f64>,
    rn: PyReadonlyArray2<'py, f64>,
    nn: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (a, g, c) = (mat("A", &a)?, mat("G", &g)?, mat("C", &c)?);
    let (qn, rn, nn) = (mat("QN", &qn)?, mat("RN", &rn)?, opt_mat("NN", &nn)?);
    let sol = py
        .detach(|| {
            plumb_synthesis::lqe(
                a.as_ref(),
                g.as_ref(),
                c.as_ref(),
                qn.as_ref(),
                rn.as_ref(),
                nn.as_ref().map(|n| n.as_ref()),
            )
        })
        .map_err(|e| synthesis_err(e, ""))?;
    let d = PyDict::new(py);
    d.set_item(intern!(py, "residual"), sol.residual)?;
    (
        arr(py, &sol.l),
        arr(py, &sol.p),
        complex1(py, &sol.poles),
        d,
    )
        .into_pyobject(py)
}

//! State-space operations of plumb-lti: poles, the lower LFT, `balred`, `hsvd`, `c2d`, the
//! H2 and H-infinity norms.

use plumb_lti::{BalredMethod, LtiError, ReducedOrder, StateSpace, UpperBoundBasis};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{arr, arr1, complex1, scalar, system, system_dict};
use crate::errors::{lti_err, raise};

/// `sys.poles()` (eigenvalues of A after balancing: plumb-lti's one stability rule).
#[pyfunction]
pub fn poles<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
) -> PyResult<Bound<'py, numpy::PyArray1<numpy::Complex64>>> {
    let s = system("sys", &sys)?;
    let p = py.detach(|| s.poles()).map_err(|e| lti_err(e, "poles"))?;
    Ok(complex1(py, &p))
}

/// Whether `sys` is asymptotically stable by plumb-lti's rule (`stable_abscissa`).
#[pyfunction]
pub fn is_stable(py: Python<'_>, sys: Bound<'_, PyTuple>) -> PyResult<bool> {
    let s = system("sys", &sys)?;
    py.detach(|| s.is_stable())
        .map_err(|e| lti_err(e, "is_stable"))
}

/// The lower LFT `Fl(P, K)` (u = K y, positive feedback) with the last `nmeas` outputs and
/// `ncon` inputs of P as the loop.
#[pyfunction]
pub fn lft_lower<'py>(
    py: Python<'py>,
    p: Bound<'py, PyTuple>,
    k: Bound<'py, PyTuple>,
    nmeas: usize,
    ncon: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (p, k) = (system("P", &p)?, system("K", &k)?);
    let cl = py
        .detach(|| p.lft_lower(&k, nmeas, ncon))
        .map_err(|e| lti_err(e, "lft_lower"))?;
    system_dict(py, &cl)
}

fn balred_method(name: &str) -> PyResult<BalredMethod> {
    match name {
        "truncate" => Ok(BalredMethod::Truncate),
        "matchdc" => Ok(BalredMethod::MatchDc),
        other => Err(raise(
            "InvalidOptionError",
            format!("method = {other:?}: expected 'truncate' or 'matchdc'"),
        )),
    }
}

/// `balred(sys, order, method)` -> dict (reduced system, Hankel singular values, bound).
#[pyfunction]
#[pyo3(signature = (sys, order, method="truncate"))]
pub fn balred<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    order: usize,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let m = balred_method(method)?;
    let s = system("sys", &sys)?;
    let r = py
        .detach(|| s.balred(ReducedOrder::Order(order), m))
        .map_err(|e| lti_err(e, "balred"))?;
    let d = PyDict::new(py);
    d.set_item("sys", system_dict(py, &r.system)?)?;
    d.set_item("hsv", arr1(py, &r.hsv))?;
    d.set_item("unstable", r.unstable)?;
    d.set_item("bound", r.bound)?;
    Ok(d)
}

/// Hankel singular values of the stable part and the number of unstable poles.
#[pyfunction]
pub fn hsvd<'py>(py: Python<'py>, sys: Bound<'py, PyTuple>) -> PyResult<Bound<'py, PyDict>> {
    let s = system("sys", &sys)?;
    let h = py.detach(|| s.hsvd()).map_err(|e| lti_err(e, "hsvd"))?;
    let d = PyDict::new(py);
    d.set_item("hsv", arr1(py, &h.values))?;
    d.set_item("unstable", h.unstable)?;
    Ok(d)
}

/// `c2d(sys, dt, method, prewarp)`: 'zoh', 'foh' (the standard-form realisation of the
/// triangle hold: `x~ = x - Gamma1 u`, as scipy's `cont2discrete`), 'tustin' / 'bilinear'.
#[pyfunction]
#[pyo3(signature = (sys, dt, method="zoh", prewarp=None))]
pub fn c2d<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    dt: f64,
    method: &str,
    prewarp: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let dt = scalar("Ts", dt, true)?;
    let s = system("sys", &sys)?;
    let method = method.to_string();
    let out = py.detach(move || -> Result<[faer::Mat<f64>; 4], PyErrLater> {
        match method.as_str() {
            "zoh" => {
                let d = s.c2d_zoh(dt)?;
                Ok([d.a, d.b, d.c, d.d])
            }
            "foh" => {
                let f = s.c2d_foh(dt)?;
                // xi[k] = x[k] - Gamma1 u[k]: xi+ = Phi xi + (Gamma0 + Phi Gamma1) u,
                // y = C xi + (D + C Gamma1) u
                let par = plumb_dense::Parallelism::Auto.par(f.phi.nrows());
                let b = &f.gamma0 + plumb_dense::mul(&f.phi, &f.gamma1, par);
                let d = &f.d + plumb_dense::mul(&f.c, &f.gamma1, par);
                Ok([f.phi, b, f.c, d])
            }
            "tustin" | "bilinear" => {
                let d = s.c2d_tustin(dt, prewarp)?;
                Ok([d.a, d.b, d.c, d.d])
            }
            other => Err(PyErrLater::Method(other.to_string())),
        }
    });
    let [a, b, c, d] = match out {
        Ok(m) => m,
        Err(PyErrLater::Lti(e)) => return Err(lti_err(e, "c2d")),
        Err(PyErrLater::Method(m)) => {
            return Err(raise(
                "InvalidOptionError",
                format!(
                "c2d: method = {m:?} is not one of plumb's: 'zoh', 'foh', 'tustin' (or 'bilinear')"
            ),
            ))
        }
    };
    let out = PyDict::new(py);
    out.set_item("A", arr(py, &a))?;
    out.set_item("B", arr(py, &b))?;
    out.set_item("C", arr(py, &c))?;
    out.set_item("D", arr(py, &d))?;
    out.set_item("dt", dt)?;
    Ok(out)
}

/// An error made without the GIL, raised after it is taken back.
enum PyErrLater {
    Lti(LtiError),
    Method(String),
}

impl From<LtiError> for PyErrLater {
    fn from(e: LtiError) -> Self {
        Self::Lti(e)
    }
}

/// The H-infinity norm as an interval `[lower, upper]` with the peak frequency: the one
/// adapter between plumb-lti's norm result and the Python API (today `HinfNorm::norm`, a
/// lower bound within the tolerance, and `HinfNorm::upper_bound`; should plumb-lti return an
/// interval type, only this function changes).
pub struct NormInterval {
    pub lower: f64,
    pub upper: f64,
    pub peak_frequency: f64,
    pub iterations: usize,
    /// What `upper` rests on: "exact", "level_test" (a proof), "flat_band_sampling" (not a
    /// proof: plumb-lti `UpperBoundBasis`) or "none".
    pub upper_basis: &'static str,
}

pub fn hinf_interval(s: &StateSpace, rel_tol: f64) -> Result<NormInterval, LtiError> {
    let h = s.hinf_norm_tol(rel_tol)?;
    Ok(NormInterval {
        lower: h.norm,
        upper: h.upper_bound.max(h.norm),
        peak_frequency: h.peak_frequency,
        iterations: h.iterations,
        upper_basis: match h.upper_bound_basis {
            UpperBoundBasis::Exact => "exact",
            UpperBoundBasis::LevelTest => "level_test",
            UpperBoundBasis::FlatBandSampling { .. } => "flat_band_sampling",
            _ => "none",
        },
    })
}

/// `hinfnorm(sys, tol)` -> dict(lower, upper, peak_frequency, iterations, stable). An
/// unstable system has an infinite H-infinity norm (`stable = False`, both bounds inf).
#[pyfunction]
#[pyo3(signature = (sys, tol=1e-9))]
pub fn hinfnorm<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = system("sys", &sys)?;
    let tol = scalar("tol", tol, true)?;
    let r = py.detach(|| -> Result<Option<NormInterval>, LtiError> {
        if s.nstates() > 0 && !s.is_stable()? {
            return Ok(None);
        }
        hinf_interval(&s, tol).map(Some)
    });
    let d = PyDict::new(py);
    match r.map_err(|e| lti_err(e, "hinfnorm"))? {
        Some(n) => {
            d.set_item("lower", n.lower)?;
            d.set_item("upper", n.upper)?;
            d.set_item("peak_frequency", n.peak_frequency)?;
            d.set_item("iterations", n.iterations)?;
            d.set_item("upper_basis", n.upper_basis)?;
            d.set_item("stable", true)?;
        }
        None => {
            d.set_item("lower", f64::INFINITY)?;
            d.set_item("upper", f64::INFINITY)?;
            d.set_item("peak_frequency", py.None())?;
            d.set_item("iterations", 0)?;
            d.set_item("upper_basis", "none")?;
            d.set_item("stable", false)?;
        }
    }
    d.set_item("rel_tol", tol)?;
    Ok(d)
}

/// `||sys||_2` (controllability Gramian); inf for an unstable system or a nonzero D.
#[pyfunction]
pub fn h2norm(py: Python<'_>, sys: Bound<'_, PyTuple>) -> PyResult<(f64, bool)> {
    let s = system("sys", &sys)?;
    match py.detach(|| s.h2_norm()) {
        Ok(v) => Ok((v, true)),
        Err(LtiError::Unstable { .. }) | Err(LtiError::Infinite { .. }) => {
            Ok((f64::INFINITY, false))
        }
        Err(e) => Err(lti_err(e, "h2norm")),
    }
}

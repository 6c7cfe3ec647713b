//! Structured singular values (plumb-robust): `mu_bounds`, `robstab`, `musyn`.

use faer::{c64, Mat};
use numpy::{Complex64, PyReadonlyArray1, PyReadonlyArray2};
use plumb_robust::{Block, BlockStructure, MuAnalysis, MuOptions, MusynOptions, StopReason};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{arr1, scalar, system, system_dict, vec1};
use crate::errors::{raise, robust_err};
use crate::synthesis::hinf_options;

/// The block structure from `[(kind, rows, cols), ...]`, kind "real", "complex" (scalars,
/// 1 x 1) or "full" (a full complex block rows x cols).
fn structure(blocks: &Bound<'_, PyList>) -> PyResult<BlockStructure> {
    let mut out = Vec::with_capacity(blocks.len());
    for (i, b) in blocks.iter().enumerate() {
        let (kind, rows, cols): (String, usize, usize) = b.extract().map_err(|_| {
            raise(
                "DimensionError",
                format!("blocks[{i}] must be (kind, rows, cols)"),
            )
        })?;
        out.push(match kind.as_str() {
            "real" => Block::Real,
            "complex" => Block::Complex,
            "full" => Block::Full { rows, cols },
            other => {
                return Err(raise(
                    "InvalidOptionError",
                    format!("blocks[{i}]: kind {other:?} is not 'real', 'complex' or 'full'"),
                ))
            }
        });
    }
    BlockStructure::new(out).map_err(|e| robust_err(e, "blocks"))
}

fn mu_options(
    frequencies: Option<PyReadonlyArray1<'_, f64>>,
    points_per_decade: Option<usize>,
) -> PyResult<MuOptions> {
    let mut o = MuOptions::default();
    if let Some(f) = frequencies {
        o.frequencies = Some(vec1("frequencies", &f)?);
    }
    if let Some(p) = points_per_decade {
        o.points_per_decade = p;
    }
    Ok(o)
}

fn analysis_dict<'py>(py: Python<'py>, a: &MuAnalysis) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("frequencies", arr1(py, &a.frequencies))?;
    d.set_item("upper", arr1(py, &a.upper))?;
    d.set_item("lower", arr1(py, &a.lower))?;
    d.set_item("complex_upper", arr1(py, &a.complex_upper))?;
    d.set_item("peak_upper", a.peak_upper)?;
    d.set_item("peak_frequency", a.peak_frequency)?;
    d.set_item("peak_lower", a.peak_lower)?;
    d.set_item("peak_lower_frequency", a.peak_lower_frequency)?;
    Ok(d)
}

/// `mu_bounds(M, blocks)` -> dict(upper, lower, complex_upper, d, g).
#[pyfunction]
pub fn mu_bounds<'py>(
    py: Python<'py>,
    m: PyReadonlyArray2<'py, Complex64>,
    blocks: Bound<'py, PyList>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = structure(&blocks)?;
    let v = m.as_array();
    let (r, c) = v.dim();
    if v.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(raise("NonFiniteError", "M has a non-finite entry"));
    }
    let mm = Mat::from_fn(r, c, |i, j| c64::new(v[[i, j]].re, v[[i, j]].im));
    let opts = MuOptions::default();
    let b = py
        .detach(|| plumb_robust::mu_bounds_with(mm.as_ref(), &s, &opts))
        .map_err(|e| robust_err(e, "mu_bounds"))?;
    let d = PyDict::new(py);
    d.set_item("upper", b.upper)?;
    d.set_item("lower", b.lower)?;
    d.set_item("complex_upper", b.complex_upper)?;
    d.set_item("d", arr1(py, &b.scaling.d))?;
    d.set_item("g", arr1(py, &b.scaling.g))?;
    Ok(d)
}

/// `robstab(sys, blocks)` -> dict(margin_lower, margin_upper, critical_frequency, mu_peak,
/// destabilising, analysis).
#[pyfunction]
#[pyo3(signature = (sys, blocks, frequencies=None, points_per_decade=None))]
pub fn robstab<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    blocks: Bound<'py, PyList>,
    frequencies: Option<PyReadonlyArray1<'py, f64>>,
    points_per_decade: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let st = structure(&blocks)?;
    let s = system("sys", &sys)?;
    let opts = mu_options(frequencies, points_per_decade)?;
    let rs = py
        .detach(|| plumb_robust::robstab_with(&s, &st, &opts))
        .map_err(|e| robust_err(e, "robstab"))?;
    let d = PyDict::new(py);
    d.set_item("margin_lower", rs.margin_lower)?;
    d.set_item("margin_upper", rs.margin_upper)?;
    d.set_item("critical_frequency", rs.critical_frequency)?;
    d.set_item("mu_peak", rs.mu_peak())?;
    match &rs.destabilising {
        Some(x) => {
            let dd = PyDict::new(py);
            dd.set_item("size", x.size)?;
            dd.set_item("frequency", x.frequency)?;
            dd.set_item("parameters", arr1(py, &x.parameters()))?;
            d.set_item("destabilising", dd)?;
        }
        None => d.set_item("destabilising", py.None())?,
    }
    d.set_item("analysis", analysis_dict(py, &rs.analysis)?)?;
    Ok(d)
}

/// `musyn(P, blocks, nmeas, ncon, ...)`: D-K iteration; dict(K, CL, mu_peak, best, history,
/// stop, analysis).
#[pyfunction]
#[pyo3(signature = (p, blocks, nmeas, ncon, max_iter=None, filter_order=None, rel_tol=None, backoff=None))]
#[allow(clippy::too_many_arguments)]
pub fn musyn<'py>(
    py: Python<'py>,
    p: Bound<'py, PyTuple>,
    blocks: Bound<'py, PyList>,
    nmeas: usize,
    ncon: usize,
    max_iter: Option<usize>,
    filter_order: Option<usize>,
    rel_tol: Option<f64>,
    backoff: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let st = structure(&blocks)?;
    let p = system("P", &p)?;
    let mut o = MusynOptions::default();
    if let Some(m) = max_iter {
        o.max_iter = m;
    }
    if let Some(f) = filter_order {
        o.filter_order = f;
    }
    if let Some(t) = rel_tol {
        o.rel_tol = scalar("rel_tol", t, false)?;
    }
    if let Some(b) = backoff {
        let base = hinf_options(None, Some(o.hinf.rel_tol), Some(b), true, None, None)?;
        o.hinf = base;
    }
    let sol = py
        .detach(|| plumb_robust::musyn_with(&p, &st, nmeas, ncon, &o))
        .map_err(|e| robust_err(e, "musyn"))?;
    let d = PyDict::new(py);
    d.set_item("K", system_dict(py, &sol.controller)?)?;
    d.set_item("CL", system_dict(py, &sol.closed_loop)?)?;
    d.set_item("mu_peak", sol.mu_peak)?;
    d.set_item("best", sol.best)?;
    let hist = PyList::empty(py);
    for h in &sol.history {
        let e = PyDict::new(py);
        e.set_item("gamma", h.gamma)?;
        e.set_item("gamma_opt", h.gamma_opt)?;
        e.set_item("scaled_norm", h.scaled_norm)?;
        e.set_item("mu_peak", h.mu_peak)?;
        e.set_item("complex_mu_peak", h.complex_mu_peak)?;
        e.set_item("order", h.order)?;
        e.set_item("filter_orders", PyList::new(py, &h.filter_orders)?)?;
        e.set_item("synthesis_seconds", h.synthesis_seconds)?;
        e.set_item("analysis_seconds", h.analysis_seconds)?;
        hist.append(e)?;
    }
    d.set_item("history", hist)?;
    let stop = match &sol.stop {
        StopReason::MaxIterations => "max_iterations".to_string(),
        StopReason::NoProgress => "no_progress".to_string(),
        StopReason::KStepFailed { iteration, error } => {
            format!("K-step {iteration} failed: {error}")
        }
    };
    d.set_item("stop", stop)?;
    d.set_item("analysis", analysis_dict(py, &sol.analysis)?)?;
    Ok(d)
}

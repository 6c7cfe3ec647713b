//! `hinfsyn`, `h2syn` (python-control's names; plumb-synthesis).

use plumb_synthesis::{Conditioning, HinfOptions, HinfSolution};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{scalar, system, system_dict};
use crate::errors::synthesis_err;

/// The options of `hinfsyn` from its keyword arguments (defaults: plumb's).
#[allow(clippy::too_many_arguments)]
pub fn hinf_options(
    gamma: Option<f64>,
    rel_tol: Option<f64>,
    backoff: Option<f64>,
    conditioning: bool,
    gamma_max: Option<f64>,
    norm_slack: Option<f64>,
) -> PyResult<HinfOptions> {
    let mut o = HinfOptions::default();
    if let Some(g) = gamma {
        o = o.with_gamma(scalar("gamma", g, true)?);
    }
    if let Some(t) = rel_tol {
        o = o.with_rel_tol(scalar("rel_tol", t, true)?);
    }
    if let Some(b) = backoff {
        o = o.with_backoff(scalar("backoff", b, true)?);
    }
    if !conditioning {
        o = o.with_conditioning(Conditioning::Off);
    }
    if let Some(g) = gamma_max {
        o.gamma_max = Some(scalar("gamma_max", g, true)?);
    }
    if let Some(s) = norm_slack {
        o.norm_slack = scalar("norm_slack", s, false)?;
    }
    Ok(o)
}

/// The solution and its certificate as a dict for the Python layer.
pub fn hinf_dict<'py>(
    py: Python<'py>,
    sol: &HinfSolution,
    opts: &HinfOptions,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("K", system_dict(py, &sol.controller)?)?;
    d.set_item("CL", system_dict(py, &sol.closed_loop)?)?;
    d.set_item("gamma", sol.gamma)?;
    d.set_item("gamma_opt", sol.gamma_opt)?;
    d.set_item("achieved_norm", sol.achieved_norm)?;
    d.set_item("peak_frequency", sol.peak_frequency)?;
    d.set_item("closed_loop_stable", sol.closed_loop_stable)?;
    d.set_item("controller_stable", sol.controller_stable)?;
    d.set_item("fastest_pole", sol.fastest_pole)?;
    d.set_item("norm_slack", opts.norm_slack)?;
    d.set_item("rel_tol", opts.rel_tol)?;
    let g = &sol.diagnostics;
    d.set_item("bracket", PyTuple::new(py, [g.bracket.0, g.bracket.1])?)?;
    d.set_item("iterations", g.iterations)?;
    let hist = PyList::empty(py);
    for (level, ok) in &g.history {
        hist.append((level, ok))?;
    }
    d.set_item("history", hist)?;
    let lf = g.last_feasible.as_ref();
    d.set_item("x_residual", lf.and_then(|l| l.x_residual))?;
    d.set_item("y_residual", lf.and_then(|l| l.y_residual))?;
    d.set_item("rho_xy_over_gamma2", lf.and_then(|l| l.rho_xy_over_gamma2))?;
    let c = &sol.conditioning;
    let cd = PyDict::new(py);
    cd.set_item("enabled", c.enabled)?;
    cd.set_item("pole_limit", c.pole_limit)?;
    cd.set_item("level_raised", c.level_raised)?;
    cd.set_item("removed_modes", c.removed_modes)?;
    cd.set_item("reason", c.reason.clone())?;
    d.set_item("conditioning", cd)?;
    Ok(d)
}

/// `hinfsyn(P, nmeas, ncon, ...)` -> dict (controller, closed loop, gamma, certificate).
#[pyfunction]
#[pyo3(signature = (p, nmeas, ncon, gamma=None, rel_tol=None, backoff=None, conditioning=true, gamma_max=None, norm_slack=None))]
#[allow(clippy::too_many_arguments)]
pub fn hinfsyn<'py>(
    py: Python<'py>,
    p: Bound<'py, PyTuple>,
    nmeas: usize,
    ncon: usize,
    gamma: Option<f64>,
    rel_tol: Option<f64>,
    backoff: Option<f64>,
    conditioning: bool,
    gamma_max: Option<f64>,
    norm_slack: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = hinf_options(gamma, rel_tol, backoff, conditioning, gamma_max, norm_slack)?;
    let p = system("P", &p)?;
    let sol = py
        .detach(|| plumb_synthesis::hinfsyn(&p, nmeas, ncon, &opts))
        .map_err(|e| synthesis_err(e, "hinfsyn"))?;
    hinf_dict(py, &sol, &opts)
}

/// `h2syn(P, nmeas, ncon)` -> dict (controller, closed loop, H2 norm two ways).
#[pyfunction]
pub fn h2syn<'py>(
    py: Python<'py>,
    p: Bound<'py, PyTuple>,
    nmeas: usize,
    ncon: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let p = system("P", &p)?;
    let sol = py
        .detach(|| plumb_synthesis::h2syn(&p, nmeas, ncon))
        .map_err(|e| synthesis_err(e, "h2syn"))?;
    let d = PyDict::new(py);
    d.set_item("K", system_dict(py, &sol.controller)?)?;
    d.set_item("CL", system_dict(py, &sol.closed_loop)?)?;
    d.set_item("h2_norm", sol.h2_norm)?;
    d.set_item("h2_norm_formula", sol.h2_norm_formula)?;
    d.set_item("closed_loop_stable", sol.closed_loop_stable)?;
    Ok(d)
}

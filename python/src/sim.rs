//! Exact simulation (plumb-sim): `lsim` behind `forced_response`, and `lsim_batch`.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use plumb_sim::{BatchOptions, Hold, LsimMethod, LsimOptions, LsimPath, LsimReport, Recording};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{arr1, channels, scalar, system, vec1};
use crate::errors::{raise, sim_err};

fn hold(name: &str) -> PyResult<Hold> {
    match name {
        "foh" => Ok(Hold::Foh),
        "zoh" => Ok(Hold::Zoh),
        other => Err(raise(
            "InvalidOptionError",
            format!("hold = {other:?}: expected 'foh' (inputs linear between samples) or 'zoh'"),
        )),
    }
}

fn method(name: &str) -> PyResult<LsimMethod> {
    match name {
        "auto" => Ok(LsimMethod::Auto),
        "dense" => Ok(LsimMethod::Dense),
        "modal" => Ok(LsimMethod::Modal),
        other => Err(raise(
            "InvalidOptionError",
            format!("method = {other:?}: expected 'auto', 'dense' or 'modal'"),
        )),
    }
}

fn report_dict<'py>(py: Python<'py>, r: &LsimReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "path",
        match r.path {
            LsimPath::Dense => "dense",
            LsimPath::Modal => "modal",
        },
    )?;
    d.set_item("fallback", r.fallback.clone())?;
    if let Some(m) = &r.modal {
        d.set_item("modal_condition", m.cond)?;
        d.set_item("modal_residual", m.residual)?;
        d.set_item("error_bound", m.error_bound)?;
    }
    Ok(d)
}

/// Rows `signals[i]` as a 2-D array (signals x samples).
fn rows_array<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> Bound<'py, numpy::PyArray2<f64>> {
    let n = rows.first().map_or(0, Vec::len);
    Array2::from_shape_fn((rows.len(), n), |(i, k)| rows[i][k]).into_pyarray(py)
}

fn options(x0: Option<Vec<f64>>, hold: Hold, record: Recording, method: LsimMethod) -> LsimOptions {
    let mut o = LsimOptions::default()
        .with_record(record)
        .with_method(method);
    o.hold = hold;
    o.x0 = x0;
    o
}

/// `lsim(sys, U, dt, X0, hold, return_x, method)` -> dict(y, x, final_state, report): the
/// exact FOH (or ZOH) recursion, U one row per input sampled at `k dt`.
#[pyfunction]
#[pyo3(signature = (sys, u, dt, x0=None, hold="foh", return_x=false, method="auto"))]
#[allow(clippy::too_many_arguments)]
pub fn lsim<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    u: PyReadonlyArray2<'py, f64>,
    dt: f64,
    x0: Option<PyReadonlyArray1<'py, f64>>,
    hold: &str,
    return_x: bool,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let s = system("sys", &sys)?;
    let u = channels("U", &u)?;
    let dt = scalar("dt", dt, true)?;
    let x0 = x0.as_ref().map(|x| vec1("X0", x)).transpose()?;
    let record = if return_x {
        Recording::StatesAndOutputs
    } else {
        Recording::Outputs
    };
    let opts = options(x0, self::hold(hold)?, record, self::method(method)?);
    let (nx, ny) = (s.nstates(), s.noutputs());
    let h = py
        .detach(|| plumb_sim::lsim_with(&s, &u, dt, &opts))
        .map_err(|e| sim_err(e, "lsim"))?;
    let d = PyDict::new(py);
    if return_x {
        d.set_item("x", rows_array(py, &h.signals[..nx]))?;
        d.set_item("y", rows_array(py, &h.signals[nx..nx + ny]))?;
    } else {
        d.set_item("x", py.None())?;
        d.set_item("y", rows_array(py, &h.signals[..ny]))?;
    }
    d.set_item("final_state", arr1(py, &h.final_state))?;
    match &h.report {
        Some(r) => d.set_item("report", report_dict(py, r)?)?,
        None => d.set_item("report", py.None())?,
    }
    Ok(d)
}

/// `lsim_batch(sys, runs, dt, ...)`: many input histories (each inputs x samples, lengths may
/// differ) through one system on `threads` threads; peaks and RMS per run and signal, final
/// states, histories on request.
#[pyfunction]
#[pyo3(signature = (sys, runs, dt, x0=None, hold="foh", keep_histories=false, threads=0, method="auto"))]
#[allow(clippy::too_many_arguments)]
pub fn lsim_batch<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    runs: Bound<'py, PyList>,
    dt: f64,
    x0: Option<PyReadonlyArray1<'py, f64>>,
    hold: &str,
    keep_histories: bool,
    threads: usize,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let s = system("sys", &sys)?;
    let dt = scalar("dt", dt, true)?;
    let x0 = x0.as_ref().map(|x| vec1("X0", x)).transpose()?;
    let mut inputs = Vec::with_capacity(runs.len());
    for (i, r) in runs.iter().enumerate() {
        let a: PyReadonlyArray2<'_, f64> = r.extract().map_err(|_| {
            raise(
                "DimensionError",
                format!("runs[{i}] must be a 2-D float64 array (inputs x samples)"),
            )
        })?;
        inputs.push(channels(&format!("runs[{i}]"), &a)?);
    }
    let opts = options(
        x0,
        self::hold(hold)?,
        Recording::Outputs,
        self::method(method)?,
    );
    let mut b = BatchOptions::default();
    b.keep_histories = keep_histories;
    b.parallelism = if threads == 0 {
        plumb_dense::Parallelism::Auto
    } else {
        plumb_dense::Parallelism::Rayon { threads }
    };
    let out = py
        .detach(|| plumb_sim::lsim_batch_with(&s, &inputs, dt, &opts, &b))
        .map_err(|e| sim_err(e, "lsim_batch"))?;
    let d = PyDict::new(py);
    d.set_item("names", PyList::new(py, &out.names)?)?;
    d.set_item("dt", out.dt)?;
    d.set_item("lengths", PyList::new(py, &out.lengths)?)?;
    d.set_item("peaks", rows_array(py, &out.peaks))?;
    d.set_item("rms", rows_array(py, &out.rms))?;
    d.set_item("final_states", rows_array(py, &out.final_states))?;
    match &out.histories {
        Some(hs) => {
            let l = PyList::empty(py);
            for h in hs {
                l.append(rows_array(py, &h.signals))?;
            }
            d.set_item("histories", l)?;
        }
        None => d.set_item("histories", py.None())?,
    }
    d.set_item("dense_runs", PyList::new(py, &out.dense_runs)?)?;
    d.set_item("report", report_dict(py, &out.report)?)?;
    Ok(d)
}

/// `dlsim(sys, U, dt, X0, return_x)`: the discrete-time system `x[k+1] = A x[k] + B u[k]`,
/// `y[k] = C x[k] + D u[k]` (plumb-sim's plan built from the given matrices, ZOH form).
#[pyfunction]
#[pyo3(signature = (sys, u, dt, x0=None, return_x=false))]
pub fn dlsim<'py>(
    py: Python<'py>,
    sys: Bound<'py, PyTuple>,
    u: PyReadonlyArray2<'py, f64>,
    dt: f64,
    x0: Option<PyReadonlyArray1<'py, f64>>,
    return_x: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let s = system("sys", &sys)?;
    let u = channels("U", &u)?;
    let dt = scalar("dt", dt, true)?;
    let x0 = x0.as_ref().map(|x| vec1("X0", x)).transpose()?;
    let record = if return_x {
        Recording::StatesAndOutputs
    } else {
        Recording::Outputs
    };
    let (nx, ny) = (s.nstates(), s.noutputs());
    let h = py
        .detach(|| {
            let zero = faer::Mat::zeros(nx, s.ninputs());
            plumb_sim::LsimPlan::from_matrices(&s, s.a.clone(), s.b.clone(), zero, dt, &record)?
                .run(
                    &u,
                    x0.as_deref(),
                    plumb_sim::Divergence::default(),
                    plumb_sim::Kernel::default(),
                )
        })
        .map_err(|e| sim_err(e, "dlsim"))?;
    let d = PyDict::new(py);
    if return_x {
        d.set_item("x", rows_array(py, &h.signals[..nx]))?;
        d.set_item("y", rows_array(py, &h.signals[nx..nx + ny]))?;
    } else {
        d.set_item("x", py.None())?;
        d.set_item("y", rows_array(py, &h.signals[..ny]))?;
    }
    d.set_item("final_state", arr1(py, &h.final_state))?;
    d.set_item("report", py.None())?;
    Ok(d)
}

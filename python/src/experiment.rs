//! `experiment(path, out=None)`: an experiment file run by the application crate's library
//! (the same entry as `plumb experiment`), its summary.json returned as a dict.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::raise;

/// Runs the experiment file at `path` into `out` (default `target/experiments/<name>/` in
/// the current folder, as the installed `plumb` command) -> dict(summary_json, out_dir,
/// warnings, seconds, screen_summary).
#[pyfunction]
#[pyo3(signature = (path, out=None))]
pub fn experiment<'py>(
    py: Python<'py>,
    path: PathBuf,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let result = py.detach(|| -> Result<_, xtask::Error> {
        let exp = xtask::config::load(&path)?;
        let opts = xtask::RunOptions {
            out: out.clone(),
            quiet: true,
            progress: false,
            force: false,
            allow_large: false,
        };
        let dest = xtask::runner::output_dir(&opts, &exp.name, false);
        let warnings: Vec<String> = exp
            .warnings
            .iter()
            .map(|w| w.display(&exp.source))
            .collect();
        let done = xtask::run_experiment(&exp, &dest, &opts)?;
        let json =
            serde_json::to_string(&done.summary).map_err(|e| xtask::Error::NotAvailable {
                what: format!("summary as JSON: {e}"),
            })?;
        Ok((json, done, warnings))
    });
    let (json, done, warnings) = result.map_err(|e| {
        let class = match &e {
            xtask::Error::Config(_) => "ConfigError",
            xtask::Error::InfeasibleGamma { .. } => "InfeasibleError",
            _ => "ExperimentError",
        };
        raise(class, e.to_string())
    })?;
    let d = PyDict::new(py);
    d.set_item("summary_json", json)?;
    d.set_item("out_dir", done.out_dir)?;
    d.set_item("warnings", warnings)?;
    d.set_item("seconds", done.seconds)?;
    d.set_item("screen_summary", done.screen_summary)?;
    Ok(d)
}

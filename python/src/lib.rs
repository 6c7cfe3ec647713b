//! plumb from Python: the extension module `plumb._plumb` (pyo3, abi3 for CPython 3.9+).
//!
//! Each function takes numpy arrays (made 2-D float64 by the Python layer, `plumb/`), copies
//! them into faer matrices, releases the GIL around the computation of the library crates,
//! and returns new numpy arrays in a dict that the Python layer turns into python-control's
//! return values with plumb's certificate as attributes. Errors of the library crates become
//! exceptions of `plumb.errors` with the crates' messages ([`errors`]).

mod assess;
mod building;
mod convert;
mod errors;
mod experiment;
mod lti;
mod records;
mod riccati;
mod robust;
mod sim;
mod synthesis;

use pyo3::prelude::*;

/// mimalloc for the Rust side of the module (faer's matrices, the crates' vectors): glibc's
/// `posix_memalign` and its fastbin consolidation took a third of the CPU time of a 1 x 1
/// `care` call, mimalloc halves the extension's time there (benches/results/python.md). Memory
/// handed to numpy is freed by the same allocator (rust-numpy's owning container); Python's
/// own objects keep Python's allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[pymodule]
fn _plumb(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(riccati::care, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::lqe, m)?)?;
    m.add_function(wrap_pyfunction!(synthesis::hinfsyn, m)?)?;
    m.add_function(wrap_pyfunction!(synthesis::h2syn, m)?)?;
    m.add_function(wrap_pyfunction!(lti::poles, m)?)?;
    m.add_function(wrap_pyfunction!(lti::is_stable, m)?)?;
    m.add_function(wrap_pyfunction!(lti::lft_lower, m)?)?;
    m.add_function(wrap_pyfunction!(lti::balred, m)?)?;
    m.add_function(wrap_pyfunction!(lti::hsvd, m)?)?;
    m.add_function(wrap_pyfunction!(lti::c2d, m)?)?;
    m.add_function(wrap_pyfunction!(lti::hinfnorm, m)?)?;
    m.add_function(wrap_pyfunction!(lti::h2norm, m)?)?;
    m.add_function(wrap_pyfunction!(sim::lsim, m)?)?;
    m.add_function(wrap_pyfunction!(sim::lsim_batch, m)?)?;
    m.add_function(wrap_pyfunction!(sim::dlsim, m)?)?;
    m.add_function(wrap_pyfunction!(robust::mu_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(robust::robstab, m)?)?;
    m.add_function(wrap_pyfunction!(robust::musyn, m)?)?;
    m.add_function(wrap_pyfunction!(building::synchronised_plant, m)?)?;
    m.add_class::<building::PyShearBuilding>()?;
    m.add_class::<building::PyUncertainBuilding>()?;
    m.add_function(wrap_pyfunction!(records::shipped_records, m)?)?;
    m.add_function(wrap_pyfunction!(records::shipped_record, m)?)?;
    m.add_function(wrap_pyfunction!(records::read_at2, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::experiment, m)?)?;
    m.add_function(wrap_pyfunction!(assess::benchmark_measures, m)?)?;
    m.add_function(wrap_pyfunction!(assess::benchmark_ratios, m)?)?;
    m.add_function(wrap_pyfunction!(assess::controller_criteria, m)?)?;
    m.add_function(wrap_pyfunction!(assess::percentiles, m)?)?;
    m.add_function(wrap_pyfunction!(assess::fractile_with_collapse, m)?)?;
    m.add_function(wrap_pyfunction!(assess::fragility_fit, m)?)?;
    m.add_function(wrap_pyfunction!(assess::fit_capacities, m)?)?;
    m.add_function(wrap_pyfunction!(assess::intensity_g, m)?)?;
    m.add_function(wrap_pyfunction!(assess::scaled_drift_ratios, m)?)?;
    m.add_function(wrap_pyfunction!(assess::controller_fragility, m)?)?;
    Ok(())
}

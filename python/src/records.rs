//! The ground-motion records plumb ships (`records/`, provenance in records/README.md),
//! embedded in the extension module so that an installed package finds them without the
//! repository, and PEER AT2 files read from disk.

use plumb_excitation::Record;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::arr1;
use crate::errors::raise;

/// (file name, text) of every shipped AT2 record.
const SHIPPED: [(&str, &str); 6] = [
    (
        "RSN6_IMPVALL_ELC180.AT2",
        include_str!("../../records/RSN6_IMPVALL_ELC180.AT2"),
    ),
    (
        "RSN6_IMPVALL_ELC270.AT2",
        include_str!("../../records/RSN6_IMPVALL_ELC270.AT2"),
    ),
    (
        "RSN6_IMPVALL_ELC-UP.AT2",
        include_str!("../../records/RSN6_IMPVALL_ELC-UP.AT2"),
    ),
    (
        "RSN753_LOMAP_CLS000.AT2",
        include_str!("../../records/RSN753_LOMAP_CLS000.AT2"),
    ),
    (
        "RSN77_SFERN_PUL164.AT2",
        include_str!("../../records/RSN77_SFERN_PUL164.AT2"),
    ),
    (
        "RSN1690_NORTH_SYL360.AT2",
        include_str!("../../records/RSN1690_NORTH_SYL360.AT2"),
    ),
];

fn record_dict<'py>(py: Python<'py>, r: &Record) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", r.name.clone())?;
    d.set_item("dt", r.dt)?;
    d.set_item("accel_mps2", arr1(py, &r.accel_mps2))?;
    d.set_item("pga_mps2", r.pga())?;
    Ok(d)
}

/// Names of the shipped records.
#[pyfunction]
pub fn shipped_records() -> Vec<&'static str> {
    SHIPPED.iter().map(|(n, _)| *n).collect()
}

/// A shipped record by file name -> dict(name, dt, accel_mps2, pga_mps2).
#[pyfunction]
pub fn shipped_record<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let Some((file, text)) = SHIPPED.iter().find(|(n, _)| *n == name) else {
        return Err(raise(
            "InvalidOptionError",
            format!(
                "record {name:?} is not shipped; shipped: {}",
                shipped_records().join(", ")
            ),
        ));
    };
    let r = Record::parse_at2(text, file, None).map_err(|e| raise("RecordError", e.to_string()))?;
    record_dict(py, &r)
}

/// A PEER AT2 file from disk.
#[pyfunction]
pub fn read_at2<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let r = py
        .detach(|| Record::read_at2(&path))
        .map_err(|e| raise("RecordError", e.to_string()))?;
    record_dict(py, &r)
}

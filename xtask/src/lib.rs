//! The plumb experiment runner: `cargo xtask experiment <config.toml>...`.
//!
//! An experiment file (see `configs/README.md`) is parsed and validated completely before any
//! work ([`config`]); then the building model is built, controllers are synthesised, closed
//! loops are simulated under each excitation, metrics computed, and everything is written
//! atomically to the output folder ([`output`]): `summary.json`, `controllers/*.json`,
//! `plants/*.json`, `histories/*.csv`, SVG figures and `report.md`.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

pub mod closed;
pub mod config;
pub mod design;
pub mod error;
pub mod excite;
pub mod figures;
pub mod model;
pub mod output;
pub mod plot;
pub mod progress;
pub mod report;
pub mod runner;
pub mod summary;
pub mod sweeps;

pub use error::Error;
pub use runner::{run_experiment, run_experiments, Completed, RunOptions};

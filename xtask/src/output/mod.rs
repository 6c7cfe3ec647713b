//! The output layer: everything an experiment writes, built at the end from the stages'
//! results. summary.json's view of the results ([`write::designs`], the run summaries and
//! the captions), report.md ([`report`]), the figures ([`figures`], drawn with [`plot`] in
//! the controllers' colours of [`look`]), the CSV and JSON files ([`write`]) and the output
//! folder written atomically ([`staging`]). Nothing below this module imports it
//! (xtask/tests/layers.rs); only the orchestration (runner, shard, slurm) calls it.

pub mod captions;
pub mod device_figures;
pub mod device_report;
pub mod figures;
pub mod general;
pub mod hinge_figures;
pub mod ida_figures;
pub mod ida_report;
pub mod look;
pub mod plot;
pub mod report;
pub mod sections;
pub mod staging;
pub mod write;

pub use staging::*;

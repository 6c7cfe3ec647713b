//! The plumb experiment runner behind `plumb experiment <config.toml>...` (and
//! `cargo xtask experiment`).
//!
//! Data flows one way:
//!
//! ```text
//! config.toml --config::load--> Experiment   (plumb types: building, actuators, sensors,
//!                                             alpha, HinfOptions, records; indices, warnings)
//!   --design--> Designed per controller      (plant::plant + plumb-synthesis)
//!   --closed_loop--> RunLoop per controller  (plumb-sim ClosedLoop / NonlinearClosedLoop;
//!                                             evaluation: EvaluationLoop for real devices
//!                                             and the yielding building)
//!   --run--> RunResult per (controller, excitation): named histories with units, metrics
//!   --sweeps--> Monte Carlo, trade-off
//!   --figures / report / write / output--> summary.json, report.md, SVG, CSV, JSON
//! ```
//!
//! [`runner`] orchestrates; it is the only module that knows every step. Everything is
//! written atomically to the output folder ([`output`]).

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

pub mod buildable;
pub mod captions;
pub mod closed_loop;
pub mod config;
pub mod criteria;
pub mod design;
pub mod device_figures;
pub mod device_report;
pub mod error;
pub mod evaluation;
pub mod excite;
pub mod figures;
pub mod freq;
pub mod ida;
pub mod look;
pub mod model;
pub mod mu;
pub mod output;
pub mod perturbed;
pub mod plant;
pub mod plot;
pub mod progress;
pub mod report;
pub mod robustness;
pub mod run;
pub mod runner;
pub mod shard;
pub mod shipped;
pub mod slurm;
pub mod summary;
pub mod sweeps;
pub mod units;
pub mod write;

pub use error::Error;
pub use runner::{run_experiment, run_experiments, Completed, RunOptions};

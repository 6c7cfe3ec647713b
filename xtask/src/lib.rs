//! The plumb experiment runner behind `plumb experiment <config.toml>...` (and
//! `cargo xtask experiment`).
//!
//! Data flows one way; each stage returns its own result and none writes back into an
//! earlier one's:
//!
//! ```text
//! config.toml --config::load--> Experiment   (plumb types: building, actuators, sensors,
//!                                             alpha, HinfOptions, records; indices, warnings)
//!   --design--> Designed per controller      (plant::plant + plumb-synthesis)
//!   --mu, perturbed--> units::Assessed       (mu analysis, controller fragility, the
//!                                             nominal loop's verdict) per controller
//!   --closed_loop--> RunLoop per controller  (plumb-sim ClosedLoop / NonlinearClosedLoop;
//!                                             evaluation: EvaluationLoop for real devices
//!                                             and the yielding building)
//!   --run--> RunResult per (controller, excitation): named histories with units, metrics
//!   --sweeps, ida--> Monte Carlo, trade-off, IDA
//!   --output--> summary.json (built once: the run summaries with their baselines, the
//!               captions), report.md, SVG, CSV, JSON
//! ```
//!
//! [`runner`] orchestrates; it and [`shard`] (and [`slurm`]) are the only modules that call
//! the output layer [`output`], which writes everything atomically.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

pub mod budget;
pub mod buildable;
pub mod closed_loop;
pub mod config;
pub mod criteria;
pub mod design;
pub mod designed;
pub mod error;
pub mod evaluation;
pub mod excite;
pub mod freq;
pub mod general;
pub mod history;
pub mod ida;
pub mod model;
pub mod mu;
pub mod out_dir;
pub mod output;
pub mod perturbed;
pub mod plant;
pub mod progress;
pub mod robustness;
pub mod run;
pub mod runner;
pub mod shard;
pub mod shipped;
pub mod slurm;
pub mod summary;
pub mod sweeps;
pub mod units;

pub use error::Error;
pub use runner::{
    run_experiment, run_experiments, run_general, Completed, GeneralCompleted, RunOptions,
};

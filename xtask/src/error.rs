//! Errors of the experiment runner: each names the experiment part at fault; errors raised
//! while running name the config file and the table (`[[controllers]] name = "x"`) and say
//! what to try.

use std::path::PathBuf;

use crate::config::{ConfigError, Origin};

/// The hint of an infeasible fixed gamma: the optimum, when the gamma iteration found one.
fn gamma_hint(gamma_opt: &Option<f64>) -> String {
    match gamma_opt {
        Some(g) => format!(
            "the gamma iteration finds gamma_opt = {g:.6} for this plant: set `gamma` at or above it (e.g. {:.4}), or remove `gamma` to build at the optimum",
            g * 1.05
        ),
        None => "raise `gamma`, or remove it to let the gamma iteration find the optimum".into(),
    }
}

/// Everything that can stop an experiment. Nothing is written when one occurs.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The experiment file is invalid (located by line and column).
    #[error("{0}")]
    Config(#[from] ConfigError),
    /// Building the structural model failed.
    #[error("structure: {context}: {source}")]
    Structure {
        context: String,
        source: plumb_structure::StructureError,
    },
    /// A ground-motion signal could not be made.
    #[error("excitation `{excitation}`: {detail}")]
    Excitation { excitation: String, detail: String },
    /// A controller could not be designed.
    #[error("{origin}: {detail}\n  hint: {hint}")]
    Design {
        origin: Box<Origin>,
        controller: String,
        detail: String,
        hint: String,
    },
    /// A fixed H-infinity level is not achievable.
    #[error("{origin}: fixed gamma = {gamma} is infeasible: {detail}\n  hint: {}", gamma_hint(.gamma_opt))]
    InfeasibleGamma {
        origin: Box<Origin>,
        controller: String,
        gamma: f64,
        /// The optimum found by the gamma iteration on the same plant, if it succeeded.
        gamma_opt: Option<f64>,
        detail: String,
    },
    /// A simulation failed.
    #[error("{origin}: run `{run}`: simulation failed: {detail}")]
    Simulation {
        origin: Box<Origin>,
        run: String,
        detail: String,
    },
    /// A result contained a non-finite number.
    #[error("{what}: non-finite value ({detail}); nothing written")]
    NonFinite { what: String, detail: String },
    /// A library piece the experiment needs failed where it should not.
    #[error("not available: {what}")]
    NotAvailable { what: String },
    /// Writing results failed.
    #[error("{0}")]
    Output(#[from] OutputError),
    /// Drawing a figure failed.
    #[error("{0}")]
    Plot(#[from] PlotError),
    /// A general-building experiment (a `[building]` table) without `[ida]` given to sharding
    /// or Slurm: its shardable units are the IDA's.
    #[error("{}: a `[building]` experiment (general building) without `[ida]` cannot be sharded: `--shard` (and a Slurm array's SLURM_ARRAY_TASK_ID) and `plumb slurm` split a general building's IDA units, and this experiment has none\n  hint: run it whole, `plumb experiment {}` (inside a Slurm array task: `--shard none`)", file.display(), file.display())]
    GeneralNotShardable { file: PathBuf },
    /// A shard cannot be run or shards cannot be merged (what is missing, doubled or
    /// mismatched).
    #[error("{0}")]
    Shard(String),
    /// A shard's contents disagree with its config (a list of the wrong length, an index out
    /// of range, a number not finite): refused before anything is written.
    #[error("{0}")]
    ShardContent(#[from] ShardError),
}

/// The results of parallel work, or the error of the first item that failed in the
/// experiment's order (so the error reported does not depend on the thread schedule).
pub fn first_error<T>(results: Vec<Result<T, Error>>) -> Result<Vec<T>, Error> {
    results.into_iter().collect()
}

/// Output errors.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: non-finite value at `{at}`; refusing to write NaN or infinity")]
    NonFinite { file: String, at: String },
    #[error("{file}: cannot serialise: {detail}")]
    Serialise { file: String, detail: String },
    /// The output folder is refused or cannot be replaced ([`crate::out_dir`]).
    #[error("{0}")]
    Dir(#[from] crate::out_dir::OutDirError),
}

/// Plotting errors (drawing or bad data).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("figure `{figure}`: series `{series}` has a non-finite value at point {index}")]
    NonFinite {
        figure: String,
        series: String,
        index: usize,
    },
    #[error("figure `{figure}`: nothing to draw")]
    Empty { figure: String },
    #[error("figure `{figure}`: drawing failed: {detail}")]
    Draw { figure: String, detail: String },
}

/// A shard whose contents disagree with its config, found at merge before anything is
/// written. The hashes catch edits and damage; these checks hold against a file whose hashes
/// were recomputed after an edit.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// The shard's own numbers (its index, count, units) disagree with the config.
    #[error("`{}`: field `{field}`: {what}; run its shard again", file.display())]
    Header {
        file: PathBuf,
        field: String,
        what: String,
    },
    /// A unit's result has a list of the wrong length, an index out of range or a number that
    /// is not finite.
    #[error("`{}`: unit {unit}: field `{field}`: {what}; run its shard again", file.display())]
    Unit {
        file: PathBuf,
        unit: String,
        field: String,
        what: String,
    },
}

//! Errors of the experiment runner: each names the experiment part at fault.

use crate::config::ConfigError;
use crate::output::OutputError;
use crate::plot::PlotError;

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
    /// A ground-motion record could not be read or transformed.
    #[error("excitation `{excitation}`: {detail}")]
    Excitation { excitation: String, detail: String },
    /// A controller could not be designed.
    #[error("controller `{controller}`: {detail}")]
    Design { controller: String, detail: String },
    /// A fixed H-infinity level is not achievable.
    #[error("controller `{controller}`: fixed gamma = {gamma} is infeasible: {detail}\n  hint: raise `gamma`, or remove it to let the gamma iteration find the optimum")]
    InfeasibleGamma {
        controller: String,
        gamma: f64,
        detail: String,
    },
    /// A simulation failed.
    #[error("run `{run}`: simulation failed: {detail}")]
    Simulation { run: String, detail: String },
    /// A result contained a non-finite number.
    #[error("{what}: non-finite value ({detail}); nothing written")]
    NonFinite { what: String, detail: String },
    /// A library piece the experiment needs has not been implemented.
    #[error("not available: {what}")]
    NotAvailable { what: String },
    /// Writing results failed.
    #[error("{0}")]
    Output(#[from] OutputError),
    /// Drawing a figure failed.
    #[error("{0}")]
    Plot(#[from] PlotError),
}

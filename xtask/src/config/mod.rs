//! Experiment files: parsing (serde, unknown fields and keywords rejected with the nearest
//! known one suggested) and validation of every value before any work is done. The validated
//! [`Experiment`] holds plumb's own types and indices; it is what the runner consumes.

mod devices;
mod error;
mod experiment;
mod raw;
mod suggest;
mod validate;

pub use devices::{Devices, EvaluationSettings, MrSizing, Yielding};
pub use error::{ConfigError, ConfigErrorKind, Locator, Origin, Warning};
pub use experiment::{
    Controller, ControllerFragility, CriteriaOptions, Design, Device, Digital, Excitation,
    Experiment, Figure, FigureKind, Filter, Fragility, Ida, IntensityMeasure, MonteCarlo, Motion,
    MuDesign, Reduction, Regulated, Response, Robustness, RunKey, Structure, Suite, Tradeoff,
    Unmodelled,
};
pub use raw::{Distribution, EnvelopeKind, LoopAxis, Quantity, RawConfig};
pub use suggest::{edit_distance, nearest};

use std::path::{Path, PathBuf};

/// Reads, parses and validates an experiment file.
pub fn load(path: &Path) -> Result<Experiment, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.to_owned(),
        line: 0,
        column: 0,
        field: String::new(),
        kind: ConfigErrorKind::Io,
        message: format!("cannot read the experiment file: {e}"),
        hint: None,
    })?;
    parse(path, &text)
}

/// Parses and validates experiment text; `path` names it in errors and anchors relative
/// record paths.
pub fn parse(path: &Path, text: &str) -> Result<Experiment, ConfigError> {
    let loc = Locator {
        file: path.to_owned(),
        text: text.to_owned(),
    };
    let raw: RawConfig = toml::from_str(text).map_err(|e| loc.from_toml(&e))?;
    validate::validate(&loc, raw)
}

/// Where a record named in a config comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecordLocation {
    /// A file on disk.
    File(PathBuf),
    /// A record shipped with plumb (compiled into the application, [`crate::shipped`]), by
    /// file name.
    Shipped(&'static str),
}

/// The files a relative record path is looked up as, in order: beside the config file, in
/// its parent folder (the repository root for `configs/x.toml`), in the current directory,
/// and in `$PLUMB_RECORDS_DIR` (by file name) when that is set.
fn record_candidates(config: &Path, file: &str) -> Vec<PathBuf> {
    let p = Path::new(file);
    let mut candidates: Vec<PathBuf> = Vec::new();
    let mut add = |c: PathBuf| {
        if !candidates.contains(&c) {
            candidates.push(c);
        }
    };
    if p.is_absolute() {
        add(p.to_owned());
        return candidates;
    }
    let dir = config
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    add(dir.join(p));
    if dir == Path::new(".") {
        add(Path::new("..").join(p));
    } else if let Some(parent) = dir.parent() {
        add(parent.join(p));
    }
    add(p.to_owned());
    if let (Some(env), Some(name)) = (std::env::var_os("PLUMB_RECORDS_DIR"), p.file_name()) {
        if !env.is_empty() {
            add(PathBuf::from(env).join(name));
        }
    }
    candidates
}

/// The file a record path names: the first of [`record_candidates`] that exists; when none
/// does, every path tried.
pub fn resolve_path(config: &Path, file: &str) -> Result<PathBuf, Vec<PathBuf>> {
    let candidates = record_candidates(config, file);
    match candidates.iter().find(|c| c.is_file()) {
        Some(c) => Ok(c.clone()),
        None => Err(candidates),
    }
}

/// Where the record `file` of a config comes from: a file found by [`resolve_path`], else,
/// for a relative path whose file name is that of a shipped record, the record plumb ships
/// (compiled in, so an installed `plumb` runs a copy of a shipped config from any folder);
/// when neither, every path tried.
pub fn locate_record(config: &Path, file: &str) -> Result<RecordLocation, Vec<PathBuf>> {
    let tried = match resolve_path(config, file) {
        Ok(p) => return Ok(RecordLocation::File(p)),
        Err(t) => t,
    };
    let p = Path::new(file);
    let shipped = (!p.is_absolute())
        .then(|| p.file_name().and_then(|n| n.to_str()))
        .flatten()
        .and_then(crate::shipped::name);
    shipped.map(RecordLocation::Shipped).ok_or(tried)
}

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
pub use raw::{
    Distribution, EnvelopeKind, LoopAxis, Quantity, RawConfig, RawControllerFragility,
    RawFragility, RawIda,
};
pub use suggest::{edit_distance, nearest};
pub use validate::{
    controller_fragility, general_ida, is_file_name, limits, num, Budget, FragilityDefaults,
    Limits, LoadOptions, FILE_NAME_HINT,
};

use std::path::{Path, PathBuf};

/// Reads, parses and validates an experiment file (plumb's default limits).
pub fn load(path: &Path) -> Result<Experiment, ConfigError> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with the command line's options (`--allow-large`).
pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Experiment, ConfigError> {
    let text = read_text(path)?;
    parse_with(path, &text, opts)
}

/// The largest experiment file read (a config is kilobytes; this bounds what a wrong path
/// such as `/dev/zero` can cost).
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// Reads an experiment file: a regular file (not a folder, FIFO or device) of at most
/// [`MAX_CONFIG_BYTES`], in UTF-8.
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let fail = |message: String| ConfigError {
        file: path.to_owned(),
        line: 0,
        column: 0,
        field: String::new(),
        kind: ConfigErrorKind::Io,
        message,
        hint: None,
    };
    let meta = std::fs::metadata(path)
        .map_err(|e| fail(format!("cannot read the experiment file: {e}")))?;
    if !meta.is_file() {
        return Err(fail(format!(
            "cannot read the experiment file: it is {}, not a regular file",
            if meta.is_dir() {
                "a folder"
            } else {
                "a FIFO, socket or device"
            }
        )));
    }
    let too_large = || {
        fail(format!(
            "the experiment file is larger than {} MiB: not an experiment file",
            MAX_CONFIG_BYTES >> 20
        ))
    };
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_CONFIG_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| fail(format!("cannot read the experiment file: {e}")))?;
    if bytes.len() as u64 > MAX_CONFIG_BYTES {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|e| {
        fail(format!(
            "cannot read the experiment file: not UTF-8 text ({e})"
        ))
    })
}

/// Parses and validates experiment text; `path` names it in errors and anchors relative
/// record paths.
pub fn parse(path: &Path, text: &str) -> Result<Experiment, ConfigError> {
    parse_with(path, text, &LoadOptions::default())
}

/// [`parse`] with the command line's options (`--allow-large`).
pub fn parse_with(path: &Path, text: &str, opts: &LoadOptions) -> Result<Experiment, ConfigError> {
    let loc = Locator {
        file: path.to_owned(),
        text: text.to_owned(),
    };
    let raw: RawConfig = toml::from_str(text).map_err(|e| loc.from_toml(&e))?;
    validate::validate(&loc, raw, opts)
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
    // the first that exists: a folder, FIFO or device there is refused when read, by name,
    // rather than reported as not found
    match candidates.iter().find(|c| c.exists()) {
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

//! Typed errors of the crate.

use std::path::PathBuf;

/// An error reading or transforming a ground-motion [`Record`](crate::Record).
///
/// Every variant about a file names the file and, where it applies, the 1-based line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The file could not be opened or read.
    #[error("cannot read record file {path}: {source}")]
    Unreadable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A header line or header field is missing or unreadable.
    #[error(
        "{path}, line {line}: missing or unreadable header field {field} (line reads {text:?})"
    )]
    MissingHeader {
        path: PathBuf,
        line: usize,
        field: &'static str,
        text: String,
    },
    /// The units could not be recognised (AT2 units line, or no units given for a text file).
    #[error("{path}, line {line}: unknown units {text:?} (expected g, gal, or m, cm, mm, in or ft per s^2: m/s^2, m/s2, m_s2, mps2, cm/s2, in/s2, ...)")]
    UnknownUnits {
        path: PathBuf,
        line: usize,
        text: String,
    },
    /// A text file's header line that does not describe its columns: more or fewer names
    /// than columns, the time column not in seconds, the columns the wrong way round.
    #[error("{path}, line {line}: header {text:?}: {what}")]
    BadHeader {
        path: PathBuf,
        line: usize,
        text: String,
        what: String,
    },
    /// Units given for a file whose header names other units.
    #[error("{path}, line {line}: the header {text:?} names the acceleration in {named}, but {given} was given")]
    UnitsMismatch {
        path: PathBuf,
        line: usize,
        text: String,
        /// The units given and the header's, as plumb writes them (`g`, `m/s^2`, ...).
        given: String,
        named: String,
    },
    /// The file ended before all the declared values were read.
    #[error("{path}, line {line}: data truncated: the header declares {expected} values, the file ends after {found}")]
    Truncated {
        path: PathBuf,
        line: usize,
        expected: usize,
        found: usize,
    },
    /// More values than the header's NPTS.
    #[error("{path}, line {line}: NPTS = {npts} but the file holds {found} values")]
    NptsMismatch {
        path: PathBuf,
        line: usize,
        npts: usize,
        found: usize,
    },
    /// A token that is not a number.
    #[error("{path}, line {line}: not a number: {token:?}")]
    NonNumeric {
        path: PathBuf,
        line: usize,
        token: String,
    },
    /// A number that is infinite or NaN.
    #[error("{path}, line {line}: non-finite value {token:?}")]
    NonFinite {
        path: PathBuf,
        line: usize,
        token: String,
    },
    /// A row of a text file with a different number of columns than the first data row.
    #[error("{path}, line {line}: {found} columns, expected {expected}")]
    ColumnCount {
        path: PathBuf,
        line: usize,
        expected: usize,
        found: usize,
    },
    /// A text file with more than two columns.
    #[error("{path}, line {line}: {found} columns; a record has one (acceleration) or two (time, acceleration)")]
    TooManyColumns {
        path: PathBuf,
        line: usize,
        found: usize,
    },
    /// A time stamp that does not increase.
    #[error("{path}, line {line}: time {time} s does not increase (previous {previous} s)")]
    NonIncreasingTime {
        path: PathBuf,
        line: usize,
        previous: f64,
        time: f64,
    },
    /// A time stamp off the uniform grid of the file.
    #[error("{path}, line {line}: non-uniform time step: t = {time} s, expected {expected} s on the grid of step {dt} s")]
    NonUniformTime {
        path: PathBuf,
        line: usize,
        time: f64,
        expected: f64,
        dt: f64,
    },
    /// A one-column text file was read without a time step.
    #[error("{path}: one-column record needs a time step (dt)")]
    MissingDt { path: PathBuf },
    /// The given time step disagrees with the time column of a two-column file.
    #[error("{path}: the given dt = {given} s disagrees with the file's time step {file} s")]
    DtMismatch {
        path: PathBuf,
        given: f64,
        file: f64,
    },
    /// The file holds no data values.
    #[error("{path}: no data values")]
    Empty { path: PathBuf },
    /// A parameter of a record operation or constructor is out of range.
    #[error("record {record:?}: invalid {name} = {value}: {requirement}")]
    InvalidParameter {
        record: String,
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
}

/// An invalid parameter of a generator in [`stochastic`](crate::stochastic) or
/// [`uncertainty`](crate::uncertainty).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid {name} = {value}: {requirement}")]
pub struct ParameterError {
    /// The parameter, in the field's words (`omega_g`, `zeta_f`, `t1`, ...).
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// What it must satisfy.
    pub requirement: &'static str,
}

pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), ParameterError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParameterError {
            name,
            value,
            requirement,
        })
    }
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), ParameterError> {
    check(name, value, value > 0.0, "must be positive and finite")
}

pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), ParameterError> {
    check(name, value, value >= 0.0, "must be non-negative and finite")
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<(), ParameterError> {
    check(name, value, true, "must be finite")
}

//! plumb-excitation: the inputs of a seismic-control study.
//!
//! - [`Record`]: ground-motion records (PEER NGA `.AT2`, plain text) in m/s^2, PGA scaling,
//!   linear resampling, time windows. The project's records are in the repository's `records/`
//!   folder (see its README for provenance); [`default_record`], El Centro 1940 N-S, is the one
//!   this crate compiles in (its file lives in the crate, `crates/excitation/records/`, so the
//!   crate builds on its own; `records/` links to it).
//! - [`stochastic`]: Kanai-Tajimi and Clough-Penzien filtered white noise, amplitude envelopes,
//!   band-limited white noise, harmonic and swept-sine inputs, all reproducible from a seed.
//! - [`uncertainty`]: the unmodelled-dynamics input f(t), bounded random alternatives, sensor
//!   noise, and seeded parameter samples (mass, stiffness, damping factors).
//! - [`spectral`]: power spectral density estimates (periodogram, Welch) in the PSD convention
//!   of [`stochastic`].
//! - [`spectrum`]: elastic response spectra (SD, PSV, PSA = Sa(T), peak absolute acceleration)
//!   by the exact piecewise-linear recursion of Nigam & Jennings (1969).
//!
//! ```
//! use plumb_excitation::stochastic::{kanai_tajimi_with, Envelope, FilteredNoiseOptions, KanaiTajimi, TimeGrid};
//! use plumb_excitation::uncertainty::UnmodelledInput;
//! use plumb_excitation::{default_record, G};
//!
//! // El Centro 1940 N-S in m/s^2, scaled to 0.4 g
//! let elc = default_record()?.scaled_to_pga(0.4 * G)?;
//! // the seed paper's f(t) = 0.02 sin(10 t) on the same samples
//! let f = UnmodelledInput::seed_paper().sample(elc.grid())?;
//! assert_eq!(f.len(), elc.len());
//! // a 20 s Kanai-Tajimi motion with a Saragoni-Hart envelope, seed 7, then scaled to 0.3 g
//! let opts =
//!     FilteredNoiseOptions::default().with_envelope(Envelope::saragoni_hart_boore(0.2, 0.05, 20.0)?);
//! let kt = kanai_tajimi_with(&KanaiTajimi::firm_soil(1.0), TimeGrid::new(0.01, 20.0)?, &opts, 7)?;
//! let kt = kt.scaled_to_pga(0.3 * G)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! All random generators use `rand_chacha::ChaCha20Rng`; a result depends only on the seed (and,
//! for indexed draws, the index), never on the thread or on the order of calls.

mod error;
mod grid;
mod read;
mod record;
mod rng;
pub mod spectral;
pub mod spectrum;
pub mod stochastic;
pub mod uncertainty;

use std::path::PathBuf;

pub use error::{ParameterError, RecordError};
pub use read::ReadOptions;
pub use record::{Record, Units, G};

/// File name of the default earthquake: El Centro 1940 N-S (Imperial Valley-02, El Centro
/// Array #9, component 180), PGA 0.2808 g, 5372 points at 0.01 s; in the repository's
/// `records/` folder (a link to this crate's copy).
pub const DEFAULT_RECORD: &str = "RSN6_IMPVALL_ELC180.AT2";

/// The names of the records shipped in the repository's `records/` (the plumb application
/// compiles every one of them in; this crate only [`DEFAULT_RECORD`]).
pub const SHIPPED_RECORDS: [&str; 7] = [
    "RSN6_IMPVALL_ELC180.AT2",
    "RSN6_IMPVALL_ELC270.AT2",
    "RSN6_IMPVALL_ELC-UP.AT2",
    "elcentro_chopra.csv",
    "RSN753_LOMAP_CLS000.AT2",
    "RSN77_SFERN_PUL164.AT2",
    "RSN1690_NORTH_SYL360.AT2",
];

/// The text of [`DEFAULT_RECORD`] (PEER AT2), compiled in from this crate's own
/// `records/` folder: no file is needed at run time, and the crate packages on its own.
pub const DEFAULT_RECORD_TEXT: &str = include_str!("../records/RSN6_IMPVALL_ELC180.AT2");

/// The folder of the records at run time: `$PLUMB_RECORDS_DIR` if set, else `records` in the
/// current directory (a repository checkout's root). Nothing is located at compile time: a
/// program built from a clone does not depend on the clone.
pub fn records_dir() -> PathBuf {
    match std::env::var_os("PLUMB_RECORDS_DIR") {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => PathBuf::from("records"),
    }
}

/// Path of a record by file name in [`records_dir`].
pub fn shipped_record_path(name: &str) -> PathBuf {
    records_dir().join(name)
}

/// The default earthquake, [`DEFAULT_RECORD`] (El Centro 1940 N-S), in m/s^2 at its own 0.01 s
/// step. Compiled into the library, so it needs no file at run time; `source` is set to its path
/// in [`records_dir`] (which need not exist).
pub fn default_record() -> Result<Record, RecordError> {
    let mut r = Record::parse_at2(DEFAULT_RECORD_TEXT, DEFAULT_RECORD, None)?;
    r.source = Some(shipped_record_path(DEFAULT_RECORD));
    Ok(r)
}

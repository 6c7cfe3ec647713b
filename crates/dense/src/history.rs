//! Time histories as `&[Vec<f64>]`, one `Vec` per signal (floor, story or actuator, floor 1
//! first), each holding that signal's samples over time (the layout plumb-sim returns and
//! `lsim` takes): the one validation every crate that reads them applies.

use std::fmt;

/// Why a history was refused by [`validate_history`] (`what` names the history).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum HistoryError {
    /// A time history has no signals or no samples.
    Empty { what: &'static str },
    /// A time history holds a NaN or infinity (signal and step 0-based).
    NonFinite {
        what: &'static str,
        signal: usize,
        step: usize,
    },
    /// The signals of one history differ in length.
    Ragged {
        what: &'static str,
        signal: usize,
        expected: usize,
        found: usize,
    },
}

impl fmt::Display for HistoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty { what } => write!(f, "history {what} is empty"),
            Self::NonFinite { what, signal, step } => {
                write!(
                    f,
                    "history {what}: signal {signal}, step {step} is not finite"
                )
            }
            Self::Ragged {
                what,
                signal,
                expected,
                found,
            } => write!(
                f,
                "history {what}: signal {signal} has {found} samples, signal 0 has {expected}"
            ),
        }
    }
}

impl std::error::Error for HistoryError {}

/// Checks a history: nonempty, rectangular, finite. Returns the number of samples.
///
/// ```
/// use plumb_dense::{validate_history, HistoryError};
///
/// assert_eq!(validate_history(&[vec![0.0, 1.0], vec![2.0, 3.0]], "q"), Ok(2));
/// assert!(matches!(
///     validate_history(&[vec![0.0, 1.0], vec![2.0]], "q"),
///     Err(HistoryError::Ragged { signal: 1, expected: 2, found: 1, .. })
/// ));
/// ```
pub fn validate_history(h: &[Vec<f64>], what: &'static str) -> Result<usize, HistoryError> {
    if h.is_empty() || h[0].is_empty() {
        return Err(HistoryError::Empty { what });
    }
    let len = h[0].len();
    for (s, sig) in h.iter().enumerate() {
        if sig.len() != len {
            return Err(HistoryError::Ragged {
                what,
                signal: s,
                expected: len,
                found: sig.len(),
            });
        }
        if let Some(step) = sig.iter().position(|v| !v.is_finite()) {
            return Err(HistoryError::NonFinite {
                what,
                signal: s,
                step,
            });
        }
    }
    Ok(len)
}

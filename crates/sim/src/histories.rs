use crate::{LsimReport, SimError};

/// Time histories: one `Vec` per signal (column-major over time), with names and units.
///
/// `signals[i][k]` is signal `names[i]` at time `t[k]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Histories {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// One name per signal.
    pub names: Vec<String>,
    /// One unit per signal (`""` where unknown).
    pub units: Vec<String>,
    /// One history per signal, each `t.len()` long.
    pub signals: Vec<Vec<f64>>,
    /// The state at the last sample time (of the system simulated, in its own coordinates).
    pub final_state: Vec<f64>,
    /// For exact LTI simulations ([`crate::lsim`], [`crate::LsimPlan`]): the recursion that
    /// ran (dense or modal) and its diagnostics; `None` otherwise.
    pub report: Option<LsimReport>,
}

/// Result of [`crate::lsim`]: the same container.
pub type Lsim = Histories;

impl Histories {
    /// Number of time samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no time samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of signals.
    pub fn nsignals(&self) -> usize {
        self.signals.len()
    }

    /// Index of a signal by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A signal by name.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.index(name).map(|i| self.signals[i].as_slice())
    }

    /// A signal by name, or a typed error naming it.
    pub fn signal(&self, name: &str) -> Result<&[f64], SimError> {
        self.get(name).ok_or_else(|| SimError::UnknownSignal {
            what: "signal",
            name: name.to_string(),
        })
    }

    /// Peak absolute value of each signal.
    pub fn peaks(&self) -> Vec<f64> {
        self.signals
            .iter()
            .map(|s| s.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
            .collect()
    }

    /// Peak absolute value of one signal by name.
    pub fn peak(&self, name: &str) -> Option<f64> {
        self.get(name)
            .map(|s| s.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
    }

    /// Root-mean-square value of each signal.
    pub fn rms(&self) -> Vec<f64> {
        self.signals
            .iter()
            .map(|s| {
                if s.is_empty() {
                    0.0
                } else {
                    (s.iter().map(|v| v * v).sum::<f64>() / s.len() as f64).sqrt()
                }
            })
            .collect()
    }

    /// Sample `k` of every signal, in signal order.
    pub fn row(&self, k: usize) -> Vec<f64> {
        self.signals.iter().map(|s| s[k]).collect()
    }
}

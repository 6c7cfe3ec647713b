//! Synchronisation errors as signals over time.
//!
//! Histories are `&[Vec<f64>]` with **one `Vec` per floor**, each holding that floor's samples
//! over time (the layout of `plumb-structure::metrics` and of `lsim` outputs). Input must be
//! nonempty, rectangular and finite.

use crate::{coupling_matrix, Alpha, SyncError};

/// plumb-dense's history rule (nonempty, rectangular, finite), shared with plumb-structure.
fn validate(h: &[Vec<f64>], what: &'static str) -> Result<usize, SyncError> {
    Ok(plumb_dense::validate_history(h, what)?)
}

/// Drift histories eps_j(t) = q_j(t) - q_{j-1}(t), q_0 = 0 (T q of the seed's eq. 3).
pub fn drift_history(q: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SyncError> {
    validate(q, "displacement")?;
    Ok((0..q.len())
        .map(|j| {
            if j == 0 {
                q[0].clone()
            } else {
                q[j].iter().zip(&q[j - 1]).map(|(a, b)| a - b).collect()
            }
        })
        .collect())
}

/// Coupled-error histories E_c(t) = (I + alpha T) q(t) (the seed's eq. 4 with e = q).
pub fn coupled_error_history(q: &[Vec<f64>], alpha: &Alpha) -> Result<Vec<Vec<f64>>, SyncError> {
    let len = validate(q, "displacement")?;
    let n = q.len();
    let c = coupling_matrix(n, alpha)?;
    Ok((0..n)
        .map(|i| {
            (0..len)
                .map(|k| (0..n).map(|j| c[(i, j)] * q[j][k]).sum())
                .collect()
        })
        .collect())
}

/// Peak |x| and RMS sqrt(mean x^2) of each signal.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalStats {
    pub peak: Vec<f64>,
    pub rms: Vec<f64>,
}

/// Peak and RMS of each signal of a history.
pub fn signal_stats(h: &[Vec<f64>]) -> Result<SignalStats, SyncError> {
    let len = validate(h, "signal")?;
    Ok(SignalStats {
        peak: h
            .iter()
            .map(|s| s.iter().fold(0.0f64, |a, v| a.max(v.abs())))
            .collect(),
        rms: h
            .iter()
            .map(|s| (s.iter().map(|v| v * v).sum::<f64>() / len as f64).sqrt())
            .collect(),
    })
}

/// Drift and coupled-error histories of a displacement history, with their statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct SyncErrors {
    pub drift: Vec<Vec<f64>>,
    pub coupled: Vec<Vec<f64>>,
    pub drift_stats: SignalStats,
    pub coupled_stats: SignalStats,
}

impl SyncErrors {
    /// Computes all synchronisation signals of a displacement history.
    pub fn from_displacements(q: &[Vec<f64>], alpha: &Alpha) -> Result<Self, SyncError> {
        let drift = drift_history(q)?;
        let coupled = coupled_error_history(q, alpha)?;
        Ok(Self {
            drift_stats: signal_stats(&drift)?,
            coupled_stats: signal_stats(&coupled)?,
            drift,
            coupled,
        })
    }
}

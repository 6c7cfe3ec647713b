//! plumb-sync: synchronisation error shaping for structural control (the seed paper's
//! section 2).
//!
//! - [`drift_operator`]: T of the seed's eq. 3, (T q)_j = q_j - q_{j-1};
//! - [`Alpha`], [`coupling_matrix`]: I + alpha T of the coupled error E_c = (I + alpha T) e
//!   (eq. 4), checked invertible;
//! - [`RegulatedOutputs`]: weighted displacement, drift, coupled-error, acceleration and effort
//!   rows (C1, D12) of a generalised plant's z, for the state x = [q; q'];
//! - [`drift_history`], [`coupled_error_history`], [`SyncErrors`]: the same errors as signals.
//!
//! References: the seed paper (eq. 3-5, corrected as docs/SEED.md says); Sun, Mills,
//! "Adaptive synchronized control for coordination of multirobot assembly tasks", IEEE Trans.
//! Robot. Autom. 18(4), 2002 (the cross-coupled synchronisation error).

mod error;
mod operator;
mod regulated;
mod signals;

pub use error::SyncError;
pub use operator::{
    check_coupling, coupled_error, coupling_condition, coupling_matrix, drift_operator, Alpha,
    MAX_COUPLING_CONDITION,
};
pub use regulated::{Regulated, RegulatedOutputs};
pub use signals::{coupled_error_history, drift_history, signal_stats, SignalStats, SyncErrors};

//! plumb-robust: structured singular values.
//!
//! - [`mu_bounds`]: upper (D and D-G scalings) and lower (power iteration) bounds on mu of one
//!   complex matrix for a [`BlockStructure`] of real scalars, complex scalars and full complex
//!   blocks; see [`bounds`].

// `!(x < y)` is used on purpose: it is true for NaN, so a NaN never passes a test; the small
// dense kernels index several arrays in one loop.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod analysis;
mod blocks;
pub mod bounds;
mod cla;
pub mod dfit;
mod error;
pub mod musyn;
mod optim;
mod options;

pub use analysis::{mu_frequency, robstab, Destabilising, MuAnalysis, RobustStability};
pub use blocks::{Block, BlockStructure};
pub use bounds::{mu_bounds, scaled_sigma_max, MuBounds, Scaling};
pub use dfit::{fit_dscaling, DFilter, Section};
pub use error::RobustError;
pub use musyn::{musyn, MusynIteration, MusynOptions, MusynSolution, StopReason};
pub use options::MuOptions;

/// How plumb runs faer's dense kernels (to be shared with the other crates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Parallelism {
    /// Sequential below order 256, rayon from it on.
    #[default]
    Auto,
    /// Always sequential.
    Sequential,
    /// Always rayon, on `threads` threads (0: all).
    Rayon { threads: usize },
}

impl Parallelism {
    /// faer's `Par` for kernels on matrices of order `n` (sequential: this crate's faer is
    /// built without rayon).
    pub fn par(self, _n: usize) -> faer::Par {
        faer::Par::Seq
    }
}

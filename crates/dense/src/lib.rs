//! plumb-dense: the dense helpers every plumb crate shares, on faer.
//!
//! - input checks ([`check_shape`], [`check_square`], [`check_finite`], [`check_symmetric`])
//!   with a typed [`DenseError`] that each crate maps into its own error;
//! - norms ([`fro`], [`norm1`], [`norm_inf`], [`max_abs`]), [`symmetrise`], [`asymmetry`];
//! - block matrices ([`eye`], [`blocks`], [`hcat`], [`vcat`]);
//! - products ([`mul`], [`mul3`], [`mul_sparse`]) and factorisations ([`Lu`], [`inverse`], [`Llt`],
//!   [`ColPivQr`], [`svd`], [`singular_values`], [`self_adjoint_eigen`])
//!   that take faer's [`Par`] explicitly;
//! - [`Parallelism`], plumb's own choice of that `Par`.
//!
//! faer's operators and high-level solvers (`&a * &b`, `Mat::svd`, `partial_piv_lu`, ...) use
//! faer's *global* parallelism, which is rayon as soon as any crate in a user's dependency
//! graph enables faer's default features. plumb's library crates never call them: every
//! product and factorisation goes through this crate with a `Par` chosen by plumb, so a result
//! does not depend on what else the user's program links.
//!
//! ```
//! use faer::mat;
//! use plumb_dense::{mul, Parallelism};
//!
//! let a = mat![[1.0, 2.0], [3.0, 4.0]];
//! let par = Parallelism::Auto.par(a.nrows()); // sequential at this order
//! let c = mul(&a, a.transpose(), par);
//! assert_eq!(c[(0, 1)], 11.0);
//! ```

// `!(x > y)` is deliberate: it is true for NaN, so a NaN never passes a test.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod build;
mod check;
mod error;
mod factor;
mod generalized;
mod history;
mod norm;
mod product;
mod spectral;

pub use build::{blocks, cols, eye, hcat, rows, scaled, submatrix, transposed, vcat};
pub use check::{
    all_finite, asymmetry, check_finite, check_shape, check_square, check_symmetric, symmetrise,
};
pub use error::DenseError;
pub use factor::{
    inverse, inverse_checked, lu_solve_complex, ColPivQr, Llt, Lu, INVERSE_MIN_RCOND,
};
pub use faer::Par;
pub use generalized::generalized_eigen;
pub use history::{validate_history, HistoryError};
pub use norm::{fro, max_abs, norm1, norm_inf};
pub use product::{mul, mul3, mul_complex, mul_sparse};
pub use spectral::{
    self_adjoint_eigen, self_adjoint_eigenvalues, sigma_max, sigma_min, singular_values, svd, Svd,
};

/// A matrix argument: anything faer can view as a `MatRef<f64>` (`&Mat`, `MatRef`, a
/// transpose or a submatrix view).
pub trait AsRealMat: faer::mat::AsMatRef<T = f64, Rows = usize, Cols = usize> {}
impl<M: faer::mat::AsMatRef<T = f64, Rows = usize, Cols = usize>> AsRealMat for M {}

/// Order from which [`Parallelism::Auto`] uses rayon: never, as no kernel ran faster on rayon at n = 32-1024 on 2 cores (benches/results/parallelism.md).
pub const AUTO_RAYON_MIN_ORDER: usize = usize::MAX;

/// How plumb runs faer's dense kernels: the field `parallelism` of every options struct of
/// the library crates, and the choice of the functions that take no options (`Auto`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Parallelism {
    /// Sequential below [`AUTO_RAYON_MIN_ORDER`] (at present: always), rayon on all threads
    /// from it on.
    #[default]
    Auto,
    /// Always sequential.
    Sequential,
    /// Always rayon, on `threads` threads (0: all of rayon's threads).
    Rayon { threads: usize },
}

impl Parallelism {
    /// faer's `Par` for kernels on matrices of order `n` (the largest dimension the kernel
    /// works on). Without this crate's `rayon` feature every choice is sequential.
    pub fn par(self, n: usize) -> Par {
        match self {
            Parallelism::Sequential => Par::Seq,
            Parallelism::Auto if n < AUTO_RAYON_MIN_ORDER => Par::Seq,
            Parallelism::Auto => rayon(0),
            Parallelism::Rayon { threads } => rayon(threads),
        }
    }
}

/// A `Par` already chosen for a problem, passed on to a routine that takes a
/// `Parallelism` (`Seq` becomes `Sequential`, `Rayon(n)` becomes `Rayon { threads: n }`).
impl From<Par> for Parallelism {
    fn from(par: Par) -> Self {
        match par {
            Par::Seq => Parallelism::Sequential,
            #[cfg(feature = "rayon")]
            Par::Rayon(n) => Parallelism::Rayon { threads: n.get() },
        }
    }
}

#[cfg(feature = "rayon")]
fn rayon(threads: usize) -> Par {
    Par::rayon(threads)
}

#[cfg(not(feature = "rayon"))]
fn rayon(_threads: usize) -> Par {
    Par::Seq
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallelism_maps_to_faer() {
        assert_eq!(Parallelism::default(), Parallelism::Auto);
        assert_eq!(Parallelism::Sequential.par(10_000), Par::Seq);
        assert_eq!(Parallelism::Auto.par(AUTO_RAYON_MIN_ORDER - 1), Par::Seq);
        assert_eq!(Parallelism::from(Par::Seq), Parallelism::Sequential);
        #[cfg(feature = "rayon")]
        {
            assert_eq!(Parallelism::Auto.par(AUTO_RAYON_MIN_ORDER), Par::rayon(0));
            assert_eq!(Parallelism::Rayon { threads: 2 }.par(1), Par::rayon(2));
            assert_eq!(Parallelism::Rayon { threads: 0 }.par(1), Par::rayon(0));
            assert_eq!(Parallelism::from(Par::rayon(3)).par(1), Par::rayon(3));
        }
    }
}

//! The shear building: mass, stiffness and damping matrices and story heights.

use faer::Mat;

use plumb_dense::{check_finite, check_shape, symmetrise};

use crate::la::{check_positive_list, check_symmetric, cholesky};
use crate::StructureError;

/// How the damping matrix C of a [`ShearBuilding`] is made.
///
/// Modes are numbered from 1 (the fundamental mode) in ascending frequency.
#[derive(Debug, Clone, PartialEq)]
pub enum Damping {
    /// No damping: C = 0.
    None,
    /// An explicit symmetric positive semidefinite C (N s/m), floor 1 first.
    Matrix(Mat<f64>),
    /// Rayleigh damping C = a0 M + a1 K with ratio `ratio_i` in mode `mode_i` and `ratio_j`
    /// in mode `mode_j` (Chopra, *Dynamics of Structures*, 4th ed., section 11.4.1, eq. 11.4.5:
    /// zeta_n = a0 / (2 w_n) + a1 w_n / 2).
    Rayleigh {
        ratio_i: f64,
        mode_i: usize,
        ratio_j: f64,
        mode_j: usize,
    },
    /// Modal damping, one ratio per mode, or a single ratio for all modes:
    /// C = M Phi diag(2 zeta_n w_n) Phi' M with mass-normalised Phi
    /// (Chopra, section 11.5, eq. 11.5.6).
    Modal(Vec<f64>),
}

/// A linear shear building: one lateral degree of freedom per floor, floor 1 first.
///
/// Units: masses in kg, stiffnesses in N/m, damping in N s/m, heights in m.
#[derive(Debug, Clone, PartialEq)]
pub struct ShearBuilding {
    pub(crate) m: Mat<f64>,
    pub(crate) k: Mat<f64>,
    pub(crate) c: Mat<f64>,
    pub(crate) heights: Vec<f64>,
    /// Lower Cholesky factor of M (M = L L').
    pub(crate) chol_m: Mat<f64>,
}

/// Shear-building stiffness assembly: story j (between floors j-1 and j, floor 0 the ground)
/// of stiffness k_j contributes k_j to K[j][j], K[j-1][j-1] and -k_j to K[j][j-1], K[j-1][j].
pub fn shear_stiffness(stiffnesses: &[f64]) -> Mat<f64> {
    let n = stiffnesses.len();
    let mut k = Mat::zeros(n, n);
    for (j, &kj) in stiffnesses.iter().enumerate() {
        k[(j, j)] += kj;
        if j > 0 {
            k[(j - 1, j - 1)] += kj;
            k[(j, j - 1)] -= kj;
            k[(j - 1, j)] -= kj;
        }
    }
    k
}

impl ShearBuilding {
    /// A shear building from story masses (kg, floor 1 first), inter-story stiffnesses (N/m,
    /// story 1 = ground to floor 1 first) and story heights (m). No damping yet.
    ///
    /// Two equal floors on two equal stories have the natural frequencies
    /// `w^2 = (3 -+ sqrt 5) / 2 * k / m`, the eigenvalues of `[[2, -1], [-1, 1]] k / m`:
    ///
    /// ```
    /// use plumb_structure::{Damping, ShearBuilding};
    ///
    /// let (m, k) = (2.0e5, 1.0e8); // kg, N/m
    /// let b = ShearBuilding::from_stories(&[m, m], &[k, k], &[3.6, 3.6])?
    ///     .with_damping(&Damping::Modal(vec![0.05]))?;
    /// // shear assembly: K = [[2k, -k], [-k, k]]
    /// assert_eq!(b.stiffness()[(0, 0)], 2.0 * k);
    /// assert_eq!(b.stiffness()[(1, 0)], -k);
    /// let w = b.natural_frequencies()?;
    /// for (wi, sign) in w.iter().zip([-1.0, 1.0]) {
    ///     let exact = ((3.0 + sign * 5f64.sqrt()) / 2.0 * k / m).sqrt();
    ///     assert!((wi - exact).abs() < 1e-12 * exact);
    /// }
    /// let zeta = b.modal()?.damping_ratios;
    /// assert!(zeta.iter().all(|z| (z - 0.05).abs() < 1e-12));
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    pub fn from_stories(
        masses: &[f64],
        stiffnesses: &[f64],
        heights: &[f64],
    ) -> Result<Self, StructureError> {
        if masses.is_empty() {
            return Err(StructureError::Empty { what: "masses" });
        }
        let n = masses.len();
        for (what, len) in [
            ("stiffnesses", stiffnesses.len()),
            ("heights", heights.len()),
        ] {
            if len != n {
                return Err(StructureError::Length {
                    what,
                    expected: n,
                    found: len,
                });
            }
        }
        check_positive_list(masses, "masses")?;
        check_positive_list(stiffnesses, "stiffnesses")?;
        let m = Mat::from_fn(n, n, |i, j| if i == j { masses[i] } else { 0.0 });
        Self::from_matrices(m, shear_stiffness(stiffnesses), heights)
    }

    /// A building from full mass and stiffness matrices (n x n, floor 1 first) and the n story
    /// heights. M must be symmetric positive definite, K symmetric positive definite (a fixed
    /// base). Matrices are symmetrised after the check (relative asymmetry at most 1e-10).
    pub fn from_matrices(
        m: Mat<f64>,
        k: Mat<f64>,
        heights: &[f64],
    ) -> Result<Self, StructureError> {
        let n = m.nrows();
        if n == 0 {
            return Err(StructureError::Empty { what: "M" });
        }
        check_shape(m.as_ref(), "M", n, n)?;
        check_shape(k.as_ref(), "K", n, n)?;
        if heights.len() != n {
            return Err(StructureError::Length {
                what: "heights",
                expected: n,
                found: heights.len(),
            });
        }
        check_finite(m.as_ref(), "M")?;
        check_finite(k.as_ref(), "K")?;
        check_positive_list(heights, "heights")?;
        check_symmetric(m.as_ref(), "M")?;
        check_symmetric(k.as_ref(), "K")?;
        let m = symmetrise(m.as_ref());
        let k = symmetrise(k.as_ref());
        let chol_m = cholesky(m.as_ref(), "M")?;
        cholesky(k.as_ref(), "K")?;
        Ok(Self {
            m,
            k,
            c: Mat::zeros(n, n),
            heights: heights.to_vec(),
            chol_m,
        })
    }

    /// Replaces the damping matrix.
    pub fn with_damping(mut self, d: &Damping) -> Result<Self, StructureError> {
        self.c = self.damping_matrix(d)?;
        Ok(self)
    }

    /// The damping matrix the given specification produces for this building (C unchanged).
    pub fn damping_matrix(&self, d: &Damping) -> Result<Mat<f64>, StructureError> {
        crate::damping::damping_matrix(&self.m, &self.k, d, || self.eigen())
    }

    /// Rayleigh coefficients (a0 in 1/s, a1 in s) of C = a0 M + a1 K giving ratio `zi` in mode
    /// `i` and `zj` in mode `j` (1-based): a1 = 2 (zj wj - zi wi) / (wj^2 - wi^2),
    /// a0 = 2 wi wj (zi wj - zj wi) / (wj^2 - wi^2) (Chopra eq. 11.4.9 generalised to two
    /// ratios).
    pub fn rayleigh_coefficients(
        &self,
        zi: f64,
        i: usize,
        zj: f64,
        j: usize,
    ) -> Result<(f64, f64), StructureError> {
        crate::damping::rayleigh_coefficients(self.nfloors(), zi, i, zj, j, || {
            self.natural_frequencies()
        })
    }

    /// Number of floors (= stories = degrees of freedom).
    pub fn nfloors(&self) -> usize {
        self.m.nrows()
    }
    /// Mass matrix M (kg).
    pub fn mass(&self) -> &Mat<f64> {
        &self.m
    }
    /// Stiffness matrix K (N/m).
    pub fn stiffness(&self) -> &Mat<f64> {
        &self.k
    }
    /// Damping matrix C (N s/m).
    pub fn damping(&self) -> &Mat<f64> {
        &self.c
    }
    /// Story heights (m), story 1 first.
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }
    /// Total mass 1' M 1 (kg).
    pub fn total_mass(&self) -> f64 {
        let n = self.nfloors();
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| self.m[(i, j)])
            .sum()
    }

    /// Natural frequencies (rad/s), ascending.
    pub fn natural_frequencies(&self) -> Result<Vec<f64>, StructureError> {
        Ok(self.eigen()?.0)
    }

    /// Frequencies (rad/s, ascending) and mass-normalised mode shapes (roof component
    /// positive) of K phi = w^2 M phi, by Cholesky reduction M = L L' to the standard symmetric
    /// problem (L^-1 K L^-T) v = w^2 v, phi = L^-T v (Golub & Van Loan, *Matrix Computations*,
    /// 4th ed., section 8.7.2, algorithm 8.7.1).
    pub(crate) fn eigen(&self) -> Result<(Vec<f64>, Mat<f64>), StructureError> {
        let n = self.nfloors();
        let mut roof = vec![0.0; n];
        roof[n - 1] = 1.0;
        crate::la::mk_eigen(self.chol_m.as_ref(), self.k.as_ref(), &roof)
    }
}

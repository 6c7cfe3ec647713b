//! The shear building: mass, stiffness and damping matrices and story heights.

use faer::Mat;

use crate::damping::Damping;
use crate::general::{Building, Floor, ModeSolver};
use crate::la::check_positive_list;
use crate::modal::ModalData;
use crate::{Actuators, Sensor, StructuralModel, StructureError};

/// A linear shear building: one lateral degree of freedom per floor, floor 1 first.
///
/// Units: masses in kg, stiffnesses in N/m, damping in N s/m, heights in m.
///
/// It is held as the general [`Building`] it is (one degree of freedom per floor, r = 1,
/// [`ShearBuilding::to_building`]), whose damping rules, modes and state-space model it uses;
/// its modes keep the Cholesky (M-reduced) solution of a shear building.
#[derive(Debug, Clone, PartialEq)]
pub struct ShearBuilding {
    pub(crate) general: Building,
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
        // the matrices are checked by Building::new; the heights first, under their own name
        let n = m.nrows();
        if heights.len() != n {
            return Err(StructureError::Length {
                what: "heights",
                expected: n,
                found: heights.len(),
            });
        }
        check_positive_list(heights, "heights")?;
        let floors = (0..n)
            .map(|i| Floor::dof(format!("floor{}", i + 1), i))
            .collect();
        let general = Building::new(m, k, vec![1.0; n], floors, heights)?
            .with_dof_names((1..=n).map(|i| format!("floor{i}")))?
            .with_modes(ModeSolver::MassReduced);
        Ok(Self { general })
    }

    /// Replaces the damping matrix.
    pub fn with_damping(mut self, d: &Damping) -> Result<Self, StructureError> {
        self.general = self.general.with_damping(d)?;
        Ok(self)
    }

    /// The damping matrix the given specification produces for this building (C unchanged).
    pub fn damping_matrix(&self, d: &Damping) -> Result<Mat<f64>, StructureError> {
        self.general.damping_matrix(d)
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
        self.general.rayleigh_coefficients(zi, i, zj, j)
    }

    /// Number of floors (= stories = degrees of freedom).
    pub fn nfloors(&self) -> usize {
        self.general.ndof()
    }
    /// Mass matrix M (kg).
    pub fn mass(&self) -> &Mat<f64> {
        self.general.mass()
    }
    /// Stiffness matrix K (N/m).
    pub fn stiffness(&self) -> &Mat<f64> {
        self.general.stiffness()
    }
    /// Damping matrix C (N s/m).
    pub fn damping(&self) -> &Mat<f64> {
        self.general.damping()
    }
    /// Story heights (m), story 1 first.
    pub fn heights(&self) -> &[f64] {
        self.general.heights()
    }
    /// Total mass 1' M 1 (kg).
    pub fn total_mass(&self) -> f64 {
        let (n, m) = (self.nfloors(), self.mass());
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)])
            .sum()
    }

    /// Natural frequencies (rad/s), ascending, by Cholesky reduction M = L L' to the standard
    /// symmetric problem (L^-1 K L^-T) v = w^2 v, phi = L^-T v (Golub & Van Loan, *Matrix
    /// Computations*, 4th ed., section 8.7.2, algorithm 8.7.1).
    pub fn natural_frequencies(&self) -> Result<Vec<f64>, StructureError> {
        self.general.natural_frequencies()
    }

    /// Modal analysis of (K, M) (see [`ShearBuilding::natural_frequencies`]), and the modal
    /// damping ratios of the current C.
    pub fn modal(&self) -> Result<ModalData, StructureError> {
        self.general.modal()
    }

    /// The state-space model of this building with the given actuators and sensors: the
    /// general model ([`Building::model`]) of [`ShearBuilding::to_building`], whose floor map
    /// is the identity, so its blocks are those of the shear building's own equations
    /// (see [`StructuralModel`]).
    pub fn model(
        &self,
        actuators: &Actuators,
        sensors: &[Sensor],
    ) -> Result<StructuralModel, StructureError> {
        self.general.model(actuators, sensors)
    }

    /// This shear building as a general [`Building`]: the same M, K, C and heights, r = 1,
    /// floor i the degree of freedom i-1 (named `floor<i>`), the base-shear masses the row sums
    /// of M, its modes by the same Cholesky reduction.
    pub fn to_building(&self) -> Building {
        self.general.clone()
    }
}

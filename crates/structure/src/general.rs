//! The general linear structural model: mass, stiffness and damping matrices over any degrees
//! of freedom, a ground influence vector, and named floors as maps from the degrees of freedom.

use faer::Mat;

use plumb_dense::{check_finite, check_shape, symmetrise};

use crate::la::{check_list, check_positive_list, check_symmetric, cholesky};
use crate::{Damping, StructureError};

/// A floor of a [`Building`]: a name and the combination of degrees of freedom that is its
/// lateral displacement, `x_floor = sum_i w_i q_i` (DOF indices 0-based, as matrix rows).
///
/// The same weights distribute a force applied to the floor over the degrees of freedom
/// (`f = w F`), so that the floor force and the floor displacement are work-conjugate (virtual
/// work: `f' q = F x_floor`). A rigid floor with a master degree of freedom is the single
/// weight 1 on it ([`Floor::dof`]); the mean of several nodes' displacements (a flexible
/// floor) is weights `1/k` on each ([`Floor::weighted`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Floor {
    /// The floor's name (e.g. `floor 2`, `roof`).
    pub name: String,
    /// `(dof, weight)` pairs: the displacement is `sum weight * q[dof]`.
    pub weights: Vec<(usize, f64)>,
}

impl Floor {
    /// A floor whose displacement is one degree of freedom (a rigid floor's master).
    pub fn dof(name: impl Into<String>, dof: usize) -> Self {
        Self {
            name: name.into(),
            weights: vec![(dof, 1.0)],
        }
    }

    /// A floor whose displacement is a weighted sum of degrees of freedom.
    pub fn weighted(name: impl Into<String>, weights: Vec<(usize, f64)>) -> Self {
        Self {
            name: name.into(),
            weights,
        }
    }
}

/// A linear structure over any degrees of freedom q (relative to the ground):
///
/// ```text
///   M q'' + C q' + K q = -M r a_g + B f
/// ```
///
/// (Chopra, *Dynamics of Structures*, 4th ed., section 9.4, eq. 9.4.9: r is the influence
/// vector, the displacement of each degree of freedom under a unit static ground
/// displacement), with `nfloors` named [`Floor`]s, bottom first, through which drifts,
/// absolute accelerations, base shear, actuators and sensors are defined. Story j lies between
/// floor j-1 and floor j, story 1 between the ground and floor 1; `heights[j-1]` is its
/// height.
///
/// M must be symmetric positive definite (every degree of freedom carries mass: condense
/// massless ones first), K symmetric positive definite (the structure is supported), C
/// symmetric positive semidefinite. Units: SI (kg, N/m, N s/m, m; rotational degrees of
/// freedom in kg m^2, N m/rad, rad).
///
/// A [`crate::ShearBuilding`] is the special case of one degree of freedom per floor, r = 1
/// ([`crate::ShearBuilding::to_building`]); a frame from [`crate::frame::Frame`] another; a model
/// from files a third ([`crate::files`]).
///
/// ```
/// use faer::Mat;
/// use plumb_structure::{Building, Damping, Floor};
///
/// // two floors on two springs, written as general matrices: K = [[2k, -k], [-k, k]]
/// let (m, k) = (2.0e5, 1.0e8);
/// let mm = Mat::from_fn(2, 2, |i, j| if i == j { m } else { 0.0 });
/// let kk = Mat::from_fn(2, 2, |i, j| [[2.0 * k, -k], [-k, k]][i][j]);
/// let floors = vec![Floor::dof("floor 1", 0), Floor::dof("floor 2", 1)];
/// let b = Building::new(mm, kk, vec![1.0, 1.0], floors, &[3.6, 3.6])?
///     .with_damping(&Damping::Modal(vec![0.05]))?;
/// // w^2 = (3 -+ sqrt 5) / 2 * k / m
/// let w = b.natural_frequencies()?;
/// let exact = ((3.0 - 5f64.sqrt()) / 2.0 * k / m).sqrt();
/// assert!((w[0] - exact).abs() < 1e-12 * exact);
/// // the whole mass participates: sum of effective masses = r' M r
/// let modal = b.modal()?;
/// let total: f64 = modal.effective_mass.iter().sum();
/// assert!((total - 2.0 * m).abs() < 1e-9 * m);
/// # Ok::<(), plumb_structure::StructureError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Building {
    pub(crate) m: Mat<f64>,
    pub(crate) k: Mat<f64>,
    pub(crate) c: Mat<f64>,
    pub(crate) r: Vec<f64>,
    pub(crate) floors: Vec<Floor>,
    pub(crate) heights: Vec<f64>,
    pub(crate) base_shear_masses: Vec<f64>,
    pub(crate) dof_names: Vec<String>,
    /// Lower Cholesky factor of M (M = L L').
    pub(crate) chol_m: Mat<f64>,
    /// In modal coordinates of a truncation (its floors need not satisfy W r = 1).
    pub(crate) modal_basis: bool,
    /// How its modes are computed.
    pub(crate) modes: ModeSolver,
}

/// How a [`Building`] computes its modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ModeSolver {
    /// [`plumb_dense::generalized_eigen`]: the low modes in the K-reduced, the high ones in
    /// the M-reduced problem (a frame's wide spectrum).
    Graded,
    /// The Cholesky reduction of M alone (a shear building's narrow spectrum; its frequencies
    /// as plumb has always computed them).
    MassReduced,
}

impl Building {
    /// A building from M and K (n x n), the ground influence vector r (n), the floors (bottom
    /// first) and the story heights (one per floor, m). No damping yet
    /// ([`Building::with_damping`]). Matrices are checked (finite, symmetric to a relative
    /// 1e-10, then symmetrised; M and K positive definite), floors checked (DOFs in range,
    /// weights finite and not all zero, no floor listed twice by name). The base-shear mass of a
    /// floor defaults to the sum of `(M r)_d` over the degrees of freedom d it names (its
    /// inertia under a rigid ground motion: the level's whole lateral mass on a rigid floor's
    /// master, the sum of the nodes' masses on a floor that averages them;
    /// [`Building::with_base_shear_masses`] replaces them).
    pub fn new(
        m: Mat<f64>,
        k: Mat<f64>,
        r: Vec<f64>,
        floors: Vec<Floor>,
        heights: &[f64],
    ) -> Result<Self, StructureError> {
        let n = m.nrows();
        if n == 0 {
            return Err(StructureError::Empty { what: "M" });
        }
        check_shape(m.as_ref(), "M", n, n)?;
        check_shape(k.as_ref(), "K", n, n)?;
        check_finite(m.as_ref(), "M")?;
        check_finite(k.as_ref(), "K")?;
        check_symmetric(m.as_ref(), "M")?;
        check_symmetric(k.as_ref(), "K")?;
        if r.len() != n {
            return Err(StructureError::Length {
                what: "ground influence vector r",
                expected: n,
                found: r.len(),
            });
        }
        check_list(&r, "ground influence vector r")?;
        if floors.is_empty() {
            return Err(StructureError::Empty { what: "floors" });
        }
        check_floors(&floors, n)?;
        if heights.len() != floors.len() {
            return Err(StructureError::Length {
                what: "story heights (one per floor)",
                expected: floors.len(),
                found: heights.len(),
            });
        }
        check_positive_list(heights, "story heights")?;
        let m = symmetrise(m.as_ref());
        let k = symmetrise(k.as_ref());
        let chol_m = cholesky(m.as_ref(), "M")?;
        cholesky(k.as_ref(), "K")?;
        let mut b = Self {
            modal_basis: false,
            modes: ModeSolver::Graded,
            c: Mat::zeros(n, n),
            r,
            heights: heights.to_vec(),
            base_shear_masses: Vec::new(),
            dof_names: (1..=n).map(|i| format!("dof{i}")).collect(),
            floors,
            chol_m,
            m,
            k,
        };
        let mr: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| b.m[(i, j)] * b.r[j]).sum())
            .collect();
        b.base_shear_masses = b
            .floors
            .iter()
            .map(|f| f.weights.iter().map(|&(d, _)| mr[d]).sum())
            .collect();
        Ok(b)
    }

    /// Replaces the damping matrix by the one `d` gives (Rayleigh on two named modes, modal
    /// ratios, or a given matrix: [`Damping`]; modes of (K, M), 1-based, ascending).
    pub fn with_damping(mut self, d: &Damping) -> Result<Self, StructureError> {
        self.c = self.damping_matrix(d)?;
        Ok(self)
    }

    /// The damping matrix the given specification produces for this building (C unchanged).
    pub fn damping_matrix(&self, d: &Damping) -> Result<Mat<f64>, StructureError> {
        crate::damping::damping_matrix(&self.m, &self.k, d, || self.eigen())
    }

    /// Rayleigh coefficients (a0 in 1/s, a1 in s) of C = a0 M + a1 K with ratio `zi` in mode
    /// `i` and `zj` in mode `j` (1-based; Chopra eq. 11.4.9 generalised to two ratios).
    pub fn rayleigh_coefficients(
        &self,
        zi: f64,
        i: usize,
        zj: f64,
        j: usize,
    ) -> Result<(f64, f64), StructureError> {
        crate::damping::rayleigh_coefficients(self.ndof(), zi, i, zj, j, || {
            self.natural_frequencies()
        })
    }

    /// Replaces the masses (kg, one per floor, finite and non-negative) whose absolute
    /// accelerations sum to the base shear, `V = sum_i m_i a_abs,i` (the benchmark of Ohtori
    /// et al. 2004 sums the floors above ground with the whole building's masses).
    pub fn with_base_shear_masses(mut self, masses: &[f64]) -> Result<Self, StructureError> {
        if masses.len() != self.nfloors() {
            return Err(StructureError::Length {
                what: "base-shear masses (one per floor)",
                expected: self.nfloors(),
                found: masses.len(),
            });
        }
        check_list(masses, "base-shear masses")?;
        for (i, &v) in masses.iter().enumerate() {
            if v < 0.0 {
                return Err(StructureError::Negative {
                    what: "base-shear masses",
                    index: i + 1,
                    value: v,
                });
            }
        }
        self.base_shear_masses = masses.to_vec();
        Ok(self)
    }

    /// This building with its mass matrix (and base-shear masses) scaled by `mass`, its
    /// stiffness matrix by `stiffness` and its damping matrix by `damping` (1: the nominal
    /// damping kept, as the shear building's uncertain model keeps it): the perturbed building
    /// of a controller fragility check on a model with no story partition (a user's K, a
    /// frame), as [`ShearBuilding::scaled`](crate::ShearBuilding::scaled) is story by story.
    /// Its frequencies are the nominal ones times `sqrt(stiffness / mass)`.
    ///
    /// ```
    /// use faer::Mat;
    /// use plumb_structure::{Building, Floor};
    ///
    /// let (m, k) = (Mat::from_fn(1, 1, |_, _| 2.0), Mat::from_fn(1, 1, |_, _| 8.0));
    /// let b = Building::new(m, k, vec![1.0], vec![Floor::dof("roof", 0)], &[3.0])?;
    /// let w = b.scaled(1.05, 0.9, 1.0)?.natural_frequencies()?[0];
    /// assert!((w - (8.0 * 0.9 / (2.0 * 1.05) as f64).sqrt()).abs() < 1e-12);
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    pub fn scaled(&self, mass: f64, stiffness: f64, damping: f64) -> Result<Self, StructureError> {
        for (index, value) in [(1, mass), (2, stiffness)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(StructureError::NonPositive {
                    what: "factors (mass, stiffness)",
                    index,
                    value,
                });
            }
        }
        check_damping_factor(damping)?;
        let mut b = self.clone();
        b.m = &self.m * faer::Scale(mass);
        b.k = &self.k * faer::Scale(stiffness);
        b.c = &self.c * faer::Scale(damping);
        b.chol_m = &self.chol_m * faer::Scale(mass.sqrt());
        for v in &mut b.base_shear_masses {
            *v *= mass;
        }
        Ok(b)
    }

    /// This building with its modes computed by `modes`.
    pub(crate) fn with_modes(mut self, modes: ModeSolver) -> Self {
        self.modes = modes;
        self
    }

    /// Replaces the names of the degrees of freedom (default `dof1`, `dof2`, ...).
    pub fn with_dof_names<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<Self, StructureError> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.len() != self.ndof() {
            return Err(StructureError::Names {
                what: "DOF names",
                expected: self.ndof(),
                found: names.len(),
            });
        }
        self.dof_names = names;
        Ok(self)
    }

    /// Number of degrees of freedom n.
    pub fn ndof(&self) -> usize {
        self.m.nrows()
    }
    /// Number of floors (= stories).
    pub fn nfloors(&self) -> usize {
        self.floors.len()
    }
    /// Mass matrix M.
    pub fn mass(&self) -> &Mat<f64> {
        &self.m
    }
    /// Stiffness matrix K.
    pub fn stiffness(&self) -> &Mat<f64> {
        &self.k
    }
    /// Damping matrix C.
    pub fn damping(&self) -> &Mat<f64> {
        &self.c
    }
    /// Ground influence vector r.
    pub fn ground_influence(&self) -> &[f64] {
        &self.r
    }
    /// The floors, bottom first.
    pub fn floors(&self) -> &[Floor] {
        &self.floors
    }
    /// Story heights (m), story 1 first.
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }
    /// Masses of the base shear (kg), floor 1 first.
    pub fn base_shear_masses(&self) -> &[f64] {
        &self.base_shear_masses
    }
    /// Names of the degrees of freedom.
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }
    /// The floor map W (nfloors x n): floor displacements `x = W q`.
    pub fn floor_map(&self) -> Mat<f64> {
        let mut w = Mat::zeros(self.nfloors(), self.ndof());
        for (i, f) in self.floors.iter().enumerate() {
            for &(d, v) in &f.weights {
                w[(i, d)] += v;
            }
        }
        w
    }
    /// The seismic mass `r' M r` (kg): the total mass moving with the ground.
    pub fn seismic_mass(&self) -> f64 {
        let n = self.ndof();
        (0..n)
            .map(|i| self.r[i] * (0..n).map(|j| self.m[(i, j)] * self.r[j]).sum::<f64>())
            .sum()
    }

    /// Natural frequencies (rad/s), ascending.
    pub fn natural_frequencies(&self) -> Result<Vec<f64>, StructureError> {
        Ok(self.eigen()?.0)
    }

    /// Frequencies (rad/s, ascending) and mass-normalised mode shapes, each with its top
    /// floor's displacement positive, by [`plumb_dense::generalized_eigen`] (the low modes in
    /// the K-reduced, the high ones in the M-reduced problem, so that both ends of a wide
    /// spectrum, a frame's light rotational masses, keep their accuracy).
    pub(crate) fn eigen(&self) -> Result<(Vec<f64>, Mat<f64>), StructureError> {
        let mut pivot = vec![0.0; self.ndof()];
        if let Some(top) = self.floors.last() {
            for &(d, w) in &top.weights {
                pivot[d] += w;
            }
        }
        match self.modes {
            ModeSolver::Graded => {
                crate::la::mk_eigen_graded(self.m.as_ref(), self.k.as_ref(), &pivot)
            }
            ModeSolver::MassReduced => {
                crate::la::mk_eigen(self.chol_m.as_ref(), self.k.as_ref(), &pivot)
            }
        }
    }
}

fn check_floors(floors: &[Floor], n: usize) -> Result<(), StructureError> {
    for (i, f) in floors.iter().enumerate() {
        if f.weights.is_empty() {
            return Err(StructureError::Empty {
                what: "floor DOF weights",
            });
        }
        for &(d, w) in &f.weights {
            if d >= n {
                return Err(StructureError::FloorDof {
                    floor: f.name.clone(),
                    dof: d,
                    ndof: n,
                });
            }
            if !w.is_finite() {
                return Err(StructureError::NonFinite {
                    what: "floor DOF weights",
                    index: i + 1,
                });
            }
        }
        if f.weights.iter().all(|&(_, w)| w == 0.0) {
            return Err(StructureError::Numerical {
                what: "floor map",
                detail: format!("floor {:?} has only zero weights", f.name),
            });
        }
        if floors[..i].iter().any(|g| g.name == f.name) {
            return Err(StructureError::Duplicate {
                what: "floor names",
                index: i + 1,
            });
        }
    }
    Ok(())
}

/// A factor on the damping matrix: finite and non-negative (the scaled buildings' rule,
/// [`Building::scaled`] and `ShearBuilding::scaled`).
pub(crate) fn check_damping_factor(damping: f64) -> Result<(), StructureError> {
    if !damping.is_finite() {
        return Err(StructureError::NonFinite {
            what: "damping factor",
            index: 1,
        });
    }
    if damping < 0.0 {
        return Err(StructureError::Negative {
            what: "damping factor",
            index: 1,
            value: damping,
        });
    }
    Ok(())
}

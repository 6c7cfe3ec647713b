//! A general [`Building`] with an uncertain stiffness per mode, as a linear fractional
//! transformation: what a mu design on a reduced (modal) design model needs.
//!
//! With the M-orthonormal mode shapes Phi and frequencies Omega = diag(w_i) (K Phi = M Phi
//! Omega^2, Phi' M Phi = I), the stiffness matrix is `K = F F'`, `F = M Phi Omega`, one
//! column per mode. Mode i's stiffness `w_i^2 (1 + r delta_i)`, the shapes kept, is
//!
//! ```text
//!   K(delta) = K + F diag(r delta) F'
//!   z_delta = r F' q = r Omega Phi' M q,   w_delta = diag(delta) z_delta,
//!   q'' = M^-1 (... - K q - F w_delta)     (the column block -Phi Omega of q'')
//! ```
//!
//! so that every absolute-acceleration output gains `-W Phi Omega` (W the floor map). With
//! every `delta_i = delta` it is `K (1 + r delta)`, the whole building's stiffness scaled
//! ([`Building::scaled`]): one real scalar repeated once per mode. Treated as independent
//! scalars (plumb-robust's D-K iteration takes real scalars, not repeated ones) the box
//! `|delta_i| <= 1` contains that line, so a guarantee on it covers the whole-building box
//! (conservatively). In a modal truncation's coordinates (M = I, K = diag(w^2)) the channel
//! of mode i is `z_i = r w_i q_i` and its input `-w_i` on `q_i''`. The damping matrix C is the
//! nominal one for every delta, as [`Building::scaled`] keeps it.

use faer::Mat;

use plumb_dense::{mul, DenseError, Parallelism};

use crate::uncertain::check_delta;
use crate::{
    Building, SensorKind, StructuralModel, StructureError, UncertainParameter, UncertainPlant,
};

/// The stiffness uncertainty of every mode of a [`Building`]
/// ([`Building::modal_stiffness_uncertainty`]; the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalStiffnessUncertainty {
    /// The relative radius r of every mode's stiffness, in (0, 1).
    pub radius: f64,
    /// One [`UncertainParameter::ModeStiffness`] per mode, in mode order (the channels).
    pub parameters: Vec<UncertainParameter>,
    building: Building,
    /// F = M Phi Omega (n x modes).
    factor: Mat<f64>,
    /// M^-1 F = Phi Omega (n x modes).
    minv_factor: Mat<f64>,
}

impl Building {
    /// The building with mode i's stiffness `w_i^2 (1 + radius delta_i)`, `|delta_i| <= 1`, one
    /// channel per mode (n of them: meant for a design model, e.g. a
    /// [`Building::modal_truncation`]'s building). `radius` must be in (0, 1).
    ///
    /// ```
    /// use faer::Mat;
    /// use plumb_structure::{Building, Floor};
    ///
    /// let k = Mat::from_fn(1, 1, |_, _| 4.0);
    /// let b = Building::new(Mat::identity(1, 1), k, vec![1.0], vec![Floor::dof("roof", 0)], &[3.0])?;
    /// let u = b.modal_stiffness_uncertainty(0.1)?;
    /// // delta = -1: the stiffness 10 % lower
    /// let p = u.perturbed_building(&[-1.0])?;
    /// assert!((p.stiffness()[(0, 0)] - 3.6).abs() < 1e-12);
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    pub fn modal_stiffness_uncertainty(
        &self,
        radius: f64,
    ) -> Result<ModalStiffnessUncertainty, StructureError> {
        if !(radius > 0.0 && radius < 1.0) {
            return Err(StructureError::Radius {
                what: "modal stiffness uncertainty radius",
                index: 1,
                value: radius,
            });
        }
        let n = self.ndof();
        let modal = self.modal()?;
        let w = &modal.frequencies_rad_s;
        let minv_factor = Mat::from_fn(n, n, |i, j| modal.shapes[(i, j)] * w[j]);
        let factor = mul(&self.m, &minv_factor, Parallelism::Auto.par(n));
        let parameters = (1..=n)
            .map(|mode| UncertainParameter::ModeStiffness { mode, radius })
            .collect();
        Ok(ModalStiffnessUncertainty {
            radius,
            parameters,
            building: self.clone(),
            factor,
            minv_factor,
        })
    }
}

impl ModalStiffnessUncertainty {
    /// Number of uncertainty channels (the building's modes).
    pub fn ndelta(&self) -> usize {
        self.parameters.len()
    }

    /// The building at parameter values `delta` (one per mode), built directly: stiffness
    /// `K + F diag(radius delta) F'`, the same M, C, floors and ground influence.
    pub fn perturbed_building(&self, delta: &[f64]) -> Result<Building, StructureError> {
        let nd = self.ndelta();
        check_delta(delta, nd)?;
        let n = self.building.ndof();
        let scaled = Mat::from_fn(n, nd, |i, j| self.factor[(i, j)] * self.radius * delta[j]);
        let dk = mul(&scaled, self.factor.transpose(), Parallelism::Auto.par(n));
        let k = &self.building.k + &dk;
        let mut b = self.building.clone();
        b.k = plumb_dense::symmetrise(k.as_ref());
        crate::la::cholesky(b.k.as_ref(), "K")?;
        Ok(b)
    }

    /// The uncertain generalised plant of `model` (this building's [`Building::model`], its
    /// sensor rows as the caller wants them, e.g. with their direct feed of the forces
    /// compensated): [`StructuralModel::generalised_plant`]'s plant, z = C1 x + D12 u (rows
    /// that do not depend on the stiffness: displacements, drifts, effort), with the
    /// uncertainty channel first ([`UncertainPlant`]: inputs `[w_delta; w; u]`, outputs
    /// `[z_delta; z; y]`). Acceleration sensors see the uncertainty; the extra channels do not.
    pub fn generalised_plant(
        &self,
        model: &StructuralModel,
        extra_w: &[(String, Mat<f64>)],
        c1: &Mat<f64>,
        d12: &Mat<f64>,
        z_names: &[String],
    ) -> Result<UncertainPlant, StructureError> {
        let n = self.building.ndof();
        let nd = self.ndelta();
        if model.nstates() != 2 * n || model.nfloors() != self.building.nfloors() {
            return Err(StructureError::Dense(DenseError::Dimension {
                what: "model of the uncertain building (states x floors)",
                expected_rows: 2 * n,
                expected_cols: self.building.nfloors(),
                rows: model.nstates(),
                cols: model.nfloors(),
            }));
        }
        let p0 = model.generalised_plant(extra_w, c1, d12, z_names)?;
        let (nin, nout, nx) = (p0.ninputs(), p0.noutputs(), p0.nstates());
        let nz = c1.nrows();
        let par = Parallelism::Auto.par(n);
        // the floors' absolute accelerations per unit w_delta: -W Phi Omega
        let acc = mul(self.building.floor_map(), &self.minv_factor, par);
        let b = Mat::from_fn(nx, nd + nin, |i, j| match (i < n, j < nd) {
            (true, true) => 0.0,
            (false, true) => -self.minv_factor[(i - n, j)],
            (_, false) => p0.b[(i, j - nd)],
        });
        // z_delta = r F' q
        let c = Mat::from_fn(nd + nout, nx, |i, j| match (i < nd, j < n) {
            (true, true) => self.radius * self.factor[(j, i)],
            (true, false) => 0.0,
            (false, _) => p0.c[(i - nd, j)],
        });
        let mut d = Mat::from_fn(nd + nout, nd + nin, |i, j| {
            if i >= nd && j >= nd {
                p0.d[(i - nd, j - nd)]
            } else {
                0.0
            }
        });
        for (r, s) in model.sensors.iter().enumerate() {
            if s.kind == SensorKind::AbsoluteAcceleration {
                for j in 0..nd {
                    d[(nd + nz + r, j)] = -acc[(s.floor - 1, j)];
                }
            }
        }
        UncertainPlant::with_channels(
            &p0,
            (b, c, d),
            self.parameters.clone(),
            model.nsensors(),
            model.ncontrols(),
        )
    }
}

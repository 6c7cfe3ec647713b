//! The shear building with real parametric uncertainty as a linear fractional transformation.
//!
//! Story stiffnesses `k_i (1 + r_k,i delta_k,i)` and floor masses `m_i (1 + r_m,i delta_m,i)`,
//! `|delta| <= 1`, are pulled out of the model into an uncertainty channel
//! `w_delta = Delta z_delta`, `Delta = diag(delta)` (real, non-repeated scalars), so that the
//! uncertain building is the upper LFT `F_u(P, Delta)` of a fixed plant P (Zhou, Doyle &
//! Glover, *Robust and Optimal Control*, 1996, ch. 10; Skogestad & Postlethwaite,
//! *Multivariable Feedback Control*, 2nd ed., ch. 7 and 8).
//!
//! With d = T q the story drifts (T lower bidiagonal, K = T' diag(k) T) and
//! g = -C q' - K q + B0 s u the net internal force, the absolute floor accelerations are
//! a = M^-1 g and the relative ones q'' = a - 1 a_g. For the channels:
//!
//! ```text
//!   stiffness of story i:  z_k,i = r_k,i d_i                    (m)
//!                          K(delta) q = K q + T' diag(k) w_k     (w_k,i = delta_k,i z_k,i)
//!   mass of floor i:       m_i (1 + r delta) a_i = g_i   <=>   a_i = g_i / m_i - w_m,i,
//!                          z_m,i = r_m,i a_i                    (m/s^2, w_m,i = delta_m,i z_m,i)
//! ```
//!
//! (the mass enters through M^-1: the usual LFT of an inverse, `(1 + r delta)^-1 =
//! F_u([-r 1; -r 1], delta)`, as for any inverse parametric uncertainty). So
//!
//! ```text
//!   a = a_nominal(x, u) + E w_delta,
//!   E = [ -M^-1 T' diag(k) (stiffness columns) | -I (mass columns) ]
//!   x' = A x + [0; E] w_delta + ...,   z_delta = [ r_k T q ; r_m (a_nominal + E w_delta) ]
//! ```
//!
//! and every output built from the absolute accelerations (the acceleration sensors, regulated
//! acceleration rows) gains the column block E. The mass channels feed themselves
//! (`D_delta,delta = -r_m` on their diagonal), which is well posed for `r_m < 1`.
//!
//! The damping matrix C is the nominal one for every delta (it does not follow the mass and
//! stiffness errors); [`UncertainModel::perturbed_building`] builds the same building
//! directly. The plant state is the nominal one, `[q; q']`, so `F_u(P, Delta)` and the directly
//! built plant agree matrix for matrix.

use faer::Mat;
use plumb_lti::StateSpace;

use crate::general::check_damping_factor;
use crate::la::check_list;
use crate::{
    Actuators, Damping, Sensor, SensorKind, ShearBuilding, StructuralModel, StructureError,
};
use plumb_dense::{check_finite, check_shape};

/// Relative radii of the parametric uncertainty: story stiffness `k_i (1 + r delta)` and floor
/// mass `m_i (1 + r delta)`, one radius per story / floor, each in `[0, 1)`. A zero radius
/// leaves that parameter certain (no channel).
#[derive(Debug, Clone, PartialEq)]
pub struct ParametricUncertainty {
    /// One radius per story, story 1 (ground to floor 1) first.
    pub stiffness: Vec<f64>,
    /// One radius per floor, floor 1 first.
    pub mass: Vec<f64>,
}

impl ParametricUncertainty {
    /// The same radius for every story stiffness and for every floor mass.
    pub fn uniform(nfloors: usize, stiffness: f64, mass: f64) -> Self {
        Self {
            stiffness: vec![stiffness; nfloors],
            mass: vec![mass; nfloors],
        }
    }

    /// Every radius multiplied by `factor` (a box `factor` times as large).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            stiffness: self.stiffness.iter().map(|r| r * factor).collect(),
            mass: self.mass.iter().map(|r| r * factor).collect(),
        }
    }

    fn validate(&self, nfloors: usize) -> Result<(), StructureError> {
        for (what, radii) in [
            ("stiffness uncertainty radii", &self.stiffness),
            ("mass uncertainty radii", &self.mass),
        ] {
            if radii.len() != nfloors {
                return Err(StructureError::Length {
                    what,
                    expected: nfloors,
                    found: radii.len(),
                });
            }
            check_list(radii, what)?;
            for (i, &r) in radii.iter().enumerate() {
                if !(0.0..1.0).contains(&r) {
                    return Err(StructureError::Radius {
                        what,
                        index: i + 1,
                        value: r,
                    });
                }
            }
        }
        Ok(())
    }

    /// The uncertain parameters in channel order: the stiffnesses with a nonzero radius
    /// (story order), then the masses with a nonzero radius (floor order).
    pub fn parameters(&self) -> Vec<UncertainParameter> {
        let k = self.stiffness.iter().enumerate().filter(|(_, &r)| r > 0.0);
        let m = self.mass.iter().enumerate().filter(|(_, &r)| r > 0.0);
        k.map(|(i, &radius)| UncertainParameter::Stiffness {
            story: i + 1,
            radius,
        })
        .chain(m.map(|(i, &radius)| UncertainParameter::Mass {
            floor: i + 1,
            radius,
        }))
        .collect()
    }
}

/// One uncertain parameter (one real scalar block of the uncertainty channel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UncertainParameter {
    /// Stiffness of `story` (1-based): `k (1 + radius delta)`.
    Stiffness { story: usize, radius: f64 },
    /// Mass of `floor` (1-based): `m (1 + radius delta)`.
    Mass { floor: usize, radius: f64 },
    /// Stiffness of `mode` (1-based) of a general building, its shape kept:
    /// `w^2 (1 + radius delta)` ([`crate::ModalStiffnessUncertainty`]).
    ModeStiffness { mode: usize, radius: f64 },
}

impl UncertainParameter {
    /// The relative radius.
    pub fn radius(&self) -> f64 {
        match *self {
            Self::Stiffness { radius, .. }
            | Self::Mass { radius, .. }
            | Self::ModeStiffness { radius, .. } => radius,
        }
    }

    /// `delta_k<story>`, `delta_m<floor>` or `delta_kmode<mode>`.
    pub fn name(&self) -> String {
        match *self {
            Self::Stiffness { story, .. } => format!("delta_k{story}"),
            Self::Mass { floor, .. } => format!("delta_m{floor}"),
            Self::ModeStiffness { mode, .. } => format!("delta_kmode{mode}"),
        }
    }
}

/// A [`StructuralModel`] with its parametric uncertainty channel, from
/// [`ShearBuilding::uncertain_model`].
#[derive(Debug, Clone, PartialEq)]
pub struct UncertainModel {
    /// The nominal model (delta = 0).
    pub nominal: StructuralModel,
    /// The radii the model was built with.
    pub uncertainty: ParametricUncertainty,
    /// The uncertain parameters, in channel order.
    pub parameters: Vec<UncertainParameter>,
    building: ShearBuilding,
    story_masses: Vec<f64>,
    story_stiffnesses: Vec<f64>,
    /// n x nd: the absolute accelerations' dependence on w_delta (E of the module docs).
    acc_delta: Mat<f64>,
}

/// The generalised plant of an [`UncertainModel`] with its uncertainty channel first:
///
/// ```text
///   inputs  = [ w_delta (nd) ; w ; u ]      outputs = [ z_delta (nd) ; z ; y ]
/// ```
///
/// w, u, z and y are exactly those of [`StructuralModel::generalised_plant_full`] (same order,
/// names and units). `F_u(plant, diag(delta))` is the generalised plant of the building with
/// those parameter values.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertainPlant {
    pub plant: StateSpace,
    /// The uncertain parameters, one per channel.
    pub parameters: Vec<UncertainParameter>,
    /// Number of measurements (the last outputs).
    pub nmeas: usize,
    /// Number of controls (the last inputs).
    pub ncon: usize,
}

impl UncertainPlant {
    /// The plant of nominal `p0` with the uncertainty channels first: `p0`'s state matrix, the
    /// new `(B, C, D)` whose first inputs and outputs are the channels `w_<parameter>` and
    /// `z_<parameter>`, then `p0`'s signals by name.
    pub(crate) fn with_channels(
        p0: &StateSpace,
        (b, c, d): (Mat<f64>, Mat<f64>, Mat<f64>),
        parameters: Vec<UncertainParameter>,
        nmeas: usize,
        ncon: usize,
    ) -> Result<Self, StructureError> {
        let names: Vec<String> = parameters.iter().map(UncertainParameter::name).collect();
        let inputs = names
            .iter()
            .map(|s| format!("w_{s}"))
            .chain(p0.input_names.iter().cloned());
        let outputs = names
            .iter()
            .map(|s| format!("z_{s}"))
            .chain(p0.output_names.iter().cloned());
        let plant = StateSpace::new(p0.a.clone(), b, c, d)?
            .with_input_names(inputs)?
            .with_output_names(outputs)?;
        Ok(UncertainPlant {
            plant,
            parameters,
            nmeas,
            ncon,
        })
    }

    /// Number of uncertainty channels (real scalar blocks).
    pub fn ndelta(&self) -> usize {
        self.parameters.len()
    }

    /// The nominal generalised plant (the uncertainty channel removed, delta = 0).
    pub fn nominal(&self) -> Result<StateSpace, StructureError> {
        let nd = self.ndelta();
        let cols: Vec<usize> = (nd..self.plant.ninputs()).collect();
        let rows: Vec<usize> = (nd..self.plant.noutputs()).collect();
        Ok(self.plant.select_inputs(&cols)?.select_outputs(&rows)?)
    }

    /// The plant closed with a controller `k` (u = K y, positive feedback, as hinfsyn's):
    /// inputs `[w_delta; w]`, outputs `[z_delta; z]`.
    pub fn closed_loop(&self, k: &StateSpace) -> Result<StateSpace, StructureError> {
        Ok(self.plant.lft_lower(k, self.nmeas, self.ncon)?)
    }

    /// The loop the uncertainty sees with controller `k`: the closed loop from w_delta to
    /// z_delta (what robust stability analysis needs).
    pub fn uncertainty_loop(&self, k: &StateSpace) -> Result<StateSpace, StructureError> {
        let channel: Vec<usize> = (0..self.ndelta()).collect();
        Ok(self
            .closed_loop(k)?
            .select_inputs(&channel)?
            .select_outputs(&channel)?)
    }

    /// `F_u(plant, diag(delta))`: the generalised plant at the parameter values `delta`
    /// (one per channel, relative to the radius: `|delta| <= 1` is the uncertainty box).
    pub fn upper_lft(&self, delta: &[f64]) -> Result<StateSpace, StructureError> {
        let nd = self.ndelta();
        check_delta(delta, nd)?;
        let gain = StateSpace::gain(Mat::from_fn(
            nd,
            nd,
            |i, j| {
                if i == j {
                    delta[i]
                } else {
                    0.0
                }
            },
        ))?;
        Ok(self.plant.lft_upper(&gain, nd, nd)?)
    }
}

pub(crate) fn check_delta(delta: &[f64], nd: usize) -> Result<(), StructureError> {
    if delta.len() != nd {
        return Err(StructureError::Length {
            what: "uncertain parameter values (delta)",
            expected: nd,
            found: delta.len(),
        });
    }
    check_list(delta, "uncertain parameter values (delta)")
}

impl ShearBuilding {
    /// Floor masses (kg) when M is diagonal, else None.
    pub fn story_masses(&self) -> Option<Vec<f64>> {
        let n = self.nfloors();
        let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || self.mass()[(i, j)] == 0.0));
        diagonal.then(|| (0..n).map(|i| self.mass()[(i, i)]).collect())
    }

    /// The building with stiffness `k_i (1 + r_k,i delta)` and mass `m_i (1 + r_m,i delta)` for
    /// the uncertain parameters `parameters` at values `delta` (one each), the same heights
    /// and the same damping matrix C.
    pub fn perturbed(
        &self,
        parameters: &[UncertainParameter],
        delta: &[f64],
    ) -> Result<ShearBuilding, StructureError> {
        check_delta(delta, parameters.len())?;
        let n = self.nfloors();
        let (mut mass, mut stiffness) = (vec![1.0; n], vec![1.0; n]);
        for (p, &d) in parameters.iter().zip(delta) {
            match *p {
                UncertainParameter::Stiffness { story, radius } if story >= 1 && story <= n => {
                    stiffness[story - 1] *= 1.0 + radius * d
                }
                UncertainParameter::Mass { floor, radius } if floor >= 1 && floor <= n => {
                    mass[floor - 1] *= 1.0 + radius * d
                }
                UncertainParameter::Stiffness { story: f, .. }
                | UncertainParameter::Mass { floor: f, .. } => {
                    return Err(StructureError::Floor {
                        what: "uncertain parameter",
                        floor: f,
                        nfloors: n,
                    })
                }
                UncertainParameter::ModeStiffness { .. } => {
                    return Err(StructureError::NotShearBuilding {
                        what: "a mode's stiffness is not a story parameter",
                    })
                }
            }
        }
        self.scaled(&mass, &stiffness, 1.0)
    }

    /// The building with floor masses `m_i mass[i]`, story stiffnesses `k_i stiffness[i]`, the
    /// same heights and the damping matrix `damping C` (the nominal C, not rebuilt from the
    /// scaled M and K: the same convention as [`UncertainModel`](crate::UncertainModel)'s
    /// LFT, so a sampled building is one the robust analysis covers). The one perturbed-building
    /// rule of plumb: the sampled checks (Monte Carlo, controller fragility, IDA) build theirs here.
    ///
    /// ```
    /// use plumb_structure::{Damping, ShearBuilding};
    /// let b = ShearBuilding::from_stories(&[1.0, 1.0], &[100.0, 100.0], &[3.0, 3.0])?
    ///     .with_damping(&Damping::Rayleigh { ratio_i: 0.05, mode_i: 1, ratio_j: 0.05, mode_j: 2 })?;
    /// let p = b.scaled(&[1.0, 1.05], &[0.9, 1.0], 1.0)?;
    /// assert_eq!(p.stiffness()[(0, 0)], 90.0 + 100.0);
    /// assert_eq!(p.mass()[(1, 1)], 1.05);
    /// assert_eq!(p.damping()[(0, 1)], b.damping()[(0, 1)]);
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    pub fn scaled(
        &self,
        mass: &[f64],
        stiffness: &[f64],
        damping: f64,
    ) -> Result<ShearBuilding, StructureError> {
        let (m, k) = self.shear_data()?;
        let n = m.len();
        for (what, f) in [("mass factors", mass), ("stiffness factors", stiffness)] {
            if f.len() != n {
                return Err(StructureError::Length {
                    what,
                    expected: n,
                    found: f.len(),
                });
            }
        }
        check_damping_factor(damping)?;
        let times =
            |v: &[f64], f: &[f64]| -> Vec<f64> { v.iter().zip(f).map(|(a, b)| a * b).collect() };
        ShearBuilding::from_stories(&times(&m, mass), &times(&k, stiffness), self.heights())?
            .with_damping(&Damping::Matrix(self.damping() * faer::Scale(damping)))
    }

    fn shear_data(&self) -> Result<(Vec<f64>, Vec<f64>), StructureError> {
        let m = self
            .story_masses()
            .ok_or(StructureError::NotShearBuilding {
                what: "M is not diagonal (one mass per floor)",
            })?;
        let k = self
            .story_stiffnesses()
            .map_err(|_| StructureError::NotShearBuilding {
                what: "K is not the shear-building assembly of story stiffnesses",
            })?;
        Ok((m, k))
    }

    /// The state-space model with the parametric uncertainty channel of `uncertainty` (see
    /// the module documentation). The building must be a shear building (diagonal M, K the
    /// assembly of story stiffnesses).
    pub fn uncertain_model(
        &self,
        actuators: &Actuators,
        sensors: &[Sensor],
        uncertainty: &ParametricUncertainty,
    ) -> Result<UncertainModel, StructureError> {
        let n = self.nfloors();
        uncertainty.validate(n)?;
        let (m, k) = self.shear_data()?;
        let nominal = self.model(actuators, sensors)?;
        let parameters = uncertainty.parameters();
        let nd = parameters.len();
        let mut acc_delta = Mat::zeros(n, nd);
        for (j, p) in parameters.iter().enumerate() {
            match *p {
                UncertainParameter::Stiffness { story, .. } => {
                    // -M^-1 T' e_s k_s: story s pushes floor s-1 and pulls floor s.
                    let s = story - 1;
                    acc_delta[(s, j)] = -k[s] / m[s];
                    if s > 0 {
                        acc_delta[(s - 1, j)] = k[s] / m[s - 1];
                    }
                }
                UncertainParameter::Mass { floor, .. } => acc_delta[(floor - 1, j)] = -1.0,
                // ParametricUncertainty::parameters gives stories and floors only
                UncertainParameter::ModeStiffness { .. } => {}
            }
        }
        Ok(UncertainModel {
            nominal,
            uncertainty: uncertainty.clone(),
            parameters,
            building: self.clone(),
            story_masses: m,
            story_stiffnesses: k,
            acc_delta,
        })
    }
}

impl UncertainModel {
    /// Number of uncertainty channels.
    pub fn ndelta(&self) -> usize {
        self.parameters.len()
    }

    /// Nominal floor masses (kg) and story stiffnesses (N/m).
    pub fn story_data(&self) -> (&[f64], &[f64]) {
        (&self.story_masses, &self.story_stiffnesses)
    }

    /// The building at parameter values `delta` (one per channel), built directly.
    pub fn perturbed_building(&self, delta: &[f64]) -> Result<ShearBuilding, StructureError> {
        self.building.perturbed(&self.parameters, delta)
    }

    /// The state-space model of the building at parameter values `delta`, built directly
    /// (same actuators and sensors).
    pub fn perturbed_model(&self, delta: &[f64]) -> Result<StructuralModel, StructureError> {
        self.perturbed_building(delta)?
            .model(&self.nominal.actuators, &self.nominal.sensors)
    }

    /// The uncertain generalised plant with regulated outputs z = C1 x + D12 u (see
    /// [`UncertainModel::generalised_plant_full`]).
    pub fn generalised_plant(
        &self,
        extra_w: &[(String, Mat<f64>)],
        c1: &Mat<f64>,
        d12: &Mat<f64>,
        z_names: &[String],
    ) -> Result<UncertainPlant, StructureError> {
        self.generalised_plant_full(extra_w, c1, None, d12, None, z_names)
    }

    /// The uncertain generalised plant: [`StructuralModel::generalised_plant_full`]'s plant
    /// with the uncertainty channel first ([`UncertainPlant`]). The regulated outputs are
    /// `z = C1 x + D11g a_g + D12 u + Wa a`, with `a` the floors' absolute accelerations and
    /// `z_acceleration = Wa` (nz x n, default 0): rows built from the model's accelerations
    /// must be given as Wa, not folded into C1, for they depend on the mass and stiffness
    /// (C1 and D12 are taken as independent of them, as displacement, drift and effort rows
    /// are). Acceleration sensors see the uncertainty; the extra channels act on the state
    /// derivative directly and do not.
    pub fn generalised_plant_full(
        &self,
        extra_w: &[(String, Mat<f64>)],
        c1: &Mat<f64>,
        d11_ground: Option<&Mat<f64>>,
        d12: &Mat<f64>,
        z_acceleration: Option<&Mat<f64>>,
        z_names: &[String],
    ) -> Result<UncertainPlant, StructureError> {
        let model = &self.nominal;
        let (n, nx, nu, ny) = (
            model.nfloors(),
            model.nstates(),
            model.ncontrols(),
            model.nsensors(),
        );
        let nz = c1.nrows();
        let nd = self.ndelta();
        // Acceleration rows of z folded into C1 and D12 for the nominal plant.
        let (c1, d12) = match z_acceleration {
            Some(wa) => {
                check_shape(wa.as_ref(), "regulated acceleration weights", nz, n)?;
                check_finite(wa.as_ref(), "regulated acceleration weights")?;
                check_shape(c1.as_ref(), "C1", nz, nx)?;
                check_shape(d12.as_ref(), "D12", nz, nu)?;
                (
                    c1 + wa * &model.abs_acceleration.0,
                    d12 + wa * &model.abs_acceleration.1,
                )
            }
            None => (c1.clone(), d12.clone()),
        };
        let p0 = model.generalised_plant_full(extra_w, &c1, d11_ground, &d12, z_names)?;
        let (nin, nout) = (p0.ninputs(), p0.noutputs());
        let e = &self.acc_delta;

        // Uncertainty inputs: state derivative [0; E], z rows Wa E, acceleration sensors E.
        let b_delta = Mat::from_fn(nx, nd, |i, j| if i >= n { e[(i - n, j)] } else { 0.0 });
        let mut d_out_delta = Mat::zeros(nout, nd);
        if let Some(wa) = z_acceleration {
            let we = wa * e;
            d_out_delta
                .as_mut()
                .submatrix_mut(0, 0, nz, nd)
                .copy_from(&we);
        }
        for (r, s) in model.sensors.iter().enumerate() {
            if s.kind == SensorKind::AbsoluteAcceleration {
                for j in 0..nd {
                    d_out_delta[(nz + r, j)] = e[(s.floor - 1, j)];
                }
            }
        }
        // Uncertainty outputs: r_k T q for stiffness, r_m (a_nominal + E w_delta) for mass.
        let mut c_delta = Mat::zeros(nd, nx);
        let mut d_delta_in = Mat::zeros(nd, nin);
        let mut d_delta_delta = Mat::zeros(nd, nd);
        let u0 = nin - nu;
        for (i, p) in self.parameters.iter().enumerate() {
            match *p {
                UncertainParameter::Stiffness { story, radius } => {
                    let s = story - 1;
                    c_delta[(i, s)] = radius;
                    if s > 0 {
                        c_delta[(i, s - 1)] = -radius;
                    }
                }
                UncertainParameter::Mass { floor, radius } => {
                    let f = floor - 1;
                    for j in 0..nx {
                        c_delta[(i, j)] = radius * model.abs_acceleration.0[(f, j)];
                    }
                    for j in 0..nu {
                        d_delta_in[(i, u0 + j)] = radius * model.abs_acceleration.1[(f, j)];
                    }
                    for j in 0..nd {
                        d_delta_delta[(i, j)] = radius * e[(f, j)];
                    }
                }
                // ParametricUncertainty::parameters gives stories and floors only
                UncertainParameter::ModeStiffness { .. } => {}
            }
        }
        let b = Mat::from_fn(nx, nd + nin, |i, j| {
            if j < nd {
                b_delta[(i, j)]
            } else {
                p0.b[(i, j - nd)]
            }
        });
        let c = Mat::from_fn(nd + nout, nx, |i, j| {
            if i < nd {
                c_delta[(i, j)]
            } else {
                p0.c[(i - nd, j)]
            }
        });
        let d = Mat::from_fn(nd + nout, nd + nin, |i, j| match (i < nd, j < nd) {
            (true, true) => d_delta_delta[(i, j)],
            (true, false) => d_delta_in[(i, j - nd)],
            (false, true) => d_out_delta[(i - nd, j)],
            (false, false) => p0.d[(i - nd, j - nd)],
        });
        UncertainPlant::with_channels(&p0, (b, c, d), self.parameters.clone(), ny, nu)
    }
}

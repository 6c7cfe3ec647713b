//! The state-space model of a building with actuators and sensors, and the generalised plant.

use faer::Mat;
use plumb_lti::StateSpace;

use plumb_dense::{check_finite, check_shape};

use crate::{Actuators, Sensor, StructureError};

/// Name of the ground-acceleration input in every system this crate builds.
pub const GROUND_INPUT: &str = "ground_acceleration";

/// Signal names of a [`StructuralModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct ModelNames {
    /// `q1..qn` (m), then `dq1..dqn` (m/s).
    pub states: Vec<String>,
    /// [`GROUND_INPUT`].
    pub ground: String,
    /// One per actuator (the [`Actuators::names`]).
    pub controls: Vec<String>,
    /// One per sensor ([`Sensor::name`]).
    pub sensors: Vec<String>,
    /// One noise input per sensor: `noise_<sensor name>`.
    pub noise: Vec<String>,
}

/// A linear model of a shear building driven by ground acceleration a_g (m/s^2) and control
/// forces u (control units), with state x = [q; q'], q the floor displacements relative to the
/// ground (m), q' their velocities (m/s):
///
/// ```text
///   M q'' + C q' + K q = -M 1 a_g + B0 s u        (s = unit_newtons)
///   x' = A x + b_ground a_g + b_force u,
///   A = [0 I; -M^-1 K  -M^-1 C],  b_ground = [0; -1],  b_force = [0; M^-1 B0 s]
/// ```
///
/// (the seed's eq. 6; Chopra, *Dynamics of Structures*, eq. 9.4.9). Each output block is a pair
/// (C, D_force): rows = C x + D_force u. The absolute acceleration q'' + 1 a_g =
/// M^-1 (-C q' - K q + B0 s u) has no ground feedthrough, and neither has any other output.
#[derive(Debug, Clone, PartialEq)]
pub struct StructuralModel {
    /// 2n x 2n.
    pub a: Mat<f64>,
    /// 2n x 1: -1 on the velocity rows.
    pub b_ground: Mat<f64>,
    /// 2n x nu, per control unit.
    pub b_force: Mat<f64>,
    /// ny x 2n sensor rows.
    pub c_sensor: Mat<f64>,
    /// ny x nu: direct feedthrough of forces to the sensors (nonzero for accelerations).
    pub d_sensor_force: Mat<f64>,
    /// ny x ny diagonal of sensor noise gains.
    pub sensor_noise: Mat<f64>,
    /// Floor displacements (n rows, m).
    pub displacement: (Mat<f64>, Mat<f64>),
    /// Floor velocities (n rows, m/s).
    pub velocity: (Mat<f64>, Mat<f64>),
    /// Floor absolute accelerations (n rows, m/s^2).
    pub abs_acceleration: (Mat<f64>, Mat<f64>),
    /// Story drifts q_j - q_{j-1} (n rows, m).
    pub drift: (Mat<f64>, Mat<f64>),
    /// Actuator forces (nu rows, N).
    pub story_force: (Mat<f64>, Mat<f64>),
    /// Base shear `sum_i m_i a_abs,i` (1 row, N) with the building's base-shear masses (the
    /// floor masses of a shear building, [`crate::Building::base_shear_masses`]); not among
    /// [`StructuralModel::physical_outputs`].
    pub base_shear: (Mat<f64>, Mat<f64>),
    /// Signal names.
    pub names: ModelNames,
    /// The actuators the model was built with.
    pub actuators: Actuators,
    /// The sensors the model was built with.
    pub sensors: Vec<Sensor>,
}

/// The single row `sum_i w_i (C_i, D_i)` of an output block.
pub(crate) fn weighted_rows(w: &[f64], block: &(Mat<f64>, Mat<f64>)) -> (Mat<f64>, Mat<f64>) {
    let (c, d) = block;
    let row = |m: &Mat<f64>| {
        Mat::from_fn(1, m.ncols(), |_, j| {
            (0..m.nrows()).map(|i| w[i] * m[(i, j)]).sum::<f64>()
        })
    };
    (row(c), row(d))
}

pub(crate) fn stack(blocks: &[&Mat<f64>], cols: usize) -> Mat<f64> {
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = Mat::zeros(rows, cols);
    let mut r0 = 0;
    for b in blocks {
        for i in 0..b.nrows() {
            for j in 0..cols {
                out[(r0 + i, j)] = b[(i, j)];
            }
        }
        r0 += b.nrows();
    }
    out
}

pub(crate) fn hcat(blocks: &[&Mat<f64>], rows: usize) -> Mat<f64> {
    let cols: usize = blocks.iter().map(|b| b.ncols()).sum();
    let mut out = Mat::zeros(rows, cols);
    let mut c0 = 0;
    for b in blocks {
        for j in 0..b.ncols() {
            for i in 0..rows {
                out[(i, c0 + j)] = b[(i, j)];
            }
        }
        c0 += b.ncols();
    }
    out
}

impl StructuralModel {
    /// Number of states (2 n).
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }
    /// Number of floors (the rows of the displacement block; n for a shear building).
    pub fn nfloors(&self) -> usize {
        self.displacement.0.nrows()
    }
    /// Number of controls.
    pub fn ncontrols(&self) -> usize {
        self.b_force.ncols()
    }
    /// Number of sensors (measurements).
    pub fn nsensors(&self) -> usize {
        self.c_sensor.nrows()
    }

    /// The generalised plant with regulated outputs z = C1 x + D12 u (no direct feed of w to z):
    /// see [`StructuralModel::generalised_plant_full`].
    pub fn generalised_plant(
        &self,
        extra_w: &[(String, Mat<f64>)],
        c1: &Mat<f64>,
        d12: &Mat<f64>,
        z_names: &[String],
    ) -> Result<StateSpace, StructureError> {
        self.generalised_plant_full(extra_w, c1, None, d12, z_names)
    }

    /// The generalised plant, a [`StateSpace`] partitioned as `hinfsyn` reads it:
    ///
    /// ```text
    ///   inputs  = [ a_g ; v_1 .. v_ny ; f_1 .. f_ne ; u_1 .. u_nu ]
    ///             (w = ground acceleration, one noise per sensor, the extra channels; then u)
    ///   outputs = [ z_1 .. z_nz ; y_1 .. y_ny ]
    ///   z = C1 x + D11g a_g + D12 u
    ///   y = C_sensor x + diag(noise gains) v + D_sensor_force u
    /// ```
    ///
    /// Each extra channel is (name, 2n x 1 column of B1); extra channels feed neither z nor y
    /// directly. `d11_ground` (nz x 1, default 0) is the direct feed of a_g to z, needed only for
    /// rows that measure relative acceleration. Input names: [`GROUND_INPUT`], `noise_<sensor>`,
    /// the extra names, the control names; output names: `z_names`, then the sensor names.
    /// Partition with `nmeas = nsensors()`, `ncon = ncontrols()`.
    pub fn generalised_plant_full(
        &self,
        extra_w: &[(String, Mat<f64>)],
        c1: &Mat<f64>,
        d11_ground: Option<&Mat<f64>>,
        d12: &Mat<f64>,
        z_names: &[String],
    ) -> Result<StateSpace, StructureError> {
        let nx = self.nstates();
        let nu = self.ncontrols();
        let ny = self.nsensors();
        let nz = c1.nrows();
        let ne = extra_w.len();
        check_shape(c1.as_ref(), "C1", nz, nx)?;
        check_shape(d12.as_ref(), "D12", nz, nu)?;
        check_finite(c1.as_ref(), "C1")?;
        check_finite(d12.as_ref(), "D12")?;
        let d11g = match d11_ground {
            Some(d) => {
                check_shape(d.as_ref(), "D11 (ground column)", nz, 1)?;
                check_finite(d.as_ref(), "D11 (ground column)")?;
                d.clone()
            }
            None => Mat::zeros(nz, 1),
        };
        if z_names.len() != nz {
            return Err(StructureError::Names {
                what: "regulated output names",
                expected: nz,
                found: z_names.len(),
            });
        }
        for (_, col) in extra_w {
            check_shape(col.as_ref(), "extra disturbance column", nx, 1)?;
            check_finite(col.as_ref(), "extra disturbance column")?;
        }
        let extras: Vec<&Mat<f64>> = extra_w.iter().map(|(_, c)| c).collect();
        let zero_noise_b = Mat::zeros(nx, ny);
        let mut b_blocks: Vec<&Mat<f64>> = vec![&self.b_ground, &zero_noise_b];
        b_blocks.extend(extras.iter().copied());
        b_blocks.push(&self.b_force);
        let b = hcat(&b_blocks, nx);
        let c = stack(&[c1, &self.c_sensor], nx);
        let z_noise = Mat::zeros(nz, ny);
        let z_extra = Mat::zeros(nz, ne);
        let y_ground = Mat::zeros(ny, 1);
        let y_extra = Mat::zeros(ny, ne);
        let dz = hcat(&[&d11g, &z_noise, &z_extra, d12], nz);
        let dy = hcat(
            &[
                &y_ground,
                &self.sensor_noise,
                &y_extra,
                &self.d_sensor_force,
            ],
            ny,
        );
        let d = stack(&[&dz, &dy], 1 + ny + ne + nu);
        let inputs: Vec<String> = std::iter::once(self.names.ground.clone())
            .chain(self.names.noise.iter().cloned())
            .chain(extra_w.iter().map(|(n, _)| n.clone()))
            .chain(self.names.controls.iter().cloned())
            .collect();
        let outputs: Vec<String> = z_names
            .iter()
            .cloned()
            .chain(self.names.sensors.iter().cloned())
            .collect();
        Ok(StateSpace::new(self.a.clone(), b, c, d)?
            .with_input_names(inputs)?
            .with_output_names(outputs)?)
    }

    /// The physical responses: inputs [a_g; u], outputs
    /// [q (n, m); q' (n, m/s); absolute acceleration (n, m/s^2); drift (n, m);
    /// actuator force (nu, N)], named `disp_floor<i>`, `vel_floor<i>`, `acc_abs_floor<i>`,
    /// `drift_story<j>`, `force_<control name>`.
    pub fn physical_outputs(&self) -> Result<StateSpace, StructureError> {
        let nx = self.nstates();
        let nu = self.ncontrols();
        let b = hcat(&[&self.b_ground, &self.b_force], nx);
        let blocks = [
            &self.displacement,
            &self.velocity,
            &self.abs_acceleration,
            &self.drift,
            &self.story_force,
        ];
        let c = stack(&blocks.map(|b| &b.0), nx);
        let df = stack(&blocks.map(|b| &b.1), nu);
        let ground = Mat::zeros(c.nrows(), 1);
        let d = hcat(&[&ground, &df], c.nrows());
        let inputs: Vec<String> = std::iter::once(self.names.ground.clone())
            .chain(self.names.controls.iter().cloned())
            .collect();
        let outputs = self.physical_output_names();
        Ok(StateSpace::new(self.a.clone(), b, c, d)?
            .with_input_names(inputs)?
            .with_output_names(outputs)?)
    }

    /// The story drift rates `d/dt (q_j - q_(j-1))` as a map on the state derivative: the
    /// drift rows (n x 2n; the drift has no force feedthrough), named `drift_rate_story<j>`
    /// (m/s). Given to plumb-sim's loops (`with_rates(map, names, "m/s")`) they record
    /// `drift x'` with every input acting, which differs from the difference of the floor
    /// velocities where an input enters the displacement rows (the seed's unmodelled f).
    pub fn drift_rates(&self) -> (Mat<f64>, Vec<String>) {
        let names = (1..=self.nfloors())
            .map(|j| format!("drift_rate_story{j}"))
            .collect();
        (self.drift.0.clone(), names)
    }

    /// Names of the physical outputs, in the order of [`StructuralModel::physical_outputs`].
    pub fn physical_output_names(&self) -> Vec<String> {
        let n = self.nfloors();
        (1..=n)
            .map(|i| format!("disp_floor{i}"))
            .chain((1..=n).map(|i| format!("vel_floor{i}")))
            .chain((1..=n).map(|i| format!("acc_abs_floor{i}")))
            .chain((1..=n).map(|i| format!("drift_story{i}")))
            .chain(self.names.controls.iter().map(|u| format!("force_{u}")))
            .collect()
    }

    /// The plant for closed-loop simulation: the same inputs as
    /// [`StructuralModel::generalised_plant`] (`[a_g; noise; extra; u]`), outputs
    /// `[physical outputs (4n + nu); y (ny)]`. Its lower LFT with a controller designed on the
    /// generalised plant (`lft_lower(k, nsensors(), ncontrols())`) maps the exogenous inputs to
    /// the physical responses of the controlled building, with the same extra channels
    /// (e.g. the robust designs' f) acting on the structure.
    pub fn physical_plant(
        &self,
        extra_w: &[(String, Mat<f64>)],
    ) -> Result<StateSpace, StructureError> {
        let nx = self.nstates();
        let nu = self.ncontrols();
        let blocks = [
            &self.displacement,
            &self.velocity,
            &self.abs_acceleration,
            &self.drift,
            &self.story_force,
        ];
        let c = stack(&blocks.map(|b| &b.0), nx);
        let d = stack(&blocks.map(|b| &b.1), nu);
        self.generalised_plant_full(extra_w, &c, None, &d, &self.physical_output_names())
    }

    /// The measurement system: inputs [a_g; v (one per sensor); u], outputs y (the sensors with
    /// their noise).
    pub fn measurements(&self) -> Result<StateSpace, StructureError> {
        let nx = self.nstates();
        let ny = self.nsensors();
        let zn = Mat::zeros(nx, ny);
        let b = hcat(&[&self.b_ground, &zn, &self.b_force], nx);
        let yg = Mat::zeros(ny, 1);
        let d = hcat(&[&yg, &self.sensor_noise, &self.d_sensor_force], ny);
        let inputs: Vec<String> = std::iter::once(self.names.ground.clone())
            .chain(self.names.noise.iter().cloned())
            .chain(self.names.controls.iter().cloned())
            .collect();
        Ok(
            StateSpace::new(self.a.clone(), b, self.c_sensor.clone(), d)?
                .with_input_names(inputs)?
                .with_output_names(self.names.sensors.clone())?,
        )
    }
}

//! The state-space model of a general [`Building`] with actuators and sensors at its floors,
//! and what plumb-sync's floor-based regulated outputs need on it.

use faer::Mat;

use plumb_dense::{check_finite, check_shape, mul, DenseError, Parallelism};

use crate::la::spd_solve;
use crate::model::weighted_rows;
use crate::{
    Actuators, Building, ModelNames, Sensor, SensorKind, StructuralModel, StructureError,
    GROUND_INPUT,
};

impl Building {
    /// The state-space model of this building, x = [q; q'] (2n states over its n degrees of
    /// freedom), with actuators and sensors at its floors:
    ///
    /// ```text
    ///   x' = [0 I; -M^-1 K  -M^-1 C] x + [0; -r] a_g + [0; M^-1 W' B0 s] u
    /// ```
    ///
    /// `actuators.placement` is floors x actuators (B0, dimensionless; [`Actuators`]), its
    /// floor forces distributed over the degrees of freedom by the floor map W
    /// ([`crate::Floor`]); sensors name floors (or stories, for drifts). The output blocks are
    /// per floor: displacement `W q`, velocity `W q'`, absolute acceleration
    /// `W (q'' + r a_g) = W M^-1 (-K q - C q' + W' B0 s u)` (which assumes `W r = 1`, the floors
    /// move with the ground; [`Building::model`] checks it to 1e-9), drift `T W q` (T the
    /// drift operator), actuator force `s u`, and the base shear with
    /// [`Building::base_shear_masses`].
    ///
    /// The model's floor state `[W q; W q']` is what plumb-sync's `RegulatedOutputs` (built
    /// for `nfloors` floors) is written on: [`StructuralModel::lift_floor_rows`] maps its rows
    /// onto this model's state.
    pub fn model(
        &self,
        actuators: &Actuators,
        sensors: &[Sensor],
    ) -> Result<StructuralModel, StructureError> {
        let n = self.ndof();
        let nf = self.nfloors();
        if actuators.nfloors() != nf {
            return Err(StructureError::Dense(DenseError::Dimension {
                what: "actuator placement",
                expected_rows: nf,
                expected_cols: actuators.nactuators(),
                rows: actuators.nfloors(),
                cols: actuators.nactuators(),
            }));
        }
        check_finite(actuators.placement.as_ref(), "actuator placement")?;
        crate::la::check_positive_list(&[actuators.unit_newtons], "unit_newtons")?;
        for s in sensors {
            s.validate(nf)?;
        }
        let w = self.floor_map();
        for i in (0..nf).filter(|_| !self.modal_basis) {
            let wr: f64 = (0..n).map(|j| w[(i, j)] * self.r[j]).sum();
            if (wr - 1.0).abs() > 1e-9 {
                return Err(StructureError::Numerical {
                    what: "floor map",
                    detail: format!(
                        "floor {:?} moves by {wr} under a unit ground displacement (W r must be 1)",
                        self.floors[i].name
                    ),
                });
            }
        }
        let nu = actuators.nactuators();
        let ny = sensors.len();
        let par = Parallelism::Auto.par(n);
        let l = self.chol_m.as_ref();
        let minv_k = spd_solve(l, self.k.as_ref());
        let minv_c = spd_solve(l, self.c.as_ref());
        // floor forces onto the degrees of freedom: W' B0 s
        let b_dof = mul(w.transpose(), actuators.force_matrix(), par);
        let minv_b = spd_solve(l, b_dof.as_ref());

        let mut a = Mat::zeros(2 * n, 2 * n);
        let mut b_ground = Mat::zeros(2 * n, 1);
        let mut b_force = Mat::zeros(2 * n, nu);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -minv_k[(i, j)];
                a[(n + i, n + j)] = -minv_c[(i, j)];
            }
            b_ground[(n + i, 0)] = -self.r[i];
            for j in 0..nu {
                b_force[(n + i, j)] = minv_b[(i, j)];
            }
        }

        let on_q = |rows: &Mat<f64>, offset: usize| {
            Mat::from_fn(rows.nrows(), 2 * n, |i, j| {
                if j >= offset && j < offset + n {
                    rows[(i, j - offset)]
                } else {
                    0.0
                }
            })
        };
        let displacement = (on_q(&w, 0), Mat::zeros(nf, nu));
        let velocity = (on_q(&w, n), Mat::zeros(nf, nu));
        let bottom = Mat::from_fn(n, 2 * n, |i, j| a[(n + i, j)]);
        let abs_acceleration = (self.on_floors(&bottom), self.on_floors(&minv_b));
        let drift = {
            let t = Mat::from_fn(nf, nf, |i, j| {
                if i == j {
                    1.0
                } else if i == j + 1 {
                    -1.0
                } else {
                    0.0
                }
            });
            (on_q(&mul(&t, &w, par), 0), Mat::zeros(nf, nu))
        };
        let story_force = (
            Mat::zeros(nu, 2 * n),
            Mat::from_fn(
                nu,
                nu,
                |i, j| {
                    if i == j {
                        actuators.unit_newtons
                    } else {
                        0.0
                    }
                },
            ),
        );
        let base_shear = weighted_rows(&self.base_shear_masses, &abs_acceleration);

        let mut c_sensor = Mat::zeros(ny, 2 * n);
        let mut d_sensor_force = Mat::zeros(ny, nu);
        let mut sensor_noise = Mat::zeros(ny, ny);
        for (r, s) in sensors.iter().enumerate() {
            let row = s.floor - 1;
            let (c, d) = match s.kind {
                SensorKind::AbsoluteAcceleration => &abs_acceleration,
                SensorKind::RelativeDisplacement => &displacement,
                SensorKind::RelativeVelocity => &velocity,
                SensorKind::Drift => &drift,
            };
            for j in 0..2 * n {
                c_sensor[(r, j)] = c[(row, j)];
            }
            for j in 0..nu {
                d_sensor_force[(r, j)] = d[(row, j)];
            }
            sensor_noise[(r, r)] = s.noise_gain;
        }
        for (what, m) in [("A", &a), ("B_force", &b_force), ("C_sensor", &c_sensor)] {
            check_finite(m.as_ref(), what)?;
        }
        let states = (1..=n)
            .map(|i| format!("q{i}"))
            .chain((1..=n).map(|i| format!("dq{i}")))
            .collect();
        let sensor_names: Vec<String> = sensors.iter().map(Sensor::name).collect();
        let noise = sensor_names.iter().map(|s| format!("noise_{s}")).collect();
        Ok(StructuralModel {
            a,
            b_ground,
            b_force,
            c_sensor,
            d_sensor_force,
            sensor_noise,
            displacement,
            velocity,
            abs_acceleration,
            drift,
            story_force,
            base_shear,
            names: ModelNames {
                states,
                ground: GROUND_INPUT.to_string(),
                controls: actuators.names.clone(),
                sensors: sensor_names,
                noise,
            },
            actuators: actuators.clone(),
            sensors: sensors.to_vec(),
        })
    }
}

impl Building {
    /// `W X`: each floor's row `sum_d w_d X[d, :]` over its own weights only, in their order
    /// (a floor that is one degree of freedom copies its row exactly, as a shear building's
    /// equations have it).
    fn on_floors(&self, x: &Mat<f64>) -> Mat<f64> {
        let mut out = Mat::zeros(self.nfloors(), x.ncols());
        for (i, f) in self.floors.iter().enumerate() {
            for j in 0..x.ncols() {
                let mut s = 0.0;
                for (k, &(d, w)) in f.weights.iter().enumerate() {
                    s = if k == 0 {
                        w * x[(d, j)]
                    } else {
                        s + w * x[(d, j)]
                    };
                }
                out[(i, j)] = s;
            }
        }
        out
    }
}

impl StructuralModel {
    /// The floor state map S (2 nfloors x nstates): `[x_floor; x_floor'] = S x`, the rows of
    /// the displacement and velocity blocks. The identity for a shear building's model.
    pub fn floor_state_map(&self) -> Mat<f64> {
        crate::model::stack(&[&self.displacement.0, &self.velocity.0], self.nstates())
    }

    /// Rows written on the floor state `[x_floor; x_floor']` (2 nfloors columns, as
    /// plumb-sync's `RegulatedOutputs::new(nfloors, ncontrols)` builds C1) as rows on this
    /// model's state: `C1 S` ([`StructuralModel::floor_state_map`]). So the synchronised
    /// drift errors per story of any model are `(I + alpha T) W q`; on a shear building's model
    /// the rows are returned unchanged.
    ///
    /// ```
    /// use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
    /// use plumb_sync::{Alpha, RegulatedOutputs};
    ///
    /// let b = seed_building().to_building();
    /// let model = b.model(&seed_actuators(), &seed_sensors())?;
    /// let reg = RegulatedOutputs::new(5, 5)
    ///     .coupled_error(Alpha::Scalar(1.0), 100.0)
    ///     .effort(1.0)
    ///     .build()
    ///     .unwrap();
    /// let c1 = model.lift_floor_rows(&reg.c1)?;
    /// let p = model.generalised_plant(&[], &c1, &reg.d12, &reg.names)?;
    /// assert_eq!((p.nstates(), p.ninputs(), p.noutputs()), (10, 9, 13));
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    pub fn lift_floor_rows(&self, c1_floor: &Mat<f64>) -> Result<Mat<f64>, StructureError> {
        let nf = self.nfloors();
        check_shape(
            c1_floor.as_ref(),
            "rows on the floor state",
            c1_floor.nrows(),
            2 * nf,
        )?;
        check_finite(c1_floor.as_ref(), "rows on the floor state")?;
        let s = self.floor_state_map();
        Ok(mul(c1_floor, &s, Parallelism::Auto.par(self.nstates())))
    }
}

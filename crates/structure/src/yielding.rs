//! What a yielding evaluation model needs from the building: the elastic story stiffnesses
//! and how story forces enter the model.
//!
//! A story force `s_j` (N) acts like an inter-story actuator of one newton per unit in story
//! j: `+s_j` on floor j, `-s_j` on floor j-1. A hysteretic story whose restoring force is `f_j`
//! instead of the linear `k_j d_j` is the linear model plus the story force
//! `s_j = k_j d_j - f_j` (plumb-sim's `HystereticStories` takes these maps).

use faer::Mat;

use crate::{shear_stiffness, Actuators, ShearBuilding, StructuralModel, StructureError};
use plumb_dense::{max_abs, DenseError};

/// Story kinematics and story-force input maps of a [`StructuralModel`], x = [q; q'].
#[derive(Debug, Clone, PartialEq)]
pub struct StoryForceMaps {
    /// Story drifts `d = drift x` (n x 2n), story 1 first.
    pub drift: Mat<f64>,
    /// Story drift rates from the state, `drift_rate x = T q'` (n x 2n): the velocity map of
    /// inter-story devices (inputs that enter the displacement rows add `drift B1 w`).
    pub drift_rate: Mat<f64>,
    /// State derivative per newton of story force (2n x n): `[0; M^-1 T']`, `T` the drift
    /// operator.
    pub state: Mat<f64>,
    /// Sensor outputs per newton of story force (nsensors x n): nonzero for accelerometers.
    pub sensors: Mat<f64>,
    /// The rows of [`StructuralModel::physical_outputs`] per newton of story force
    /// ((4n + ncontrols) x n): the absolute accelerations; the actuator-force rows are zero.
    pub physical: Mat<f64>,
}

impl ShearBuilding {
    /// The elastic inter-story stiffnesses (N/m, story 1 first) of a shear building: read off
    /// the tridiagonal K (`k_j = -K[j-1][j]` for j >= 2, `k_1 = K[1][1] - k_2`). Errors if K is
    /// not the shear-building assembly of positive story stiffnesses (to 1e-10 of max|K|).
    pub fn story_stiffnesses(&self) -> Result<Vec<f64>, StructureError> {
        let k = self.stiffness();
        let n = self.nfloors();
        let mut ks = vec![0.0; n];
        for j in 1..n {
            ks[j] = -k[(j - 1, j)];
        }
        ks[0] = k[(0, 0)] - if n > 1 { ks[1] } else { 0.0 };
        for (i, &v) in ks.iter().enumerate() {
            if v.is_nan() || v <= 0.0 {
                return Err(StructureError::Numerical {
                    what: "story stiffnesses",
                    detail: format!(
                        "story {} has stiffness {v:e}: K is not a shear building's",
                        i + 1
                    ),
                });
            }
        }
        let rebuilt = shear_stiffness(&ks);
        let scale = max_abs(k.as_ref());
        let diff = max_abs((&rebuilt - k).as_ref());
        if diff > 1e-10 * scale {
            return Err(StructureError::Numerical {
                what: "story stiffnesses",
                detail: format!(
                    "K differs from the shear-building assembly by {:e} (relative): not a shear building",
                    diff / scale
                ),
            });
        }
        Ok(ks)
    }

    /// The story kinematics and story-force maps of `model` (built from this building):
    /// drifts, drift rates and the input columns of one newton of story force in each story.
    pub fn story_force_maps(
        &self,
        model: &StructuralModel,
    ) -> Result<StoryForceMaps, StructureError> {
        let n = self.nfloors();
        if model.nfloors() != n {
            return Err(StructureError::Dense(DenseError::Dimension {
                what: "structural model for the story-force maps",
                expected_rows: 2 * n,
                expected_cols: 2 * n,
                rows: model.nstates(),
                cols: model.nstates(),
            }));
        }
        let unit = Actuators::every_story(n, 1.0)?;
        let m1 = self.model(&unit, &model.sensors)?;
        let drift = model.drift.0.clone();
        let drift_rate = Mat::from_fn(
            n,
            2 * n,
            |i, j| if j >= n { drift[(i, j - n)] } else { 0.0 },
        );
        let nu = model.ncontrols();
        let physical = Mat::from_fn(4 * n + nu, n, |i, j| {
            if (2 * n..3 * n).contains(&i) {
                m1.abs_acceleration.1[(i - 2 * n, j)]
            } else {
                0.0
            }
        });
        Ok(StoryForceMaps {
            drift,
            drift_rate,
            state: m1.b_force,
            sensors: m1.d_sensor_force,
            physical,
        })
    }
}

//! Measurements.

use serde::{Deserialize, Serialize};

use crate::StructureError;

/// What a sensor measures. Displacements and velocities are relative to the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    /// Absolute (inertial) acceleration of a floor, m/s^2: q_i'' + a_g.
    AbsoluteAcceleration,
    /// Displacement of a floor relative to the ground, m.
    RelativeDisplacement,
    /// Velocity of a floor relative to the ground, m/s.
    RelativeVelocity,
    /// Drift of a story, q_j - q_{j-1} (q_0 = 0), m.
    Drift,
}

/// One sensor: its kind, the floor (1-based; for [`SensorKind::Drift`] the story) and the gain
/// of its noise channel (measurement = signal + noise_gain * v, v one exogenous input).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensor {
    pub kind: SensorKind,
    pub floor: usize,
    pub noise_gain: f64,
}

impl Sensor {
    /// A sensor of any kind.
    pub fn new(kind: SensorKind, floor: usize, noise_gain: f64) -> Self {
        Self {
            kind,
            floor,
            noise_gain,
        }
    }
    /// Absolute acceleration of `floor`.
    pub fn absolute_acceleration(floor: usize, noise_gain: f64) -> Self {
        Self::new(SensorKind::AbsoluteAcceleration, floor, noise_gain)
    }
    /// Relative displacement of `floor`.
    pub fn displacement(floor: usize, noise_gain: f64) -> Self {
        Self::new(SensorKind::RelativeDisplacement, floor, noise_gain)
    }
    /// Relative velocity of `floor`.
    pub fn velocity(floor: usize, noise_gain: f64) -> Self {
        Self::new(SensorKind::RelativeVelocity, floor, noise_gain)
    }
    /// Drift of `story`.
    pub fn drift(story: usize, noise_gain: f64) -> Self {
        Self::new(SensorKind::Drift, story, noise_gain)
    }

    /// The signal name: `acc_abs_floor<i>`, `disp_floor<i>`, `vel_floor<i>` or `drift_story<j>`.
    pub fn name(&self) -> String {
        match self.kind {
            SensorKind::AbsoluteAcceleration => format!("acc_abs_floor{}", self.floor),
            SensorKind::RelativeDisplacement => format!("disp_floor{}", self.floor),
            SensorKind::RelativeVelocity => format!("vel_floor{}", self.floor),
            SensorKind::Drift => format!("drift_story{}", self.floor),
        }
    }

    pub(crate) fn validate(&self, nfloors: usize) -> Result<(), StructureError> {
        if self.floor == 0 || self.floor > nfloors {
            return Err(StructureError::Floor {
                what: "sensor",
                floor: self.floor,
                nfloors,
            });
        }
        if !self.noise_gain.is_finite() {
            return Err(StructureError::NonFinite {
                what: "sensor noise gain",
                index: self.floor,
            });
        }
        if self.noise_gain < 0.0 {
            return Err(StructureError::Negative {
                what: "sensor noise gain",
                index: self.floor,
                value: self.noise_gain,
            });
        }
        Ok(())
    }
}

//! Real devices and yielding stories in an experiment file: the TOML of actuator models
//! (`[actuators]` and a controller's `actuators = {...}`), MR dampers (`mr_damper = {...}` of a
//! `clipped_optimal` controller), the yielding evaluation building (`[yielding]`) and the
//! integrator settings of the evaluation runs (`[evaluation]`), and their validated forms.
//! Every field is documented in `configs/README.md`.

use serde::Deserialize;
use toml::Spanned;

use plumb_sim::{BoucWenStory, Integrator};

use super::raw::NumOrList;

/// `[actuators].model` and `controllers[].actuators.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorKeyword {
    /// The force is the command.
    Ideal,
    /// `tau f' + f = u_cmd`, `tau = 1 / (2 pi bandwidth_hz)`.
    FirstOrder,
    /// The servo-hydraulic actuator with the servovalve's nonlinear flow: its force is
    /// bounded by the supply pressure, with control-structure interaction (plumb-sim's
    /// `ActuatorModel::Hydraulic`).
    Hydraulic,
    /// The same actuator linearised about the valve's null (Dyke et al. 1995): no force
    /// bound (plumb-sim's `ActuatorModel::HydraulicLinear`).
    HydraulicLinear,
}

impl ActuatorKeyword {
    /// Whether the model is a servo-hydraulic actuator (the `hydraulic` table applies).
    pub fn is_hydraulic(self) -> bool {
        matches!(self, Self::Hydraulic | Self::HydraulicLinear)
    }
}

/// `[evaluation].integrator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKeyword {
    Auto,
    Dopri45,
    Rosenbrock,
}

impl IntegratorKeyword {
    pub fn integrator(self) -> Integrator {
        match self {
            Self::Auto => Integrator::Auto,
            Self::Dopri45 => Integrator::Dopri45,
            Self::Rosenbrock => Integrator::Rosenbrock,
        }
    }
}

/// `excitations[].building`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BuildingKeyword {
    /// The linear building the controllers were designed on.
    Linear,
    /// The `[yielding]` building (Bouc-Wen stories).
    Yielding,
}

/// The servo-hydraulic actuator's parameters (`hydraulic` and `hydraulic_linear`); each
/// overrides plumb's sizing rule for the actuator's capacity and stroke.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHydraulic {
    pub stroke_m: Option<Spanned<f64>>,
    pub oil_stiffness_n_per_m: Option<Spanned<f64>>,
    pub valve_time_constant_s: Option<Spanned<f64>>,
    pub force_gain_m_per_s_n: Option<Spanned<f64>>,
    pub leakage_rate_per_s: Option<Spanned<f64>>,
}

/// A controller's `actuators = {...}`: overrides of `[actuators]` for its runs.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawActuatorModel {
    pub capacity_n: Option<Spanned<NumOrList>>,
    pub saturate: Option<Spanned<bool>>,
    pub model: Option<Spanned<ActuatorKeyword>>,
    pub bandwidth_hz: Option<Spanned<f64>>,
    pub hydraulic: Option<Spanned<RawHydraulic>>,
}

/// A `clipped_optimal` controller's `mr_damper = {...}`: the damper of every actuated story,
/// Spencer et al. (1997) by default, forces scaled by `scale`.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMrDamper {
    pub scale: Option<Spanned<f64>>,
    pub v_max: Option<Spanned<f64>>,
    pub c0a: Option<Spanned<f64>>,
    pub c0b: Option<Spanned<f64>>,
    pub k0: Option<Spanned<f64>>,
    pub c1a: Option<Spanned<f64>>,
    pub c1b: Option<Spanned<f64>>,
    pub k1: Option<Spanned<f64>>,
    pub alpha_a: Option<Spanned<f64>>,
    pub alpha_b: Option<Spanned<f64>>,
    pub gamma: Option<Spanned<f64>>,
    pub beta: Option<Spanned<f64>>,
    pub a: Option<Spanned<f64>>,
    pub n: Option<Spanned<f64>>,
    pub eta: Option<Spanned<f64>>,
}

/// `[yielding]`: the evaluation building whose stories are Bouc-Wen hysteretic.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawYielding {
    pub yield_drift_m: Option<Spanned<NumOrList>>,
    pub yield_strength_n: Option<Spanned<NumOrList>>,
    pub post_yield_ratio: Option<Spanned<NumOrList>>,
    pub a: Option<Spanned<f64>>,
    pub beta: Option<Spanned<f64>>,
    pub gamma: Option<Spanned<f64>>,
    pub n: Option<Spanned<f64>>,
    pub free_vibration_s: Option<Spanned<f64>>,
    pub residual_window_s: Option<Spanned<f64>>,
    pub every_run: Option<Spanned<bool>>,
}

/// `[evaluation]`: the integrator of the nonlinear runs.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEvaluation {
    pub integrator: Option<Spanned<IntegratorKeyword>>,
    pub rtol: Option<Spanned<f64>>,
    pub atol: Option<Spanned<f64>>,
    pub max_steps: Option<Spanned<usize>>,
}

/// The devices of a controller's runs (plumb-sim's `Device`, one per actuator, in the order
/// of `Experiment::actuator_stories`), run through plumb-sim's `EvaluationLoop`.
#[derive(Debug, Clone, PartialEq)]
pub struct Devices {
    pub devices: Vec<plumb_sim::Device>,
    /// The stories of the devices (1-based), for their kinematics.
    pub stories: Vec<usize>,
    /// Newtons per control unit.
    pub unit_newtons: f64,
    /// MR dampers: how they were sized (summary.json `controllers[].mr_damper`).
    pub mr_sizing: Option<MrSizing>,
}

/// The test of Spencer, Dyke, Sain & Carlson (1997) that sizes an MR damper: an imposed
/// sinusoid of this frequency (Hz) and amplitude (m) at constant voltage, from rest, over
/// `MR_TEST_CYCLES` cycles of `MR_TEST_SAMPLES` samples (the last cycle past the start-up).
pub const MR_TEST_HZ: f64 = 2.5;
pub const MR_TEST_AMPLITUDE_M: f64 = 0.015;
pub const MR_TEST_CYCLES: usize = 3;
pub const MR_TEST_SAMPLES: usize = 400;

/// The default MR damper's peak force at `v_max` in the sizing test, as a fraction of the
/// actuator capacity `capacity_n` (the smallest, when there is one per actuator).
pub const MR_FRACTION_OF_CAPACITY: f64 = 0.75;
/// Without a capacity: as a fraction of the story's elastic shear k_j (d h_j) at the drift
/// ratio [`MR_REFERENCE_DRIFT_RATIO`] (the smallest over the damper stories).
pub const MR_FRACTION_OF_STORY_SHEAR: f64 = 0.1;
pub const MR_REFERENCE_DRIFT_RATIO: f64 = 0.01;

/// How the MR dampers of a `clipped_optimal` controller were sized.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MrSizing {
    /// The factor on every force coefficient of the damper.
    pub scale: f64,
    /// `given` (`mr_damper.scale`), `parameters` (force coefficients given: 1),
    /// `capacity` or `story_shear` (the default rule).
    pub rule: String,
    /// The damper's peak force at `v_max` in the sizing test (N), with the scale.
    #[serde(rename = "peak_force_at_v_max_N")]
    pub peak_force_at_v_max_n: f64,
    /// The reference force of the default rule (N): the capacity or the story shear; null
    /// for `given` and `parameters`.
    #[serde(rename = "reference_force_N")]
    pub reference_force_n: Option<f64>,
}

impl Devices {
    /// Whether every device is an ideal actuator that only clips its command (`capacity_n`
    /// with `saturate`, no actuator dynamics).
    pub fn saturation_only(&self) -> bool {
        self.devices.iter().all(|d| {
            matches!(
                d,
                plumb_sim::Device::Actuator {
                    model: plumb_sim::ActuatorModel::Ideal,
                    capacity: Some(_),
                }
            )
        })
    }
}

impl Devices {
    /// The model's name in outputs (`ideal`, `first_order`, `hydraulic`, `hydraulic_linear`,
    /// `mr_damper`), of the
    /// first device: the config gives every actuator of a controller the same model.
    pub fn name(&self) -> &'static str {
        self.devices
            .first()
            .map_or("ideal", plumb_sim::Device::name)
    }
}

/// The yielding evaluation building: one Bouc-Wen story per story of the building.
#[derive(Debug, Clone, PartialEq)]
pub struct Yielding {
    /// Story 1 first; the elastic stiffness is the building's.
    pub stories: Vec<BoucWenStory>,
    /// Rest appended to each yielding run (s), so that the residual drift is measured at rest.
    pub free_vibration_s: f64,
    /// The residual drift is the mean drift over the last `residual_window_s` seconds.
    pub residual_window_s: f64,
    /// Per excitation: whether its runs are on the yielding building.
    pub excitations: Vec<bool>,
}

/// `[evaluation]`, validated: plumb-sim's `EvaluationOptions` without the per-run fields.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationSettings {
    pub integrator: Integrator,
    pub rtol: f64,
    pub atol: f64,
    pub max_steps: usize,
}

impl Default for EvaluationSettings {
    fn default() -> Self {
        let d = plumb_sim::EvaluationOptions::default();
        Self {
            integrator: d.integrator,
            rtol: d.integration.rtol,
            atol: d.integration.atol,
            max_steps: d.integration.max_steps,
        }
    }
}

//! The experiment file as written: serde structures with unknown fields rejected, keyword
//! choices as serde enums (an unknown keyword is a parse error naming the allowed ones).
//!
//! Values that validation checks carry their position in the file (`toml::Spanned`), so an
//! error can name the line and column. Every field is documented in `configs/README.md`.

use serde::Deserialize;
use toml::Spanned;

use super::devices::{
    ActuatorKeyword, BuildingKeyword, RawActuatorModel, RawEvaluation, RawHydraulic, RawMrDamper,
    RawYielding,
};

/// A number or a list of numbers (one per story).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum NumOrList {
    Num(f64),
    List(Vec<f64>),
}

impl NumOrList {
    /// The values: a number repeated `n` times, or the list as given (its length is the
    /// caller's to check, against whatever `n` counts).
    pub fn expand(&self, n: usize) -> Vec<f64> {
        match self {
            NumOrList::Num(x) => vec![*x; n],
            NumOrList::List(l) => l.clone(),
        }
    }
}

/// alpha: a scalar, one value per story, or a full matrix (rows of numbers).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum AlphaRaw {
    Scalar(f64),
    PerStory(Vec<f64>),
    Matrix(Vec<Vec<f64>>),
}

/// `structure.damping.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingKind {
    None,
    Matrix,
    Rayleigh,
    Modal,
}

/// `sensors.kind` (displacement and velocity relative to the ground).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorKeyword {
    AbsoluteAcceleration,
    Displacement,
    Velocity,
    Drift,
}

impl SensorKeyword {
    /// plumb-structure's sensor kind of this keyword.
    pub fn kind(self) -> plumb_structure::SensorKind {
        use plumb_structure::SensorKind as S;
        match self {
            Self::AbsoluteAcceleration => S::AbsoluteAcceleration,
            Self::Displacement => S::RelativeDisplacement,
            Self::Velocity => S::RelativeVelocity,
            Self::Drift => S::Drift,
        }
    }
}

/// `controllers[].kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKeyword {
    None,
    Lqr,
    Lqg,
    Hinf,
    /// Semi-active MR dampers commanded by the clipped-optimal law from `primary`'s force.
    ClippedOptimal,
    Mu,
}

/// `excitations[].kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExcitationKind {
    Record,
    Stochastic,
    Harmonic,
}

/// `excitations[].model` (stochastic ground motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StochasticModel {
    KanaiTajimi,
    CloughPenzien,
}

/// `excitations[].envelope` (stochastic ground motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvelopeKind {
    None,
    Jennings,
    SaragoniHart,
}

/// `monte_carlo.distribution`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    Uniform,
    Normal,
}

impl Distribution {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Normal => "normal",
        }
    }
}

/// `figures[].kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FigureKeyword {
    TimeHistory,
    StoryPeaks,
    Histogram,
    Pareto,
    Ida,
    Fragility,
    /// Story force against drift of runs (hysteresis loops).
    Hysteresis,
    /// A controller's MR damper at the published test conditions of Spencer et al. (1997).
    MrDamper,
    FrequencyResponse,
    Criteria,
}

/// `figures[].loop` of a `frequency_response` figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopKeyword {
    /// From the ground acceleration to `quantity`.
    Ground,
    /// The design plant's closed loop w -> z.
    Design,
}

/// A response quantity of a run (`figures[].quantity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    Displacement,
    Drift,
    Acceleration,
    Force,
    CoupledError,
}

impl Quantity {
    /// Every quantity, in the order of the history files' columns.
    pub const ALL: [Quantity; 5] = [
        Self::Displacement,
        Self::Drift,
        Self::Acceleration,
        Self::Force,
        Self::CoupledError,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Self::Displacement => "displacement",
            Self::Drift => "drift",
            Self::Acceleration => "absolute acceleration",
            Self::Force => "control force",
            Self::CoupledError => "coupled error",
        }
    }

    /// Quantities defined per story (drift, force, coupled error) rather than per floor.
    pub fn per_story(self) -> bool {
        matches!(self, Self::Drift | Self::Force | Self::CoupledError)
    }

    /// `floor` or `story`.
    pub fn place(self) -> &'static str {
        if self.per_story() {
            "story"
        } else {
            "floor"
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    pub name: Spanned<String>,
    #[serde(default)]
    pub description: String,
    pub structure: RawStructure,
    #[serde(default)]
    pub actuators: RawActuators,
    pub sensors: RawSensors,
    #[serde(default)]
    pub regulated: RawRegulated,
    #[serde(default)]
    pub unmodelled: RawUnmodelled,
    pub controllers: Vec<RawController>,
    pub excitations: Vec<RawExcitation>,
    #[serde(default)]
    pub drift_check: RawDriftCheck,
    pub monte_carlo: Option<RawMonteCarlo>,
    pub tradeoff: Option<RawTradeoff>,
    pub ida: Option<RawIda>,
    pub fragility: Option<RawFragility>,
    pub controller_fragility: Option<RawControllerFragility>,
    pub yielding: Option<RawYielding>,
    #[serde(default)]
    pub evaluation: RawEvaluation,
    #[serde(default)]
    pub figures: Vec<RawFigure>,
    #[serde(default)]
    pub output: RawOutput,
    #[serde(default)]
    pub criteria: RawCriteria,
    /// `[limits]`: plumb's bounds on counts and sizes, raised (up to their ceilings).
    #[serde(default)]
    pub limits: RawLimits,
}

/// `[limits]`: each field raises (or lowers) one of plumb's bounds
/// ([`crate::config::Limits`]), at most to its ceiling.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLimits {
    pub stories: Option<Spanned<usize>>,
    pub samples: Option<Spanned<usize>>,
    pub motions: Option<Spanned<usize>>,
    pub delay_samples: Option<Spanned<usize>>,
    pub steps: Option<Spanned<usize>>,
    /// The peak memory allowed, GB (default: the memory available).
    pub memory_gb: Option<Spanned<f64>>,
    /// The single-core compute allowed, hours (default 48).
    pub hours: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStructure {
    pub stories: Option<Spanned<usize>>,
    pub masses_kg: Spanned<NumOrList>,
    pub stiffnesses_n_per_m: Spanned<NumOrList>,
    pub heights_m: Spanned<NumOrList>,
    pub damping: RawDamping,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDamping {
    pub kind: Spanned<DampingKind>,
    pub matrix_n_s_per_m: Option<Spanned<Vec<Vec<f64>>>>,
    pub ratios: Option<Spanned<Vec<f64>>>,
    pub modes: Option<Spanned<Vec<usize>>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawActuators {
    pub stories: Option<Spanned<Vec<usize>>>,
    pub unit_n: Option<Spanned<f64>>,
    pub capacity_n: Option<Spanned<NumOrList>>,
    pub saturate: Option<Spanned<bool>>,
    pub model: Option<Spanned<ActuatorKeyword>>,
    pub bandwidth_hz: Option<Spanned<f64>>,
    pub hydraulic: Option<Spanned<RawHydraulic>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensors {
    pub kind: Spanned<SensorKeyword>,
    pub floors: Spanned<Vec<usize>>,
    pub noise_gain: Option<Spanned<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRegulated {
    pub displacement_weight: Option<Spanned<f64>>,
    pub drift_weight: Option<Spanned<f64>>,
    pub alpha: Option<Spanned<AlphaRaw>>,
    pub effort_weight: Option<Spanned<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawUnmodelled {
    pub bf: Option<Spanned<Vec<f64>>>,
    pub amplitude: Option<Spanned<f64>>,
    pub omega_rad_s: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawController {
    pub name: Spanned<String>,
    pub kind: Spanned<ControllerKeyword>,
    pub sync: Option<Spanned<bool>>,
    pub robust: Option<Spanned<bool>>,
    pub gamma: Option<Spanned<f64>>,
    pub gamma_tol: Option<Spanned<f64>>,
    pub gamma_max: Option<Spanned<f64>>,
    pub backoff: Option<Spanned<f64>>,
    // issue 13: conditioning switches (hinf), reduction, digital implementation
    pub conditioning: Option<Spanned<bool>>,
    pub level_cap: Option<Spanned<f64>>,
    pub max_controller_pole_rad_s: Option<Spanned<f64>>,
    pub output_margin: Option<Spanned<f64>>,
    pub stable_controller: Option<Spanned<bool>>,
    pub remove_fast_modes: Option<Spanned<bool>>,
    pub order: Option<Spanned<usize>>,
    pub reduction: Option<Spanned<ReductionKeyword>>,
    pub sample_time_s: Option<Spanned<f64>>,
    pub delay_samples: Option<Spanned<usize>>,
    pub discretisation: Option<Spanned<DiscretisationKeyword>>,
    pub primary: Option<Spanned<String>>,
    pub actuators: Option<Spanned<RawActuatorModel>>,
    pub mr_damper: Option<Spanned<RawMrDamper>>,
    // mu (D-K iteration against the building's stiffness and mass uncertainty)
    pub stiffness_radius: Option<Spanned<NumOrList>>,
    pub mass_radius: Option<Spanned<NumOrList>>,
    pub dk_max_iter: Option<Spanned<usize>>,
    pub dk_filter_order: Option<Spanned<usize>>,
    pub box_samples: Option<Spanned<usize>>,
    /// Robust stability on `[controller_fragility]`'s box as a design criterion.
    pub robustness: Option<Spanned<RobustnessKeyword>>,
}

/// `controllers[].robustness`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobustnessKeyword {
    /// The design is made robustly stable on the box (the default).
    On,
    /// The design as configured, checked and reported only.
    Off,
}

/// `controllers[].reduction`: plumb-lti's balanced reduction methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReductionKeyword {
    /// Singular-perturbation approximation (exact DC gain).
    MatchDc,
    /// Balanced truncation (exact at infinite frequency).
    Truncate,
}

/// `controllers[].discretisation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscretisationKeyword {
    Tustin,
    Zoh,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawExcitation {
    pub name: Spanned<String>,
    pub kind: Spanned<ExcitationKind>,
    // record
    pub file: Option<Spanned<String>>,
    pub scale: Option<Spanned<f64>>,
    pub pga_mps2: Option<Spanned<f64>>,
    pub pga_g: Option<Spanned<f64>>,
    pub window_s: Option<Spanned<Vec<f64>>>,
    pub pad: Option<Spanned<bool>>,
    pub dt_s: Option<Spanned<f64>>,
    // stochastic
    pub model: Option<Spanned<StochasticModel>>,
    pub duration_s: Option<Spanned<f64>>,
    pub seed: Option<Spanned<u64>>,
    pub omega_g_rad_s: Option<Spanned<f64>>,
    pub zeta_g: Option<Spanned<f64>>,
    pub omega_f_rad_s: Option<Spanned<f64>>,
    pub zeta_f: Option<Spanned<f64>>,
    pub envelope: Option<Spanned<EnvelopeKind>>,
    // harmonic
    pub amplitude_mps2: Option<Spanned<f64>>,
    pub omega_rad_s: Option<Spanned<f64>>,
    // common
    pub unmodelled: Option<bool>,
    pub sensor_noise_rms: Option<Spanned<f64>>,
    pub noise_seed: Option<Spanned<u64>>,
    pub controllers: Option<Spanned<Vec<String>>>,
    pub building: Option<Spanned<BuildingKeyword>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDriftCheck {
    pub cd: Option<Spanned<f64>>,
    pub r: Option<Spanned<f64>>,
    pub ie: Option<Spanned<f64>>,
    pub procedure: Option<Spanned<DriftProcedureKeyword>>,
    pub limit_ratio: Option<Spanned<f64>>,
}

/// `[drift_check].procedure`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriftProcedureKeyword {
    /// By the run's building: linear (R and Cd) on the linear building, nonlinear on the
    /// yielding one.
    Auto,
    LinearResponseHistory,
    NonlinearResponseHistory,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMonteCarlo {
    pub samples: Spanned<usize>,
    pub seed: Option<u64>,
    pub mass: Option<Spanned<f64>>,
    pub stiffness: Option<Spanned<f64>>,
    pub damping: Option<Spanned<f64>>,
    pub distribution: Option<Spanned<Distribution>>,
    pub per_story: Option<bool>,
    pub excitation: Spanned<String>,
    pub controllers: Option<Spanned<Vec<String>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTradeoff {
    pub excitation: Spanned<String>,
    pub controllers: Spanned<Vec<String>>,
    #[serde(default)]
    pub effort_weights: Vec<Spanned<f64>>,
    #[serde(default)]
    pub alphas: Vec<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRunRef {
    pub controller: Spanned<String>,
    pub excitation: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFigure {
    pub file: Spanned<String>,
    pub kind: Spanned<FigureKeyword>,
    pub title: Option<String>,
    pub quantity: Option<Spanned<Quantity>>,
    pub floor: Option<Spanned<usize>>,
    pub runs: Option<Spanned<Vec<RawRunRef>>>,
    pub controllers: Option<Spanned<Vec<String>>>,
    pub limit_drift_ratio: Option<Spanned<f64>>,
    pub controller: Option<Spanned<String>>,
    pub against: Option<Spanned<LoopAxis>>,
    #[serde(rename = "loop")]
    pub loop_: Option<Spanned<LoopKeyword>>,
}

/// `figures[].against` of an `mr_damper` figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopAxis {
    Displacement,
    Velocity,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub csv: Option<bool>,
}

/// `ida.intensity_measure`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntensityKeyword {
    /// Peak ground acceleration.
    Pga,
    /// 5 %-damped pseudo-spectral acceleration at the building's first period.
    SaT1,
}

/// `ida.suite.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SuiteKind {
    Records,
    Folder,
    Stochastic,
}

/// `fragility.buildings`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FragilityBuildings {
    Nominal,
    MonteCarlo,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawIda {
    pub intensity_measure: Spanned<IntensityKeyword>,
    pub intensities_g: Spanned<Vec<f64>>,
    pub controllers: Option<Spanned<Vec<String>>>,
    /// `linear` (default) or `yielding`: the building of every analysis.
    pub building: Option<Spanned<BuildingKeyword>>,
    /// Collapse: a peak drift ratio above this (default 0.1 on the yielding building, none on
    /// the linear one).
    pub collapse_drift_ratio: Option<Spanned<f64>>,
    pub suite: Spanned<RawSuite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSuite {
    pub kind: Spanned<SuiteKind>,
    // records
    pub files: Option<Spanned<Vec<String>>>,
    // folder
    pub folder: Option<Spanned<String>>,
    // records and folder: resampling; stochastic: the step
    pub dt_s: Option<Spanned<f64>>,
    // stochastic
    pub count: Option<Spanned<usize>>,
    pub model: Option<Spanned<StochasticModel>>,
    pub duration_s: Option<Spanned<f64>>,
    pub seed: Option<Spanned<u64>>,
    pub omega_g_rad_s: Option<Spanned<f64>>,
    pub zeta_g: Option<Spanned<f64>>,
    pub omega_f_rad_s: Option<Spanned<f64>>,
    pub zeta_f: Option<Spanned<f64>>,
    pub envelope: Option<Spanned<EnvelopeKind>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFragility {
    pub limit_drift_ratios: Option<Spanned<Vec<f64>>>,
    pub buildings: Option<Spanned<FragilityBuildings>>,
}

/// `[controller_fragility]`: closed-loop stability of every controller on perturbed buildings.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawControllerFragility {
    pub buildings: Option<Spanned<usize>>,
    pub seed: Option<Spanned<u64>>,
    pub stiffness: Option<Spanned<f64>>,
    pub mass: Option<Spanned<f64>>,
    pub distribution: Option<Spanned<Distribution>>,
    pub random_points: Option<Spanned<usize>>,
    pub max_vertices: Option<Spanned<usize>>,
    pub bisection_steps: Option<Spanned<usize>>,
    pub excitation: Option<Spanned<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCriteria {
    pub max_force_over_weight: Option<Spanned<f64>>,
}

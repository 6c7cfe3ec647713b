//! The experiment file as written: serde structures with unknown fields rejected.
//!
//! Values that validation checks carry their position in the file (`toml::Spanned`), so an
//! error can name the line and column. Every field is documented in `configs/README.md`.

use serde::Deserialize;
use toml::Spanned;

/// A number or a list of numbers (one per story).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum NumOrList {
    Num(f64),
    List(Vec<f64>),
}

/// alpha: a scalar, one value per story, or a full matrix (rows of numbers).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum AlphaRaw {
    Scalar(f64),
    PerStory(Vec<f64>),
    Matrix(Vec<Vec<f64>>),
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
    #[serde(default)]
    pub figures: Vec<RawFigure>,
    #[serde(default)]
    pub output: RawOutput,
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
    pub kind: Spanned<String>,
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
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensors {
    pub kind: Spanned<String>,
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
    pub kind: Spanned<String>,
    pub sync: Option<bool>,
    pub robust: Option<bool>,
    pub gamma: Option<Spanned<f64>>,
    pub gamma_tol: Option<Spanned<f64>>,
    pub gamma_max: Option<Spanned<f64>>,
    pub backoff: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawExcitation {
    pub name: Spanned<String>,
    pub kind: Spanned<String>,
    // record
    pub file: Option<Spanned<String>>,
    pub scale: Option<Spanned<f64>>,
    pub pga_mps2: Option<Spanned<f64>>,
    pub pga_g: Option<Spanned<f64>>,
    pub window_s: Option<Spanned<Vec<f64>>>,
    pub dt_s: Option<Spanned<f64>>,
    // stochastic
    pub model: Option<Spanned<String>>,
    pub duration_s: Option<Spanned<f64>>,
    pub seed: Option<u64>,
    pub omega_g_rad_s: Option<Spanned<f64>>,
    pub zeta_g: Option<Spanned<f64>>,
    pub omega_f_rad_s: Option<Spanned<f64>>,
    pub zeta_f: Option<Spanned<f64>>,
    pub envelope: Option<Spanned<String>>,
    // harmonic
    pub amplitude_mps2: Option<Spanned<f64>>,
    pub omega_rad_s: Option<Spanned<f64>>,
    // common
    pub unmodelled: Option<bool>,
    pub sensor_noise_rms: Option<Spanned<f64>>,
    pub noise_seed: Option<u64>,
    pub controllers: Option<Spanned<Vec<String>>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDriftCheck {
    pub cd: Option<Spanned<f64>>,
    pub limit_ratio: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMonteCarlo {
    pub samples: Spanned<usize>,
    pub seed: Option<u64>,
    pub mass: Option<Spanned<f64>>,
    pub stiffness: Option<Spanned<f64>>,
    pub damping: Option<Spanned<f64>>,
    pub distribution: Option<Spanned<String>>,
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
    pub kind: Spanned<String>,
    pub title: Option<String>,
    pub quantity: Option<Spanned<String>>,
    pub floor: Option<Spanned<usize>>,
    #[serde(default)]
    pub runs: Vec<RawRunRef>,
    pub controllers: Option<Spanned<Vec<String>>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub csv: Option<bool>,
}

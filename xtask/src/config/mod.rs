//! Experiment files: parsing (serde, unknown fields rejected) and validation of every value
//! before any work is done. The validated [`Experiment`] is what the runner consumes.

mod error;
mod raw;
pub(crate) mod validate;

pub use error::{ConfigError, ConfigErrorKind, Locator};
pub use raw::RawConfig;
pub use validate::coupling as coupling_matrix;

use std::path::{Path, PathBuf};

/// Damping of the structure.
#[derive(Debug, Clone, PartialEq)]
pub enum DampingSpec {
    None,
    /// A printed damping matrix, N s/m, row-major.
    Matrix(Vec<Vec<f64>>),
    /// Rayleigh damping `a0 M + a1 K` with `ratio_i` in mode `mode_i` and `ratio_j` in `mode_j`
    /// (modes 1-based).
    Rayleigh {
        ratio_i: f64,
        mode_i: usize,
        ratio_j: f64,
        mode_j: usize,
    },
    /// Modal damping: one ratio per mode, or one for all.
    Modal(Vec<f64>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct StructureSpec {
    pub masses_kg: Vec<f64>,
    pub stiffnesses_n_per_m: Vec<f64>,
    pub heights_m: Vec<f64>,
    pub damping: DampingSpec,
}

impl StructureSpec {
    pub fn nfloors(&self) -> usize {
        self.masses_kg.len()
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorSpec {
    /// Stories carrying an actuator (1-based): story j acts between floors j-1 and j.
    pub stories: Vec<usize>,
    /// Newtons per control unit (1e6: controls in MN).
    pub unit_n: f64,
    /// Force capacity per actuator, N (reported against, not enforced).
    pub capacity_n: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorKindSpec {
    AbsoluteAcceleration,
    RelativeDisplacement,
    RelativeVelocity,
    Drift,
}

impl SensorKindSpec {
    pub fn unit(self) -> &'static str {
        match self {
            Self::AbsoluteAcceleration => "m/s^2",
            Self::RelativeDisplacement | Self::Drift => "m",
            Self::RelativeVelocity => "m/s",
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            Self::AbsoluteAcceleration => "absolute acceleration",
            Self::RelativeDisplacement => "displacement",
            Self::RelativeVelocity => "velocity",
            Self::Drift => "drift",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    pub kind: SensorKindSpec,
    /// Floors (or stories, for drift sensors), 1-based.
    pub floors: Vec<usize>,
    pub noise_gain: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum AlphaSpec {
    Scalar(f64),
    PerStory(Vec<f64>),
    Matrix(Vec<Vec<f64>>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct RegulatedSpec {
    /// Weight (1/m) on the (coupled) displacement error.
    pub displacement_weight: f64,
    /// Weight (1/m) on the story drifts, 0 = none.
    pub drift_weight: f64,
    /// alpha of the coupled error `(I + alpha T) q` for synchronised designs.
    pub alpha: AlphaSpec,
    /// Weight (1/control unit) on the controls.
    pub effort_weight: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct UnmodelledSpec {
    /// Bf: 2n entries, how f enters the state derivative.
    pub bf: Vec<f64>,
    /// f(t) = amplitude sin(omega t).
    pub amplitude: f64,
    pub omega_rad_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    None,
    Lqr,
    Lqg,
    Hinf,
}

impl ControllerKind {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Lqr => "lqr",
            Self::Lqg => "lqg",
            Self::Hinf => "hinf",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    pub name: String,
    pub kind: ControllerKind,
    /// Regulate the coupled error (I + alpha T) q instead of q.
    pub sync: bool,
    /// Add the unmodelled input f to the design plant.
    pub robust: bool,
    /// Fixed H-infinity level (no iteration).
    pub gamma: Option<f64>,
    pub gamma_tol: f64,
    pub gamma_max: Option<f64>,
    /// Back-off factor >= 1: the controller is built at backoff * gamma_opt.
    pub backoff: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum RecordScaling {
    Factor(f64),
    PgaMps2(f64),
}

#[derive(Debug, Clone, PartialEq)]
pub enum StochasticModel {
    KanaiTajimi,
    CloughPenzien,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Envelope {
    None,
    Jennings,
    SaragoniHart,
}

#[derive(Debug, Clone, PartialEq)]
pub enum GroundMotion {
    Record {
        path: PathBuf,
        scaling: RecordScaling,
        window_s: Option<(f64, f64)>,
        dt_s: Option<f64>,
    },
    Stochastic {
        model: StochasticModel,
        pga_mps2: f64,
        duration_s: f64,
        dt_s: f64,
        seed: u64,
        omega_g: f64,
        zeta_g: f64,
        omega_f: f64,
        zeta_f: f64,
        envelope: Envelope,
    },
    Harmonic {
        amplitude_mps2: f64,
        omega_rad_s: f64,
        duration_s: f64,
        dt_s: f64,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct ExcitationSpec {
    pub name: String,
    pub motion: GroundMotion,
    /// Whether f(t) acts during the simulation.
    pub unmodelled: bool,
    pub sensor_noise_rms: f64,
    pub noise_seed: u64,
    /// Controllers run under this excitation (all when absent in the file).
    pub controllers: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct DriftCheckSpec {
    pub cd: f64,
    pub limit_ratio: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    Uniform,
    Normal,
}

#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloSpec {
    pub samples: usize,
    pub seed: u64,
    /// Relative spread: uniform on [1 - s, 1 + s], or normal with standard deviation s/2
    /// truncated below at 1 - s.
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub distribution: Distribution,
    pub per_story: bool,
    pub excitation: String,
    pub controllers: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffSpec {
    pub excitation: String,
    pub controllers: Vec<String>,
    pub effort_weights: Vec<f64>,
    pub alphas: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Displacement,
    Drift,
    Acceleration,
    Force,
    CoupledError,
}

impl Quantity {
    pub fn label(self) -> &'static str {
        match self {
            Self::Displacement => "displacement",
            Self::Drift => "drift",
            Self::Acceleration => "absolute acceleration",
            Self::Force => "control force",
            Self::CoupledError => "coupled error",
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Self::Displacement | Self::Drift | Self::CoupledError => "m",
            Self::Acceleration => "m/s^2",
            Self::Force => "N",
        }
    }
    /// Quantities defined per story (drift, force, coupled error) rather than per floor.
    pub fn per_story(self) -> bool {
        matches!(self, Self::Drift | Self::Force | Self::CoupledError)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct RunRef {
    pub controller: String,
    pub excitation: String,
}

#[derive(Debug, Clone, PartialEq)]
pub enum FigureKind {
    TimeHistory { quantity: Quantity, floor: usize },
    StoryPeaks { quantity: Quantity },
    Histogram,
    Pareto,
}

#[derive(Debug, Clone, PartialEq)]
pub struct FigureSpec {
    /// File stem, no extension (`.svg` is added).
    pub file: String,
    pub title: String,
    pub kind: FigureKind,
    pub runs: Vec<RunRef>,
    pub controllers: Vec<String>,
}

/// A validated experiment: everything checked, paths resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub name: String,
    pub description: String,
    pub source: PathBuf,
    pub structure: StructureSpec,
    pub actuators: ActuatorSpec,
    pub sensors: SensorSpec,
    pub regulated: RegulatedSpec,
    pub unmodelled: UnmodelledSpec,
    pub controllers: Vec<ControllerSpec>,
    pub excitations: Vec<ExcitationSpec>,
    pub drift_check: DriftCheckSpec,
    pub monte_carlo: Option<MonteCarloSpec>,
    pub tradeoff: Option<TradeoffSpec>,
    pub figures: Vec<FigureSpec>,
    pub write_csv: bool,
}

impl Experiment {
    pub fn controller(&self, name: &str) -> Option<&ControllerSpec> {
        self.controllers.iter().find(|c| c.name == name)
    }
    pub fn excitation(&self, name: &str) -> Option<&ExcitationSpec> {
        self.excitations.iter().find(|e| e.name == name)
    }
}

/// Reads, parses and validates an experiment file.
pub fn load(path: &Path) -> Result<Experiment, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.to_owned(),
        line: 0,
        column: 0,
        field: String::new(),
        kind: ConfigErrorKind::Io,
        message: format!("cannot read the experiment file: {e}"),
        hint: None,
    })?;
    parse(path, &text)
}

/// Parses and validates experiment text; `path` names it in errors and anchors relative
/// record paths.
pub fn parse(path: &Path, text: &str) -> Result<Experiment, ConfigError> {
    let loc = Locator {
        file: path.to_owned(),
        text: text.to_owned(),
    };
    let raw: RawConfig = toml::from_str(text).map_err(|e| loc.from_toml(&e))?;
    validate::validate(&loc, raw)
}

/// Where a relative record path is looked up: the config file's folder, its parent (the
/// repository root for `configs/x.toml`), then the current directory. The first that exists
/// wins.
pub fn resolve_path(config: &Path, file: &str) -> Option<PathBuf> {
    let p = Path::new(file);
    if p.is_absolute() {
        return p.exists().then(|| p.to_owned());
    }
    let dir = config.parent().unwrap_or(Path::new("."));
    let mut candidates: Vec<PathBuf> = vec![dir.join(p)];
    if let Some(parent) = dir.parent() {
        candidates.push(parent.join(p));
    }
    candidates.push(p.to_owned());
    candidates.into_iter().find(|c| c.exists())
}

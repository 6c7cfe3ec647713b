//! The validated experiment: plumb's own types (building, damping, actuators, sensors, alpha,
//! H-infinity options, records, samplers), references resolved to indices, defaults filled.
//! Everything the runner needs, nothing it must check again.

use std::path::PathBuf;

use faer::Mat;
use plumb_excitation::stochastic::{CloughPenzien, Envelope, KanaiTajimi, TimeGrid};
use plumb_excitation::uncertainty::{ParameterSampler, UnmodelledInput};
use plumb_excitation::Record;
use plumb_sim::ForceLaw;
use plumb_structure::metrics::DriftCheckOptions;
use plumb_structure::{Actuators, Damping, ModalData, Sensor, ShearBuilding};
use plumb_sync::Alpha;
use plumb_synthesis::HinfOptions;

use super::devices::{Devices, EvaluationSettings, Yielding};
use super::error::{Origin, Warning};
use super::raw::{Distribution, EnvelopeKind, LoopAxis, Quantity};

/// The building: plumb-structure's nominal model (M, C, K, heights) and its modes, with the
/// numbers it was built from (the Monte Carlo perturbs them and rebuilds).
#[derive(Debug, Clone)]
pub struct Structure {
    pub building: ShearBuilding,
    pub modal: ModalData,
    /// The damping as configured (the nominal C of `building` is built from it; perturbed
    /// buildings keep that C, see `ShearBuilding::scaled`).
    pub damping: Damping,
    pub masses_kg: Vec<f64>,
    pub stiffnesses_n_per_m: Vec<f64>,
    pub heights_m: Vec<f64>,
}

impl Structure {
    pub fn nfloors(&self) -> usize {
        self.masses_kg.len()
    }
}

/// The regulated outputs' weights and alpha (seed eq. 3-4).
#[derive(Debug, Clone)]
pub struct Regulated {
    /// Weight (1/m) on the (coupled) displacement error.
    pub displacement_weight: f64,
    /// Weight (1/m) on the story drifts, 0 = none.
    pub drift_weight: f64,
    /// alpha of the coupled error `(I + alpha T) q` of synchronised designs.
    pub alpha: Alpha,
    /// Weight (1/control unit) on the controls.
    pub effort_weight: f64,
    /// `effort_weight` was given in the config (a user's weight is kept for the forces;
    /// without it and with an actuator capacity the weight is chosen for the capacity).
    pub effort_weight_given: bool,
}

/// The robust designs' unmodelled input: how it enters (Bf) and what acts in simulations.
#[derive(Debug, Clone)]
pub struct Unmodelled {
    /// Bf, 2n x 1: how f enters x' (x = [q; q']).
    pub bf: Mat<f64>,
    /// f(t) in runs where it acts.
    pub input: UnmodelledInput,
}

/// How a controller is designed.
#[derive(Debug, Clone, PartialEq)]
pub enum Design {
    /// The uncontrolled building (u = 0).
    None,
    /// State feedback minimising the integral of z'z.
    Lqr,
    /// The H2-optimal output feedback of the same plant (w as unit white noise).
    Lqg,
    /// The H-infinity central controller (gamma iteration, or a fixed level).
    Hinf(HinfOptions),
    /// The design of controller `primary` (an index), whose desired force commands MR dampers
    /// through the clipped-optimal law.
    ClippedOptimal { primary: usize },
    /// mu-synthesis by D-K iteration against the building's stiffness and mass uncertainty.
    Mu(Box<MuDesign>),
}

/// A `mu` controller: the uncertainty box and plumb-robust's D-K options.
#[derive(Debug, Clone, PartialEq)]
pub struct MuDesign {
    /// Relative radii per story (stiffness) and floor (mass), each in [0, 1).
    pub uncertainty: plumb_structure::ParametricUncertainty,
    /// The D-K iteration (K-steps: hinfsyn with `backoff` and `gamma_tol`).
    pub musyn: plumb_robust::MusynOptions,
    /// Buildings sampled in the box for the stability check.
    pub box_samples: usize,
}

impl Design {
    /// The config keyword of this design.
    pub fn keyword(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Lqr => "lqr",
            Self::Lqg => "lqg",
            Self::Hinf(_) => "hinf",
            Self::ClippedOptimal { .. } => "clipped_optimal",
            Self::Mu(_) => "mu",
        }
    }
}

/// What stands between a controller's command and the force on the building.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Device {
    /// The force is the command (linear runs, simulated exactly).
    #[default]
    Linear,
    /// A nonlinear device law (plumb-sim's `ForceLaw`: saturation, clipped-optimal), the runs
    /// integrated by Dormand-Prince.
    Law(ForceLaw),
    /// Real devices (capacity, actuator dynamics, MR dampers), the runs integrated by
    /// plumb-sim's `EvaluationLoop` with error control.
    Evaluation(Devices),
}

/// One `[[controllers]]` table.
#[derive(Debug, Clone)]
pub struct Controller {
    pub name: String,
    pub design: Design,
    /// The device its runs go through (`[actuators]`, its `actuators`, its `mr_damper`).
    pub device: Device,
    /// Regulate the coupled error (I + alpha T) q instead of q.
    pub sync: bool,
    /// Add the unmodelled input f to the design plant.
    pub robust: bool,
    /// `order = k`: the designed controller reduced to k states (issue 13).
    pub reduction: Option<Reduction>,
    /// `sample_time_s`: the controller runs digitally, the runs simulate the sampled loop.
    pub digital: Option<Digital>,
    /// `robustness`: robust stability on `[controller_fragility]`'s box as a design
    /// criterion (`lqg`, `hinf` and `mu`), or the design as configured.
    pub robustness: Robustness,
    pub origin: Origin,
}

/// `controllers[].robustness`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Robustness {
    /// Made robustly stable on the box: the design step's levers (level, effort weight, the
    /// mu design's box) until the robust stability test and the sampled buildings agree.
    #[default]
    On,
    /// The design as configured; its robustness is checked and reported (at the top of the
    /// terminal output and of report.md when it fails).
    Off,
}

impl Robustness {
    pub fn keyword(self) -> &'static str {
        match self {
            Self::On => "on",
            Self::Off => "off",
        }
    }
}

/// `order` and `reduction` of a controller: plumb-lti's balanced reduction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reduction {
    pub order: usize,
    pub method: plumb_lti::BalredMethod,
}

/// `sample_time_s`, `delay_samples` and `discretisation` of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Digital {
    pub sample_time_s: f64,
    pub delay_samples: usize,
    pub method: plumb_lti::Discretisation,
}

/// `[controller_fragility]`: every controller's closed loop on seeded perturbed buildings
/// (story stiffness and floor mass factors), the smallest destabilising perturbation found,
/// and the spread of peak drift under one excitation.
#[derive(Debug, Clone)]
pub struct ControllerFragility {
    pub buildings: usize,
    pub seed: u64,
    /// Relative half-widths of the box (0.10 = +-10 %).
    pub stiffness: f64,
    pub mass: f64,
    pub distribution: Distribution,
    /// plumb-excitation's seeded sampler of the buildings (per story, damping kept).
    pub sampler: ParameterSampler,
    /// Random points of the box tried by the search for a destabilising perturbation.
    pub random_points: usize,
    /// At most this many box vertices (all of them when there are fewer, else seeded ones).
    pub max_vertices: usize,
    /// Bisection steps on the box size.
    pub bisection_steps: usize,
    /// The excitation of the peak-drift spread.
    pub excitation: usize,
}

/// The filter of a stochastic ground motion (plumb-excitation's, unit intensity; the motion is
/// scaled to its PGA afterwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter {
    KanaiTajimi(KanaiTajimi),
    CloughPenzien(CloughPenzien),
}

/// The ground acceleration of an excitation.
#[derive(Debug, Clone)]
pub enum Motion {
    /// A record, read, resampled, windowed (padded) and scaled as asked: the samples simulated.
    Record { record: Record, description: String },
    /// Filtered white noise, modulated, then scaled to `pga_mps2`.
    Stochastic {
        filter: Filter,
        envelope: Envelope,
        envelope_kind: EnvelopeKind,
        grid: TimeGrid,
        pga_mps2: f64,
        duration_s: f64,
        dt_s: f64,
        seed: u64,
    },
    /// a_g = amplitude sin(omega t).
    Harmonic {
        amplitude_mps2: f64,
        omega_rad_s: f64,
        duration_s: f64,
        dt_s: f64,
    },
}

/// One `[[excitations]]` table.
#[derive(Debug, Clone)]
pub struct Excitation {
    pub name: String,
    pub motion: Motion,
    /// Whether f(t) acts during the runs.
    pub unmodelled: bool,
    /// RMS of the (unit) sensor noise inputs during the runs, 0 = none, and its seed.
    pub sensor_noise_rms: f64,
    pub noise_seed: u64,
    /// Indices of the controllers run under this excitation, in the file's order.
    pub controllers: Vec<usize>,
    pub origin: Origin,
}

/// One run: a controller under an excitation (indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RunKey {
    pub controller: usize,
    pub excitation: usize,
}

/// `[monte_carlo]`: controllers designed on the nominal model, run on perturbed buildings.
#[derive(Debug, Clone)]
pub struct MonteCarlo {
    pub samples: usize,
    /// plumb-excitation's seeded sampler: sample i depends only on (seed, i).
    pub sampler: ParameterSampler,
    /// The relative spreads and the distribution, as configured (for the summary).
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub distribution: Distribution,
    pub per_story: bool,
    pub excitation: usize,
    pub controllers: Vec<usize>,
}

/// `[tradeoff]`: H-infinity controllers re-designed over a sweep of weights and alphas.
#[derive(Debug, Clone)]
pub struct Tradeoff {
    pub excitation: usize,
    pub controllers: Vec<usize>,
    pub effort_weights: Vec<f64>,
    /// Swept for the synchronised controllers only.
    pub alphas: Vec<f64>,
    pub origin: Origin,
}

/// What a figure draws.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureKind {
    /// One quantity of one floor (story) over time; runs are indices into
    /// [`Experiment::runs`], in legend order.
    TimeHistory {
        quantity: Quantity,
        floor: usize,
        runs: Vec<usize>,
    },
    /// The peak of a quantity per floor (story), one bar per run.
    StoryPeaks {
        quantity: Quantity,
        runs: Vec<usize>,
    },
    /// Monte Carlo peak drifts; `controllers` empty = all of the Monte Carlo's.
    Histogram { controllers: Vec<usize> },
    /// The trade-off sweep's peak drift against peak force.
    Pareto,
    /// IDA curves (intensity against peak drift ratio) of these IDA controllers (indices into
    /// [`Experiment::controllers`]; empty = all of the IDA's).
    Ida { controllers: Vec<usize> },
    /// Fragility curves at one drift-ratio limit, with the empirical exceedance fractions.
    Fragility {
        controllers: Vec<usize>,
        limit_drift_ratio: f64,
    },
    /// Story force against story drift of runs (indices into [`Experiment::runs`]): the
    /// yielding story's restoring force (`restoring`), or the device force.
    Hysteresis {
        story: usize,
        runs: Vec<usize>,
        restoring: bool,
    },
    /// The MR damper of a `clipped_optimal` controller (an index) under the test conditions of
    /// Spencer et al. (1997): force against displacement or velocity.
    MrDamper {
        controller: usize,
        against: LoopAxis,
    },
    /// Singular values of closed loops against frequency, one curve per controller.
    FrequencyResponse {
        response: Response,
        controllers: Vec<usize>,
    },
    /// The evaluation criteria of the controllers (ratios to the uncontrolled building).
    Criteria { controllers: Vec<usize> },
}

/// What a frequency-response figure draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Response {
    /// From the ground acceleration to this quantity (its floors or stories).
    Ground(Quantity),
    /// The design plant's closed loop w -> z.
    Design,
}

/// One `[[figures]]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem, no extension (`.svg` is added).
    pub file: String,
    /// The title, empty for a generated one.
    pub title: String,
    pub kind: FigureKind,
}

/// `[criteria]`: when the evaluation criteria warn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriteriaOptions {
    /// A peak actuator force above this fraction of the building's weight is a warning.
    pub max_force_over_weight: f64,
}

impl Default for CriteriaOptions {
    fn default() -> Self {
        Self {
            max_force_over_weight: 0.1,
        }
    }
}

/// A validated experiment: everything checked, paths resolved, records read.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub name: String,
    pub description: String,
    /// The experiment file, as given.
    pub source: PathBuf,
    pub structure: Structure,
    /// The actuators (plumb-structure, with their capacity), one per story of
    /// `actuator_stories`.
    pub actuators: Actuators,
    pub actuator_stories: Vec<usize>,
    pub sensors: Vec<Sensor>,
    pub regulated: Regulated,
    pub unmodelled: Unmodelled,
    pub controllers: Vec<Controller>,
    pub excitations: Vec<Excitation>,
    /// Every (controller, excitation) pair simulated, excitation by excitation.
    pub runs: Vec<RunKey>,
    pub drift_check: DriftCheckOptions,
    /// `[drift_check].procedure`: None (`auto`) takes each run's by its building (a linear
    /// response history on the linear building, a nonlinear one on the yielding building).
    pub drift_procedure: Option<plumb_structure::metrics::DriftProcedure>,
    pub monte_carlo: Option<MonteCarlo>,
    pub tradeoff: Option<Tradeoff>,
    /// `[ida]` (with `[fragility]`): incremental dynamic analysis over a ground-motion suite.
    pub ida: Option<Ida>,
    /// `[controller_fragility]` (on by default; `buildings = 0` turns it off).
    pub controller_fragility: Option<ControllerFragility>,
    /// `[yielding]`: the yielding evaluation building and the excitations run on it.
    pub yielding: Option<Yielding>,
    /// `[evaluation]`: the integrator of the device and yielding runs.
    pub evaluation: EvaluationSettings,
    pub figures: Vec<Figure>,
    pub write_csv: bool,
    pub criteria: CriteriaOptions,
    /// The bounds it was validated against (`[limits]`, `--allow-large`).
    pub limits: super::Limits,
    /// The memory and time bounds (`[limits] memory_gb`, `hours`, `--allow-large`), checked
    /// against the estimate of the `budget` module before the work.
    pub budget: super::Budget,
    /// Plausibility warnings found while validating (raised limits first).
    pub warnings: Vec<Warning>,
}

impl Experiment {
    /// The index of a run in [`Experiment::runs`].
    pub fn run_index(&self, controller: usize, excitation: usize) -> Option<usize> {
        self.runs
            .iter()
            .position(|r| r.controller == controller && r.excitation == excitation)
    }
}

/// The intensity measure of an IDA, in g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntensityMeasure {
    /// Peak ground acceleration.
    Pga,
    /// Pseudo-spectral acceleration at `period_s` (the nominal building's first period) with
    /// `damping_ratio` (5 %).
    Sa { period_s: f64, damping_ratio: f64 },
}

impl IntensityMeasure {
    /// The keyword of summary.json: `pga` or `sa_t1`.
    pub fn keyword(&self) -> &'static str {
        match self {
            Self::Pga => "pga",
            Self::Sa { .. } => "sa_t1",
        }
    }
}

/// The ground motions of an IDA.
#[derive(Debug, Clone)]
pub enum Suite {
    /// Records, read (and resampled) as asked, unscaled.
    Records(Vec<Record>),
    /// `count` filtered-white-noise motions at unit intensity; motion i (from 0) has seed
    /// `seed + i`.
    Stochastic {
        filter: Filter,
        envelope: Envelope,
        envelope_kind: EnvelopeKind,
        grid: TimeGrid,
        count: usize,
        seed: u64,
    },
}

impl Suite {
    /// The number of motions.
    pub fn len(&self) -> usize {
        match self {
            Self::Records(r) => r.len(),
            Self::Stochastic { count, .. } => *count,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The seed of motion `m` (stochastic suites).
    pub fn seed(&self, m: usize) -> Option<u64> {
        match self {
            Self::Records(_) => None,
            Self::Stochastic { seed, .. } => Some(seed.wrapping_add(m as u64)),
        }
    }
}

/// `[fragility]`: lognormal fragility functions fitted to the IDA's exceedance counts.
#[derive(Debug, Clone, PartialEq)]
pub struct Fragility {
    /// Drift-ratio limit states (drift / story height, e.g. 0.01 = 1 %).
    pub limit_drift_ratios: Vec<f64>,
    /// Pool the `[monte_carlo]` buildings with the motions (else the nominal building only).
    pub monte_carlo: bool,
}

/// `[ida]`: every IDA controller under every motion of the suite, scaled to every intensity.
#[derive(Debug, Clone)]
pub struct Ida {
    pub measure: IntensityMeasure,
    /// Target intensities, g, increasing.
    pub intensities_g: Vec<f64>,
    /// Indices of the controllers analysed, in the file's order.
    pub controllers: Vec<usize>,
    pub suite: Suite,
    pub fragility: Option<Fragility>,
    /// Every analysis on the `[yielding]` building (simulated at every intensity).
    pub yielding: bool,
    /// A peak drift ratio above this is collapse (None: only a run that does not converge
    /// collapses).
    pub collapse_drift_ratio: Option<f64>,
    pub origin: Origin,
}

//! The serialised outputs: summary.json (the field names and meanings other tools rely on,
//! listed in `configs/README.md`, plus extras), and the controller / plant files.

use serde::{Deserialize, Serialize};

use plumb_lti::StateSpace;

use crate::config::{Quantity, Warning};
use crate::freq::FrequencyResponseSummary;
use crate::output::rows;
use plumb_assess::criteria::{ControllerCriteria, RunMeasures};

/// summary.json.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub description: String,
    pub config_file: String,
    pub structure: StructureSummary,
    pub controllers: Vec<ControllerSummary>,
    pub runs: Vec<RunSummary>,
    pub monte_carlo: Option<MonteCarloSummary>,
    pub tradeoff: Option<TradeoffSummary>,
    /// `[ida]`: intensities, IDA curves per controller and motion, fractiles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ida: Option<crate::ida::IdaSummary>,
    /// `[fragility]`: per controller and limit state, the lognormal median and beta.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fragility: Option<Vec<crate::ida::FragilityRow>>,
    pub figures: Vec<String>,
    /// What did not finish: designs that failed (their runs not run), runs that diverged or
    /// failed to integrate, Monte Carlo samples and trade-off points that failed; empty when
    /// everything finished. The exit status of `plumb experiment` says so
    /// ([`crate::runner::EXIT_FAILED_RUNS`]).
    pub failures: Vec<Failure>,
    /// Plausibility warnings of the config and of the runs.
    pub warnings: Vec<Warning>,
    /// The benchmark evaluation criteria, one per controller (crate::criteria).
    pub criteria: Vec<ControllerCriteria>,
    /// The excitations as run.
    pub excitations: Vec<ExcitationSummary>,
    /// The curves of the `frequency_response` figures, one entry per figure.
    pub frequency_responses: Vec<FrequencyResponseSummary>,
    /// The caption under each figure in report.md, in the order of `figures`.
    pub figure_captions: Vec<String>,
}

/// summary.json `failures[]`: one thing that did not finish.
#[derive(Debug, Clone, Serialize)]
pub struct Failure {
    /// `design`, `run`, `monte_carlo` or `tradeoff`.
    pub kind: String,
    /// The controller; for a run `controller@excitation`; for a trade-off point
    /// `controller parameter = value`.
    pub name: String,
    pub status: RunStatus,
    pub time: Option<f64>,
    pub state: Option<String>,
    pub state_value: Option<f64>,
    pub message: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct ExcitationSummary {
    pub name: String,
    pub description: String,
    pub dt_s: f64,
    pub duration_s: f64,
    pub pga_mps2: f64,
}

/// Per floor (story), the reduction against the uncontrolled run under the same excitation,
/// 100 (1 - x / x_uncontrolled) (null where the uncontrolled peak is 0).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reductions {
    /// The uncontrolled controller compared with.
    pub baseline: String,
    pub displacement: Vec<Option<f64>>,
    pub drift: Vec<Option<f64>>,
    pub acceleration: Vec<Option<f64>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct StructureSummary {
    pub nfloors: usize,
    pub natural_frequencies_rad_s: Vec<f64>,
    pub damping_ratios: Vec<f64>,
    pub masses_kg: Vec<f64>,
    pub stiffnesses_n_per_m: Vec<f64>,
    pub heights_m: Vec<f64>,
    /// g times the total mass (N), the reference of `peak_force_over_weight`.
    #[serde(rename = "weight_N")]
    pub weight_n: f64,
}

/// What became of a run, or of a design (summary.json `runs[].status`,
/// `controllers[].status`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Simulated to the end (designed).
    #[default]
    Ok,
    /// Stopped because its state grew past the divergence bound.
    Diverged,
    /// Stopped for another reason (an integration that failed, a design that failed, a run
    /// whose design failed and was therefore not run).
    Failed,
}

impl RunStatus {
    pub fn is_ok(self) -> bool {
        self == Self::Ok
    }

    pub fn keyword(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Diverged => "diverged",
            Self::Failed => "failed",
        }
    }
}

/// Serialises an empty list as null: the per-floor results of a run that did not finish.
mod empty_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<T: Serialize, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
        if v.is_empty() {
            s.serialize_none()
        } else {
            v.serialize(s)
        }
    }

    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<T>, D::Error> {
        Ok(Option::<Vec<T>>::deserialize(d)?.unwrap_or_default())
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerSummary {
    pub name: String,
    pub kind: String,
    /// `ok`, or `failed` when the design failed (its runs are then not run: `failed` too);
    /// `message` says why.
    #[serde(default)]
    pub status: RunStatus,
    #[serde(default)]
    pub message: Option<String>,
    /// A `clipped_optimal` controller: the controller whose desired force its dampers follow
    /// (null for the others).
    #[serde(default)]
    pub primary: Option<String>,
    /// A `clipped_optimal` controller: how its MR dampers were sized (`scale`, `rule`,
    /// `peak_force_at_v_max_N`, `reference_force_N`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mr_damper: Option<crate::config::MrSizing>,
    pub sync: bool,
    pub robust: bool,
    pub gamma: Option<f64>,
    pub gamma_opt: Option<f64>,
    pub achieved_hinf_norm: Option<f64>,
    pub closed_loop_stable: Option<bool>,
    pub controller_file: Option<String>,
    pub plant_file: Option<String>,
    pub controller_states: Option<usize>,
    /// The controller's fastest pole, max |pole| (rad/s; 0 for a static controller).
    #[serde(default)]
    pub fastest_pole_rad_s: Option<f64>,
    /// All the controller's poles in the open left half-plane.
    #[serde(default)]
    pub controller_stable: Option<bool>,
    /// H-infinity designs: the level used against gamma_opt and what the conditioning did.
    #[serde(default)]
    pub conditioning: Option<crate::buildable::ConditioningSummary>,
    /// `order = k`: the reduction, its error bound and the achieved closed-loop norm.
    #[serde(default)]
    pub reduction: Option<crate::buildable::ReductionSummary>,
    /// `sample_time_s`: the digital controller the runs simulate.
    #[serde(default)]
    pub digital: Option<crate::buildable::DigitalSummary>,
    /// Fraction of `[controller_fragility]`'s perturbed buildings with a stable closed loop.
    #[serde(default)]
    pub stability_rate: Option<f64>,
    /// The smallest destabilising perturbation found (null: none in the box).
    #[serde(default)]
    pub destabilising_perturbation: Option<crate::perturbed::DestabilisingPerturbation>,
    /// `[controller_fragility]`: the set, the peak-drift spread, the search.
    #[serde(default)]
    pub fragility: Option<crate::perturbed::FragilitySummary>,
    /// Robust stability against a `mu` controller's stiffness and mass box (`mu` controllers
    /// and robust H-infinity designs; null for the others): the peak mu upper bound and the
    /// guaranteed stability radius 1 / mu_peak, in multiples of the box.
    #[serde(default)]
    pub mu_peak: Option<f64>,
    #[serde(default)]
    pub stability_radius: Option<f64>,
    /// The analysis behind them, and a `mu` controller's D-K iteration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<crate::mu::MuSummary>,
    /// Robust stability on `[controller_fragility]`'s box (beside `closed_loop_stable`, the
    /// nominal verdict): guaranteed by plumb-robust's test and stable on every sampled
    /// building (`lqg`, `hinf`, `mu` designs; null for the others).
    #[serde(default)]
    pub robustly_stable: Option<bool>,
    /// The verdict behind it and the lever that made the design robust.
    #[serde(default)]
    pub robustness: Option<crate::robustness::RobustnessSummary>,
    /// The effort weight the design was made with, and how it was chosen.
    #[serde(default)]
    pub effort_weight: Option<f64>,
    #[serde(default)]
    pub effort: Option<crate::robustness::EffortSummary>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DriftCheckRow {
    pub story: usize,
    pub height_m: f64,
    pub elastic_drift_m: f64,
    pub inelastic_drift_m: f64,
    pub allowed_m: f64,
    pub ratio: f64,
    pub passes: bool,
    /// The elastic and inelastic drifts and the allowed drift in % of the story height.
    pub elastic_drift_percent: f64,
    pub inelastic_drift_percent: f64,
    pub allowed_percent: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSummary {
    pub controller: String,
    pub excitation: String,
    /// `ok`, `diverged` or `failed`; where not ok, the time the run stopped at (s, null when
    /// it did not start), the state at fault (its name, and its value in `state_value`) and
    /// the message, and every result of the run null.
    #[serde(default)]
    pub status: RunStatus,
    #[serde(default)]
    pub time: Option<f64>,
    #[serde(default)]
    pub state: Option<String>,
    #[serde(default)]
    pub state_value: Option<f64>,
    #[serde(default)]
    pub message: Option<String>,
    #[serde(with = "empty_as_null")]
    pub peak_displacement_m: Vec<f64>,
    #[serde(with = "empty_as_null")]
    pub peak_drift_m: Vec<f64>,
    #[serde(with = "empty_as_null")]
    pub peak_abs_acceleration_mps2: Vec<f64>,
    #[serde(rename = "peak_force_N", with = "empty_as_null")]
    pub peak_force_n: Vec<f64>,
    #[serde(with = "empty_as_null")]
    pub rms_displacement_m: Vec<f64>,
    #[serde(with = "empty_as_null")]
    pub peak_coupled_error_m: Vec<f64>,
    /// With `actuators.capacity_n`: per story, the peak actuator force over the capacity
    /// (null in stories without an actuator).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_force_over_capacity: Option<Vec<Option<f64>>>,
    /// How the drift check treated this history (ASCE 7-16): `linear_response_history`
    /// (drifts x Cd / R) or `nonlinear_response_history` (the drifts themselves), and the
    /// factor it applied.
    #[serde(default)]
    pub drift_check_procedure: Option<String>,
    #[serde(default)]
    pub drift_amplification: Option<f64>,
    #[serde(with = "empty_as_null")]
    pub drift_check: Vec<DriftCheckRow>,
    pub history_file: Option<String>,
    /// Per story, the force capacity (N) that limits this run's actuators (null in stories
    /// without an actuator); null when no capacity limits the run.
    #[serde(rename = "actuator_capacity_N", default)]
    pub actuator_capacity_n: Option<Vec<Option<f64>>>,
    /// The device model: `ideal`, `first_order`, `hydraulic`, `mr_damper`.
    #[serde(default)]
    pub actuator_model: String,
    /// `linear` or `yielding`.
    #[serde(default)]
    pub building: String,
    /// `exact_foh` (linear runs), `dopri45` or `rosenbrock`.
    #[serde(default)]
    pub integrator: String,
    /// Per story, the residual drift (m) of a run on the yielding building; null otherwise.
    #[serde(default)]
    pub residual_drift_m: Option<Vec<f64>>,
    /// Per story, the dissipated hysteretic energy (J) of a yielding run; null otherwise.
    #[serde(rename = "hysteretic_energy_J", default)]
    pub hysteretic_energy_j: Option<Vec<f64>>,
    /// Per story, the peak drift in % of the story height.
    #[serde(with = "empty_as_null")]
    pub peak_drift_percent: Vec<f64>,
    /// Reductions of the peaks against the uncontrolled run (null without one).
    pub reduction_percent: Option<Reductions>,
    /// The benchmark measures of the run (crate::criteria); null for a run that did not
    /// finish.
    pub benchmark: Option<RunMeasures>,
}

impl RunSummary {
    /// Whether the run finished (its results are there).
    pub fn is_ok(&self) -> bool {
        self.status.is_ok()
    }

    /// The summary of a run that did not finish: its status, where and why, no results.
    pub fn failed(controller: &str, excitation: &str, f: &RunFailure) -> Self {
        Self {
            controller: controller.to_owned(),
            excitation: excitation.to_owned(),
            status: f.status,
            time: f.time,
            state: f.state.clone(),
            state_value: f.state_value,
            message: Some(f.message.clone()),
            peak_displacement_m: Vec::new(),
            peak_drift_m: Vec::new(),
            peak_abs_acceleration_mps2: Vec::new(),
            peak_force_n: Vec::new(),
            rms_displacement_m: Vec::new(),
            peak_coupled_error_m: Vec::new(),
            peak_force_over_capacity: None,
            drift_check_procedure: None,
            drift_amplification: None,
            drift_check: Vec::new(),
            history_file: None,
            actuator_capacity_n: None,
            actuator_model: String::new(),
            building: String::new(),
            integrator: String::new(),
            residual_drift_m: None,
            hysteretic_energy_j: None,
            peak_drift_percent: Vec::new(),
            reduction_percent: None,
            benchmark: None,
        }
    }

    /// The peaks of quantity `q`, per floor (story), floor 1 first.
    pub fn peaks_of(&self, q: Quantity) -> &[f64] {
        match q {
            Quantity::Displacement => &self.peak_displacement_m,
            Quantity::Drift => &self.peak_drift_m,
            Quantity::Acceleration => &self.peak_abs_acceleration_mps2,
            Quantity::Force => &self.peak_force_n,
            Quantity::CoupledError => &self.peak_coupled_error_m,
        }
    }
}

/// Why a run (or a unit of other work) did not finish: plumb-sim's integration failure
/// (when, in which state, with what value) or the error that stopped it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFailure {
    pub status: RunStatus,
    pub time: Option<f64>,
    pub state: Option<String>,
    pub state_value: Option<f64>,
    pub message: String,
}

impl RunFailure {
    /// A failure of plumb-sim: `diverged` when the state grew past the bound, else `failed`.
    pub fn from_sim(e: &plumb_sim::SimError) -> Self {
        use plumb_sim::{IntegrationFailure, SimError};
        let message = e.to_string();
        match e {
            SimError::Run { source, .. } => Self {
                message,
                ..Self::from_sim(source)
            },
            SimError::Diverged { time, norm, .. } => Self {
                status: RunStatus::Diverged,
                time: Some(*time),
                state: Some("state infinity-norm".into()),
                state_value: Some(*norm),
                message,
            },
            SimError::Integration {
                failure,
                time,
                state,
                value,
                ..
            } => Self {
                status: if *failure == IntegrationFailure::Diverged {
                    RunStatus::Diverged
                } else {
                    RunStatus::Failed
                },
                time: Some(*time),
                state: Some(state.clone()),
                state_value: value.is_finite().then_some(*value),
                message,
            },
            SimError::StepSizeUnderflow { time, .. } | SimError::MaxSteps { time, .. } => Self {
                status: RunStatus::Failed,
                time: Some(*time),
                state: None,
                state_value: None,
                message,
            },
            _ => Self::message(message),
        }
    }

    /// A failure known by its message only.
    pub fn message(message: String) -> Self {
        Self {
            status: RunStatus::Failed,
            time: None,
            state: None,
            state_value: None,
            message,
        }
    }
}

pub use plumb_assess::Percentiles;

#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloController {
    pub controller: String,
    pub samples: usize,
    pub stable: usize,
    pub fraction_stable: f64,
    /// Samples whose run diverged or failed to integrate (counted as not stable), and the
    /// first one's message.
    pub failed: usize,
    pub first_failure: Option<String>,
    /// Percentiles over the stable samples of the largest peak drift of any story (m);
    /// null when no sample is stable.
    pub max_peak_drift_m: Option<Percentiles>,
    /// Per story, percentiles of the peak drift over the stable samples.
    pub peak_drift_m_per_story: Vec<Percentiles>,
    /// Percentiles of the largest peak drift ratio of any story, in % of the story height.
    pub max_peak_drift_percent: Option<Percentiles>,
}

#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloSummary {
    pub samples: usize,
    pub seed: u64,
    pub mass_spread: f64,
    pub stiffness_spread: f64,
    pub damping_spread: f64,
    pub distribution: String,
    pub per_story: bool,
    pub excitation: String,
    pub controllers: Vec<MonteCarloController>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TradeoffPoint {
    pub controller: String,
    /// `effort_weight` or `alpha`.
    pub parameter: String,
    pub value: f64,
    pub gamma: f64,
    pub max_peak_drift_m: f64,
    #[serde(rename = "max_peak_force_N")]
    pub max_peak_force_n: f64,
    pub closed_loop_stable: bool,
    /// The largest peak drift ratio of any story, in % of the story height.
    pub max_peak_drift_percent: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct TradeoffSummary {
    pub excitation: String,
    pub points: Vec<TradeoffPoint>,
    /// The points whose design or run failed (not in `points`).
    pub failed: Vec<TradeoffFailure>,
}

/// summary.json `tradeoff.failed[]`: a trade-off point that did not finish.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TradeoffFailure {
    pub controller: String,
    pub parameter: String,
    pub value: f64,
    pub status: RunStatus,
    pub message: String,
}

/// controllers/<name>.json and plants/<name>.json: `{a, b, c, d}` row-major, with names and
/// units.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SystemFile {
    pub name: String,
    pub description: String,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
    pub input_units: Vec<String>,
    pub output_names: Vec<String>,
    pub output_units: Vec<String>,
    /// For plants: how many of the last outputs are measurements and of the last inputs are
    /// controls (the hinfsyn partition).
    pub nmeas: Option<usize>,
    pub ncon: Option<usize>,
    pub time_unit: String,
    /// Controller files: how the controller is applied (`u = K y`, positive feedback).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sign_convention: Option<String>,
    /// A digital controller's discrete matrices (`sample_time_s` set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discrete: Option<DiscreteFile>,
}

/// `discrete` of a controller file: every `sample_time_s` read y[k], compute
/// `u[k] = c xk[k] + d y[k]`, `xk[k+1] = a xk[k] + b y[k]`, apply u[k] `delay_samples`
/// samples later and hold it (zero-order hold) until the next one.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DiscreteFile {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    pub sample_time_s: f64,
    /// `tustin` or `zoh`.
    pub method: String,
    pub delay_samples: usize,
}

impl DiscreteFile {
    pub fn new(k: &plumb_lti::DigitalController) -> Self {
        Self {
            a: rows(&k.a),
            b: rows(&k.b),
            c: rows(&k.c),
            d: rows(&k.d),
            sample_time_s: k.sample_time_s,
            method: k.method.name().into(),
            delay_samples: k.delay_samples,
        }
    }
}

impl SystemFile {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        description: &str,
        sys: &StateSpace,
        state_names: Vec<String>,
        input_units: Vec<String>,
        output_units: Vec<String>,
        nmeas: Option<usize>,
        ncon: Option<usize>,
    ) -> Self {
        Self {
            name: name.to_owned(),
            description: description.to_owned(),
            a: rows(&sys.a),
            b: rows(&sys.b),
            c: rows(&sys.c),
            d: rows(&sys.d),
            state_names,
            input_names: sys.input_names.clone(),
            input_units,
            output_names: sys.output_names.clone(),
            output_units,
            nmeas,
            ncon,
            time_unit: "s".into(),
            sign_convention: None,
            discrete: None,
        }
    }
}

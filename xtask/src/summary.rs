//! The serialised outputs: summary.json (the field names and meanings other tools rely on,
//! listed in `configs/README.md`, plus extras), and the controller / plant files.

use serde::{Deserialize, Serialize};

use plumb_lti::StateSpace;

use crate::config::{Quantity, Warning};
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
    pub ida: Option<IdaSummary>,
    /// `[fragility]`: per controller and limit state, the lognormal median and beta.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fragility: Option<Vec<FragilityRow>>,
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
    pub conditioning: Option<ConditioningSummary>,
    /// `order = k`: the reduction, its error bound and the achieved closed-loop norm.
    #[serde(default)]
    pub reduction: Option<ReductionSummary>,
    /// `sample_time_s`: the digital controller the runs simulate.
    #[serde(default)]
    pub digital: Option<DigitalSummary>,
    /// Fraction of `[controller_fragility]`'s perturbed buildings with a stable closed loop.
    #[serde(default)]
    pub stability_rate: Option<f64>,
    /// The smallest destabilising perturbation found (null: none in the box).
    #[serde(default)]
    pub destabilising_perturbation: Option<DestabilisingPerturbation>,
    /// `[controller_fragility]`: the set, the peak-drift spread, the search.
    #[serde(default)]
    pub fragility: Option<FragilitySummary>,
    /// Robust stability against a `mu` controller's stiffness and mass box (`mu` controllers
    /// and robust H-infinity designs; null for the others): the peak mu upper bound and the
    /// guaranteed stability radius 1 / mu_peak, in multiples of the box.
    #[serde(default)]
    pub mu_peak: Option<f64>,
    #[serde(default)]
    pub stability_radius: Option<f64>,
    /// The analysis behind them, and a `mu` controller's D-K iteration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<MuSummary>,
    /// Robust stability on `[controller_fragility]`'s box (beside `closed_loop_stable`, the
    /// nominal verdict): guaranteed by plumb-robust's test and stable on every sampled
    /// building (`lqg`, `hinf`, `mu` designs; null for the others).
    #[serde(default)]
    pub robustly_stable: Option<bool>,
    /// The verdict behind it and the lever that made the design robust.
    #[serde(default)]
    pub robustness: Option<RobustnessSummary>,
    /// The effort weight the design was made with, and how it was chosen.
    #[serde(default)]
    pub effort_weight: Option<f64>,
    #[serde(default)]
    pub effort: Option<EffortSummary>,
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
    /// The device model: `ideal`, `first_order`, `hydraulic`,
    /// `hydraulic_linear`, `mr_damper`.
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

/// summary.json `controllers[].conditioning`: what the H-infinity conditioning step did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditioningSummary {
    /// False with `conditioning = false` or a fixed `gamma`.
    pub enabled: bool,
    /// The controller's level over the verified optimum, gamma / gamma_opt.
    pub level_over_gamma_opt: f64,
    /// The level was raised above `backoff * gamma_opt` to meet the criteria.
    pub level_raised: bool,
    /// The pole limit applied (rad/s; null when none).
    pub pole_limit_rad_s: Option<f64>,
    /// Output multiplicative stability margin `1 / ||T_o||_inf` required and achieved.
    pub output_margin_required: Option<f64>,
    pub output_margin: Option<f64>,
    /// Controller modes above the pole limit removed by residualisation.
    pub removed_modes: usize,
    /// Why the controller does not meet every criterion (null: it does).
    pub reason: Option<String>,
}

/// summary.json `controllers[].reduction`: the reduced-order controller of `order = k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReductionSummary {
    /// `match_dc` (singular perturbation) or `truncate` (balanced truncation).
    pub method: String,
    pub order: usize,
    pub full_order: usize,
    /// Hankel singular values of the full controller's stable part, largest first.
    pub hankel_singular_values: Vec<f64>,
    /// `||K - Kr||_inf <= error_bound` (twice the sum of the discarded Hankel singular values).
    pub error_bound: f64,
    /// The design closed loop's H-infinity norm with the reduced controller (verified stable).
    pub achieved_hinf_norm: f64,
    /// The full controller's closed-loop norm, for comparison.
    pub full_achieved_hinf_norm: Option<f64>,
}

/// summary.json `controllers[].digital`: the controller as it runs at its sample time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DigitalSummary {
    pub sample_time_s: f64,
    /// `tustin` or `zoh`.
    pub method: String,
    pub delay_samples: usize,
    /// The spectral radius of the sampled closed loop on the nominal building (stable below
    /// 1): the discrete-time verdict `closed_loop_stable` reports.
    pub closed_loop_spectral_radius: Option<f64>,
}

/// summary.json `controllers[].destabilising_perturbation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DestabilisingPerturbation {
    /// The size as a fraction of the configured box (1 = the full +-stiffness / +-mass box).
    pub box_scale: f64,
    /// The size as the largest relative change of any factor, `max |factor - 1|`.
    pub max_relative_change: f64,
    /// Per story (story 1 first): the factor on its stiffness.
    pub stiffness_factors: Vec<f64>,
    /// Per floor (floor 1 first): the factor on its mass.
    pub mass_factors: Vec<f64>,
    /// Where the direction came from: `vertex`, `random_point` or `sample`.
    pub found_at: String,
}

/// summary.json `controllers[].fragility`: the set and the results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FragilitySummary {
    pub buildings: usize,
    pub stable: usize,
    pub stability_rate: f64,
    pub seed: u64,
    pub stiffness_spread: f64,
    pub mass_spread: f64,
    pub distribution: String,
    /// The excitation of the peak drifts.
    pub excitation: String,
    /// Percentiles over the stable buildings of the largest peak story drift (m).
    pub max_peak_drift_m: Option<Percentiles>,
    /// The same on the nominal building (null when its loop is unstable).
    pub nominal_max_peak_drift_m: Option<f64>,
    /// Sampled-data runs that diverged on a building whose continuous loop is stable.
    pub sampled_diverged: usize,
    /// The peak drifts are the linear loop's: the controller's commands are clipped at a
    /// capacity in its runs, not here.
    #[serde(default)]
    pub unclipped: bool,
    pub vertices_checked: usize,
    pub random_points_checked: usize,
    pub destabilising_perturbation: Option<DestabilisingPerturbation>,
}

/// The D-K iteration of a `mu` controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkSummary {
    pub iterations: Vec<DkIteration>,
    /// The iteration returned (0-based): the smallest robust-performance peak.
    pub best: usize,
    /// Why it stopped: `max_iterations`, `no_progress` or `k_step_failed`.
    pub stop: String,
    /// Robust-performance mu peak of the returned controller, at the D-K iteration's own
    /// level 1 (the unweighted w -> z: < 1 would mean ||T_zw||_inf < 1 on every building of
    /// the box).
    pub performance_mu_peak: f64,
    /// Robust performance at the stated level `performance_level` (1.25 times the nominal
    /// w -> z norm `nominal_norm`, [`PERFORMANCE_LEVEL_FACTOR`]): the mu peak of the loop with
    /// z scaled by 1 / level, so that < 1 means the level holds (`robust_performance`): the
    /// closed loop is stable with ||T_zw||_inf < level on every building of the box
    /// (Skogestad & Postlethwaite, sec. 8.10.2, the main loop theorem).
    #[serde(default)]
    pub performance_level: f64,
    #[serde(default)]
    pub nominal_norm: f64,
    /// `performance_level / nominal_norm` ([`PERFORMANCE_LEVEL_FACTOR`]).
    #[serde(default)]
    pub performance_level_factor: f64,
    #[serde(default)]
    pub performance_mu: f64,
    #[serde(default)]
    pub robust_performance: bool,
    /// Frequencies of the returned controller's analysis.
    pub frequencies: usize,
    /// Wall-clock seconds of the whole iteration (timings.json only).
    #[serde(skip)]
    pub seconds: f64,
}

/// The robust-stability analysis of one controller against a box (`controllers[].mu`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MuSummary {
    /// The `mu` controller whose box this is, and the box's relative radii (story 1 first).
    pub box_of: String,
    pub stiffness_radius: Vec<f64>,
    pub mass_radius: Vec<f64>,
    /// Peak of the mu upper bound; its frequency; peak of the lower bound.
    pub mu_peak: f64,
    pub mu_lower_peak: f64,
    pub critical_frequency_rad_s: f64,
    /// Guaranteed radius (1 / mu_peak) and the radius of the destabilising perturbation found
    /// (1 / lower bound), in multiples of the box.
    pub stability_radius: f64,
    pub stability_radius_upper: f64,
    /// The frequency grid size and the wall-clock seconds of the analysis (the seconds in
    /// timings.json only).
    pub frequencies: usize,
    #[serde(skip)]
    pub analysis_seconds: f64,
    /// Buildings sampled uniformly in the box (seed [`BOX_SEED`]) and how many of their
    /// closed loops are stable.
    pub box_samples: usize,
    pub box_stable: usize,
    /// The D-K iteration, for `mu` controllers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dk: Option<DkSummary>,
}

impl MuSummary {
    /// The summary of the box of controller `box_of` (relative radii per story or mode):
    /// plumb-robust's robust-stability analysis `rs` of the loop the uncertainty sees, which
    /// took `analysis_seconds`, and `stable[i]`: whether the closed loop on building `i`
    /// sampled in the box is stable.
    pub fn from_analysis(
        box_of: String,
        stiffness_radius: Vec<f64>,
        mass_radius: Vec<f64>,
        rs: &plumb_robust::RobustStability,
        analysis_seconds: f64,
        stable: &[bool],
        dk: Option<DkSummary>,
    ) -> Self {
        Self {
            box_of,
            stiffness_radius,
            mass_radius,
            mu_peak: rs.mu_peak(),
            mu_lower_peak: rs.analysis.peak_lower,
            critical_frequency_rad_s: rs.critical_frequency,
            stability_radius: rs.margin_lower,
            stability_radius_upper: rs.margin_upper,
            frequencies: rs.analysis.grid_size(),
            analysis_seconds,
            box_samples: stable.len(),
            box_stable: stable.iter().filter(|s| **s).count(),
            dk,
        }
    }
}

/// summary.json `controllers[].effort`: the effort weight and the design's forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffortSummary {
    pub effort_weight: f64,
    /// How the starting weight was chosen: `config`, `default` (1) or `capacity`.
    pub source: String,
    /// The weight before the robustness step raised it (null: not raised).
    pub raised_from: Option<f64>,
    /// The excitation of the design's forces (the first the controller runs under).
    pub design_excitation: Option<String>,
    /// Per actuator: the peak force of the linear design loop under it (N).
    #[serde(rename = "design_peak_force_N")]
    pub design_peak_force_n: Option<Vec<f64>>,
    /// Per actuator: the capacity (N), null without one.
    #[serde(rename = "capacity_N")]
    pub capacity_n: Option<Vec<f64>>,
    /// The largest design peak force over its actuator's capacity.
    pub design_peak_force_over_capacity: Option<f64>,
    /// Designs made to choose the weight (the capacity search and the robustness step).
    pub designs_tried: usize,
}

/// summary.json `controllers[].robustness`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustnessSummary {
    /// `on` or `off` (the config's `robustness`).
    pub setting: String,
    /// The box: story stiffness and floor mass relative radii.
    pub stiffness: f64,
    pub mass: f64,
    /// plumb-robust's verdict on the box: `guaranteed`, `destabilised`, `not_guaranteed`,
    /// or `nominally_unstable`.
    pub verdict: String,
    /// Guaranteed on the box and stable on every sampled building.
    pub robustly_stable: bool,
    /// The size of the destabilising perturbation found, in multiples of the box.
    pub destabilising_size: Option<f64>,
    /// Where the test's bound peaked or where it stopped (rad/s).
    pub frequency_rad_s: f64,
    /// The buildings of `[controller_fragility]` at the full box checked (its sampled
    /// buildings, then the box's vertices and random points) and how many are stable (0 / 0
    /// when it is off or the test failed first).
    pub sampled_buildings: usize,
    pub sampled_stable: usize,
    /// What made the design robust: `none` (it was), `level`, `bandwidth`, `effort_weight`,
    /// `mu_box`; `off` with `robustness = "off"`.
    pub lever: String,
    /// The design plant's sensor noise over the sensors' `noise_gain` (the bandwidth
    /// lever; 1: as configured).
    pub noise_scale: f64,
    /// One sentence on what the step did.
    pub note: String,
}

/// summary.json `ida.motions[]`.
#[derive(Debug, Clone, Serialize)]
pub struct IdaMotion {
    pub name: String,
    /// Its own (unscaled) intensity, g.
    pub intensity: f64,
    pub pga_g: f64,
    /// The seed of a stochastic motion.
    pub seed: Option<u64>,
}

/// summary.json `ida.curves[]`: one IDA curve on the nominal building.
#[derive(Debug, Clone, Serialize)]
pub struct IdaCurve {
    pub controller: String,
    pub motion: String,
    /// One per intensity; null where the run did not converge.
    pub peak_drift_ratio: Vec<Option<f64>>,
    /// One per intensity: collapse there (a drift ratio above `collapse_drift_ratio`, or no
    /// convergence).
    pub collapse: Vec<bool>,
}

/// summary.json `ida.fractiles[]`: the 16, 50 and 84 % fractiles over the motions of the
/// peak drift ratio at each intensity (nominal building).
#[derive(Debug, Clone, Serialize)]
pub struct IdaFractiles {
    pub controller: String,
    /// Per intensity; a collapsed motion counts as an infinite drift ratio, so a fractile
    /// reached by collapsed motions is null (collapse).
    pub p16: Vec<Option<f64>>,
    pub p50: Vec<Option<f64>>,
    pub p84: Vec<Option<f64>>,
}

/// summary.json `ida`.
#[derive(Debug, Clone, Serialize)]
pub struct IdaSummary {
    /// `pga` or `sa_t1`.
    pub intensity_measure: String,
    /// The unit of every intensity (and fragility median): `g`.
    pub intensity_unit: String,
    /// T1 of Sa(T1), s (null for PGA).
    pub period_s: Option<f64>,
    /// Damping ratio of Sa(T1) (null for PGA).
    pub damping_ratio: Option<f64>,
    pub intensities: Vec<f64>,
    /// `linear` or `yielding`: the building of every analysis.
    pub building: String,
    /// The drift ratio above which an analysis is collapse (null: only a run that does not
    /// converge is).
    pub collapse_drift_ratio: Option<f64>,
    pub motions: Vec<IdaMotion>,
    pub curves: Vec<IdaCurve>,
    pub fractiles: Vec<IdaFractiles>,
}

/// summary.json `fragility[]`.
#[derive(Debug, Clone, Serialize)]
pub struct FragilityRow {
    pub controller: String,
    pub limit_drift_ratio: f64,
    /// theta, in the intensity's unit (g); null when the counts admit no fit (see `note`).
    pub median: Option<f64>,
    pub beta: Option<f64>,
    /// `nominal` or `monte_carlo`: the buildings pooled with the motions.
    pub buildings: String,
    /// Per intensity: the analyses with a stable closed loop and how many of them exceed the
    /// limit (the fit's data).
    pub analyses: Vec<usize>,
    pub exceedances: Vec<usize>,
    /// Per intensity, how many of the exceedances are collapses (counted as exceedance).
    pub collapses: Vec<usize>,
    /// The fraction of (building, motion) analyses whose closed loop is unstable: they exceed
    /// every limit at every intensity, so P(exceed | x) = u + (1 - u) Phi(ln(x / median) / beta).
    pub unstable_fraction: f64,
    /// Why there is no fit, or that it is extrapolated.
    pub note: Option<String>,
}

/// One curve of a frequency-response figure, as summary.json gives it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurveSummary {
    pub controller: String,
    /// The H-infinity norm of the loop drawn (Bruinsma-Steinbuch): the peak of the curve;
    /// null when the loop is unstable.
    pub hinf_norm: Option<f64>,
    /// Where the peak is (rad/s); null when unstable or approached only as w -> infinity.
    pub peak_frequency_rad_s: Option<f64>,
}

/// A `frequency_response` figure's numbers (summary.json `frequency_responses`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrequencyResponseSummary {
    /// The figure's file (as in `figures`).
    pub file: String,
    /// `drift`, `coupled_error`, `displacement`, `acceleration` (from the ground
    /// acceleration) or `design` (the design loop w -> z).
    pub response: String,
    /// The unit of the curves' values.
    pub unit: String,
    pub curves: Vec<CurveSummary>,
}

/// One D-K iteration (plumb-robust's `MusynIteration`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkIteration {
    /// The level the K-step's controller was built for, and its verified optimum (on the
    /// D-scaled plant).
    pub gamma: f64,
    pub gamma_opt: f64,
    /// Peak of the robust-performance mu upper bound (mixed real / complex).
    pub mu_peak: f64,
    /// Peak of the complex bound (what the K-step sees).
    pub complex_mu_peak: f64,
    pub controller_states: usize,
    /// Order of each D filter the K-step used (one per uncertain parameter).
    pub filter_orders: Vec<usize>,
    /// Wall-clock seconds of the K-step and of its mu analysis: in timings.json, not in
    /// summary.json (whose bytes do not depend on the machine's speed).
    #[serde(skip)]
    pub synthesis_seconds: f64,
    #[serde(skip)]
    pub analysis_seconds: f64,
}

/// A faer matrix as row-major nested vectors.
pub fn rows(m: &faer::Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

//! Closed loops with a nonlinear device law between the controller and the structure,
//! integrated with adaptive Dormand-Prince 5(4) ([`crate::dopri45`]), or the Rosenbrock
//! method when the loop is too stiff for it ([`crate::Integrator::Auto`]: a controller at
//! gamma_opt): the force laws of the first nonlinear loop, now run by
//! [`crate::EvaluationLoop`] (which adds actuator dynamics, MR dampers and yielding stories).
//!
//! Force laws, per control channel j (desired force `ud` = controller output):
//! - `Linear`: `u = ud` (a check against the exact linear closed loop).
//! - `Saturated`: `u = clamp(ud, -cap_j, cap_j)` (actuator force capacity).
//! - `ClippedOptimal`: an ideal variable damper driven by clipped-optimal control (Dyke,
//!   Spencer, Sain, Carlson, "Modeling and control of magnetorheological dampers for seismic
//!   response reduction", Smart Mater. Struct. 5 (1996) 565-575, eq. 9): the device delivers
//!   the desired force (up to its capacity) only when that force opposes the relative velocity
//!   across it, `ud_j v_j < 0`, else zero; so it only dissipates (`u_j v_j <= 0`). The on/off
//!   decision is taken at every output sample (`dt / refine`; a sampled controller, as in
//!   Dyke et al.'s implementation) and held over the interval: the right-hand side is then
//!   smooth between samples and the integrator needs no event location; the device may hold
//!   on for less than one sample after the relative velocity changes sign.
//!
//! With the plant's D22 and the controller's Dk both acting, the applied force solves the
//! loop `u = law(Ck xk + Dk (C2 x + D21 w + D22 u))`: exactly for `Linear` (an ill-posed loop
//! is [`SimError::AlgebraicLoop`] at construction), by fixed-point iteration otherwise (a
//! contraction when `|Dk D22| < 1`, the clipping laws being 1-Lipschitz where continuous; a
//! failure to converge is [`SimError::AlgebraicLoop`]). Integration failures are
//! [`SimError::Integration`] of the run `"nonlinear closed loop"`.

use faer::Mat;
use plumb_lti::StateSpace;

use crate::evaluation::{Device, EvaluationLoop, EvaluationOptions};
use crate::integration::{IntegrationOptions, Integrator};
use crate::interconnect::Disturbance;
use crate::ode::OdeStats;
use crate::{ActuatorModel, Histories, SimError};

/// How the applied control force follows the controller's desired force.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceLaw {
    /// Applied = desired.
    Linear,
    /// Applied = desired clipped to `+-capacity[j]` (control units, one per control).
    Saturated { capacity: Vec<f64> },
    /// Ideal variable damper under clipped-optimal control: applied = desired (clipped to
    /// `+-max_force[j]`) when `desired_j * v_j < 0`, else 0, with `v = relative_velocity * x`
    /// the velocity across each device (`relative_velocity`: ncon x nstates of the plant; see
    /// [`inter_story_velocity`]).
    ClippedOptimal {
        max_force: Vec<f64>,
        relative_velocity: Mat<f64>,
    },
}

/// The relative-velocity map of inter-story devices for the state `[q; q']` of `nfloors`
/// floors: device i in story `stories[i]` (1-based) sees `q'_s - q'_(s-1)`, `q'_0 = 0`.
pub fn inter_story_velocity(nfloors: usize, stories: &[usize]) -> Result<Mat<f64>, SimError> {
    inter_story_map(nfloors, stories, nfloors)
}

/// The relative-displacement (drift) map of inter-story devices, as
/// [`inter_story_velocity`]: device i sees `q_s - q_(s-1)`, `q_0 = 0`.
pub fn inter_story_drift(nfloors: usize, stories: &[usize]) -> Result<Mat<f64>, SimError> {
    inter_story_map(nfloors, stories, 0)
}

/// Rows `e_s - e_(s-1)` placed at column offset `base` of a `2 nfloors`-state vector.
fn inter_story_map(nfloors: usize, stories: &[usize], base: usize) -> Result<Mat<f64>, SimError> {
    let mut v = Mat::zeros(stories.len(), 2 * nfloors);
    for (i, &s) in stories.iter().enumerate() {
        if s == 0 || s > nfloors {
            return Err(SimError::Index {
                what: "story (1-based)",
                index: s,
                available: nfloors,
            });
        }
        v[(i, base + s - 1)] = 1.0;
        if s > 1 {
            v[(i, base + s - 2)] = -1.0;
        }
    }
    Ok(v)
}

/// Options of [`NonlinearClosedLoop::simulate`]: the options every integrated loop shares
/// ([`IntegrationOptions`], as `EvaluationOptions`; the integrator is
/// [`Integrator::Auto`] and a failed run is named `"nonlinear closed loop"`).
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct NonlinearOptions {
    /// Tolerances, output grid, window, initial state, step budget, divergence bound and
    /// whether the measurements are recorded (defaults: [`IntegrationOptions::default`]).
    pub integration: IntegrationOptions,
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl NonlinearOptions {
    /// Sets [`integration`](Self::integration)'s [`rtol`](IntegrationOptions::rtol).
    #[must_use]
    pub fn with_rtol(mut self, rtol: f64) -> Self {
        self.integration.rtol = rtol;
        self
    }

    /// Sets [`integration`](Self::integration)'s [`atol`](IntegrationOptions::atol).
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.integration.atol = atol;
        self
    }

    /// Sets [`integration`](Self::integration).
    #[must_use]
    pub fn with_integration(mut self, integration: IntegrationOptions) -> Self {
        self.integration = integration;
        self
    }
}

/// Result of a nonlinear closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearRun {
    /// Physical outputs, applied controls (the plant's control names) and desired controls
    /// (`"<name> desired"`), then the rates and measurements asked for.
    pub histories: Histories,
    /// Work counters of the integrator.
    pub stats: OdeStats,
}

/// Plant + controller + device law, integrated with DP45 (or ROS34PW2 when stiff).
#[derive(Debug, Clone)]
pub struct NonlinearClosedLoop {
    inner: EvaluationLoop,
}

impl NonlinearClosedLoop {
    /// As [`crate::ClosedLoop::new`], with the device law between controller and plant.
    pub fn new(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: Option<&StateSpace>,
        law: ForceLaw,
    ) -> Result<Self, SimError> {
        let nu = ncon;
        let check_caps = |c: &[f64], what: &'static str| -> Result<(), SimError> {
            if c.len() != nu {
                return Err(SimError::InvalidOption {
                    what,
                    detail: format!("{} values for {nu} controls", c.len()),
                });
            }
            if let Some(i) = c.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(SimError::InvalidOption {
                    what,
                    detail: format!("control {i}: {} is not finite and positive", c[i]),
                });
            }
            Ok(())
        };
        let devices = match &law {
            ForceLaw::Linear => vec![Device::ideal(); nu],
            ForceLaw::Saturated { capacity } => {
                check_caps(capacity, "capacity")?;
                capacity
                    .iter()
                    .map(|&c| Device::Actuator {
                        model: ActuatorModel::Ideal,
                        capacity: Some(c),
                    })
                    .collect()
            }
            ForceLaw::ClippedOptimal { max_force, .. } => {
                check_caps(max_force, "max_force")?;
                max_force
                    .iter()
                    .map(|&max_force| Device::IdealDamper { max_force })
                    .collect()
            }
        };
        let mut inner = EvaluationLoop::new(plant, nmeas, ncon, physical, controller, devices)?;
        if let ForceLaw::ClippedOptimal {
            relative_velocity, ..
        } = law
        {
            let nx = plant.nstates();
            if relative_velocity.nrows() != nu || relative_velocity.ncols() != nx {
                return Err(SimError::InvalidOption {
                    what: "relative_velocity",
                    detail: format!(
                        "{}x{}, expected ncon x nstates = {nu}x{nx}",
                        relative_velocity.nrows(),
                        relative_velocity.ncols(),
                    ),
                });
            }
            inner = inner.with_kinematics(Mat::zeros(nu, nx), relative_velocity)?;
        }
        Ok(Self { inner })
    }

    /// Sets the unit of the controls (e.g. "MN").
    pub fn with_control_unit(mut self, unit: &str) -> Self {
        self.inner = self.inner.with_control_unit(unit);
        self
    }

    /// Records the rates `map x'` beside the outputs, as
    /// [`EvaluationLoop::with_rates`] (e.g. the story drift rates).
    pub fn with_rates(
        mut self,
        map: Mat<f64>,
        names: Vec<String>,
        unit: &str,
    ) -> Result<Self, SimError> {
        self.inner = self.inner.with_rates(map, names, unit)?;
        Ok(self)
    }

    /// Simulates under `excitation` with DP45 (ROS34PW2 when stiff); outputs at the
    /// excitation's samples (or `dt / refine`); inputs linear between samples, steps ending
    /// at every sample.
    pub fn simulate(
        &self,
        excitation: &Disturbance,
        opts: &NonlinearOptions,
    ) -> Result<NonlinearRun, SimError> {
        let run = self.inner.simulate(
            excitation,
            &EvaluationOptions {
                label: "nonlinear closed loop".into(),
                integrator: Integrator::Auto,
                integration: opts.integration.clone(),
            },
        )?;
        Ok(NonlinearRun {
            histories: run.histories,
            stats: run.stats,
        })
    }
}

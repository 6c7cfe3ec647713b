//! The evaluation loop: a controller designed on the linear model, run through real devices
//! on a building that may yield, integrated with adaptive error control ([`Integrator`]).
//!
//! The state is `[x; xk; device states; story states]`: the plant's `x` (`[q; q']` for a
//! building), the controller's `xk`, each channel's device states ([`Device`]) and, with
//! yielding stories ([`HystereticStories`]), each story's Bouc-Wen variable `z` and its
//! dissipated hysteretic energy (integrated as a state, divided by `k d_y^2` to be of order
//! one). With `u` the applied forces (control units), `ud` the controller's desired forces and
//! `r` the stories' force deficit:
//!
//! ```text
//!   y   = C2 x + D21 w + D22 u + Dy_r r
//!   ud  = Ck xk + Dk y
//!   x'  = A x + B1 w + B2 u + B_r r
//!   xk' = Ak xk + Bk y
//! ```
//!
//! Devices whose force is a state (first-order and hydraulic actuators, MR dampers) make the
//! loop explicit. The ideal actuator and the ideal damper apply a function of `ud`; with
//! `Dk D22 != 0` the loop `u = law(ud(u))` is solved exactly when every such channel is an
//! unlimited ideal actuator (`E = (I - Dk D22)^-1` on them, an ill-posed loop refused at
//! construction as by [`crate::ClosedLoop`]), otherwise by fixed-point iteration (a
//! contraction for `|Dk D22| < 1`, the clipping laws being 1-Lipschitz where continuous;
//! failure is [`SimError::AlgebraicLoop`]).
//!
//! Semi-active decisions (the MR damper's command voltage, the ideal damper's on/off state)
//! are taken at every output sample (`dt / refine`) and held over the interval, as a sampled
//! controller does; the right-hand side is then smooth between samples and DP45's steps end
//! on them.
//!
//! The integrator: DP45 ([`crate::dopri45`]) is the cheaper per step and does well on the
//! seed loop with a controller backed off from gamma_opt (timings in
//! `benches/results/devices.md`); sharp yielding (Bouc-Wen n up to 20)
//! costs it no extra steps, the record's samples bound them. A controller at gamma_opt has
//! poles near -1e8 rad/s, beyond any explicit method: there the L-stable Rosenbrock W-method
//! ([`crate::rosenbrock`]) takes over under [`Integrator::Auto`] (slower, most with MR
//! dampers, whose Bouc-Wen transitions need small steps with either method).
//!
//! A digital controller ([`EvaluationLoop::digital`]) replaces `xk' = Ak xk + Bk y`,
//! `ud = Ck xk + Dk y` by its discrete update at its sample instants, `ud` held in between
//! (the semantics of [`crate::SampledLoop`]; every instant is a breakpoint, where the
//! integrator restarts). The rates of [`EvaluationLoop::with_rates`] (story drift rates for
//! the power criterion) are `map x'` with the `x'` above.
//!
//! Failures are [`SimError::Integration`]: the run's label, the time, the state to blame by
//! name and its value.

use std::collections::VecDeque;

use faer::{Mat, Par};
use plumb_lti::{DigitalController, StateSpace};

use crate::actuator::ActuatorModel;
use crate::closed_loop::{loop_inverse, loop_x0, windowed_w};
use crate::hysteresis::{residual_drift, HystereticStories};
use crate::inputs::{check_dt, resample_linear, SampledInputs};
use crate::integration::{IntegrationOptions, Integrator};
use crate::interconnect::{Disturbance, Loop};
use crate::matvec::matvec;
use crate::mr_damper::MrDamper;
use crate::ode::{dopri45_detailed, Dopri45Options, OdeFailure, OdeStats, Rhs};
use crate::rates::Rates;
use crate::rosenbrock::{rosenbrock_detailed, RosenbrockOptions};
use crate::{Histories, IntegrationFailure, SimError};
use plumb_dense::mul;

/// What produces the force of one control channel.
#[derive(Debug, Clone, PartialEq)]
pub enum Device {
    /// An actuator following the controller's desired force through `model`, the command
    /// clipped to `+-capacity` (control units; `None` = unlimited).
    Actuator {
        model: ActuatorModel,
        capacity: Option<f64>,
    },
    /// A semi-active MR damper across the channel's story, its voltage set by the
    /// clipped-optimal law from the desired force. The accumulator preload `k1 x0` is removed
    /// (the damper is installed with the building at rest), so the applied force is
    /// `-(F + k1 x0) / unit_newtons`.
    MrDamper(MrDamper),
    /// The ideal variable damper of [`crate::ForceLaw::ClippedOptimal`]: the desired force
    /// (clipped to `+-max_force`, control units) when it opposes the relative velocity, else 0.
    IdealDamper { max_force: f64 },
}

impl Device {
    /// An unlimited ideal actuator (the linear loop).
    pub fn ideal() -> Self {
        Self::Actuator {
            model: ActuatorModel::Ideal,
            capacity: None,
        }
    }

    /// The model's name in outputs: `ideal`, `first_order`, `hydraulic`, `hydraulic_linear`,
    /// `mr_damper`, `ideal_damper`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Actuator { model, .. } => model.name(),
            Self::MrDamper(_) => "mr_damper",
            Self::IdealDamper { .. } => "ideal_damper",
        }
    }

    /// The force capacity in control units (the actuator's capacity, the ideal damper's
    /// largest force), if bounded by one.
    pub fn capacity(&self) -> Option<f64> {
        match self {
            Self::Actuator { capacity, .. } => *capacity,
            Self::MrDamper(_) => None,
            Self::IdealDamper { max_force } => Some(*max_force),
        }
    }

    fn nstates(&self) -> usize {
        match self {
            Self::Actuator { model, .. } => model.nstates(),
            Self::MrDamper(_) => 3,
            Self::IdealDamper { .. } => 0,
        }
    }

    fn needs_kinematics(&self) -> bool {
        match self {
            Self::Actuator { model, .. } => model.needs_velocity(),
            Self::MrDamper(_) | Self::IdealDamper { .. } => true,
        }
    }

    /// The applied force is a function of the desired force at the same instant.
    fn is_algebraic(&self) -> bool {
        matches!(
            self,
            Self::Actuator {
                model: ActuatorModel::Ideal,
                ..
            } | Self::IdealDamper { .. }
        )
    }

    fn validate(&self, channel: usize) -> Result<(), SimError> {
        let cap_ok = |c: f64| c.is_finite() && c > 0.0;
        match self {
            Self::Actuator { model, capacity } => {
                if let Some(c) = capacity {
                    if !cap_ok(*c) {
                        return Err(SimError::InvalidOption {
                            what: "actuator capacity",
                            detail: format!("channel {channel}: {c} is not finite and positive"),
                        });
                    }
                }
                model.validate()
            }
            Self::MrDamper(d) => d.validate(),
            Self::IdealDamper { max_force } => {
                if cap_ok(*max_force) {
                    Ok(())
                } else {
                    Err(SimError::InvalidOption {
                        what: "ideal damper max_force",
                        detail: format!(
                            "channel {channel}: {max_force} is not finite and positive"
                        ),
                    })
                }
            }
        }
    }

    fn state_names(&self, name: &str) -> Vec<String> {
        match self {
            Self::Actuator { model, .. } => model.state_names(name),
            Self::MrDamper(_) => vec![
                format!("{name} MR internal displacement y"),
                format!("{name} MR Bouc-Wen z"),
                format!("{name} MR voltage"),
            ],
            Self::IdealDamper { .. } => Vec::new(),
        }
    }
}

/// Under [`Integrator::Auto`], DP45 hands over to the Rosenbrock method when it is stiff and
/// needs more steps than this per output sample: measured on the seed loop (54 s of El
/// Centro, 5372 samples), DP45 costs about a third of a Rosenbrock step and the Rosenbrock
/// method takes 14 to 40 steps per sample, so DP45 is the faster up to some 60 steps per
/// sample.
const AUTO_STEPS_PER_SAMPLE: usize = 60;

/// Options of [`EvaluationLoop::simulate`]: the run's name, the integrator and the options
/// every integrated loop shares ([`IntegrationOptions`], as `NonlinearOptions`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct EvaluationOptions {
    /// The run's name in errors (e.g. `"hinf-sync / elcentro x2"`; default `"run"`).
    pub label: String,
    /// The integrator (default [`Integrator::Auto`]).
    pub integrator: Integrator,
    /// Tolerances, output grid, window, initial state, step budget, divergence bound and
    /// whether the measurements are recorded (defaults: [`IntegrationOptions::default`]).
    pub integration: IntegrationOptions,
}

impl Default for EvaluationOptions {
    fn default() -> Self {
        Self {
            label: "run".into(),
            integrator: Integrator::Auto,
            integration: IntegrationOptions::default(),
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl EvaluationOptions {
    /// Sets [`label`](Self::label).
    #[must_use]
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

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

    /// Sets [`integrator`](Self::integrator).
    #[must_use]
    pub fn with_integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// Sets [`integration`](Self::integration)'s
    /// [`record_measurements`](IntegrationOptions::record_measurements).
    #[must_use]
    pub fn with_record_measurements(mut self, record: bool) -> Self {
        self.integration.record_measurements = record;
        self
    }

    /// Sets [`integration`](Self::integration).
    #[must_use]
    pub fn with_integration(mut self, integration: IntegrationOptions) -> Self {
        self.integration = integration;
        self
    }
}

/// Result of an evaluation run.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationRun {
    /// Physical outputs (their forces the devices' actual, applied forces), applied controls
    /// (the plant's control names), desired controls (`"<name> desired"`: the controller's
    /// output, held between the samples of a digital controller), each MR damper's filtered
    /// and commanded voltage (`"<name> voltage"`, `"<name> command voltage"`, V), each
    /// yielding story's restoring force and dissipated hysteretic energy (`shear_story<j>`,
    /// N; `hysteretic_energy_story<j>`, J), the rates of [`EvaluationLoop::with_rates`], and
    /// with [`IntegrationOptions::record_measurements`] the measurements y (the plant's
    /// measurement names). `final_state` is the whole state `[x; xk; device states; story
    /// states]` (a digital controller's xk after its last update).
    pub histories: Histories,
    /// Work counters of the integrator that produced the result.
    pub stats: OdeStats,
    /// The integrator that produced the result (never [`Integrator::Auto`]).
    pub integrator: Integrator,
    /// The device model of each channel ([`Device::name`]).
    pub devices: Vec<&'static str>,
    /// The force capacity of each channel in N ([`Device::capacity`] times the newtons per
    /// control unit; `None` where unbounded): summary.json's `actuator_capacity_N`.
    pub capacities_n: Vec<Option<f64>>,
    /// Dissipated hysteretic energy per story at the end (J); empty without yielding stories.
    pub hysteretic_energy: Vec<f64>,
}

impl EvaluationRun {
    /// Residual drift of each named drift signal (plumb-structure names them
    /// `drift_story<j>`): its mean over the last `window` seconds ([`residual_drift`]).
    /// Errors if a signal is missing.
    pub fn residual_drift<S: AsRef<str>>(
        &self,
        drift_signals: &[S],
        window: f64,
    ) -> Result<Vec<f64>, SimError> {
        drift_signals
            .iter()
            .map(|name| {
                let d = self.histories.signal(name.as_ref())?;
                Ok(residual_drift(&self.histories.t, d, window))
            })
            .collect()
    }
}

/// A column-major contiguous copy of a stack of matrices with `cols` columns.
fn pack(blocks: &[&Mat<f64>], cols: usize) -> Vec<f64> {
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = vec![0.0; rows * cols];
    for j in 0..cols {
        let mut r0 = 0;
        for b in blocks {
            for i in 0..b.nrows() {
                out[j * rows + r0 + i] = b[(i, j)];
            }
            r0 += b.nrows();
        }
    }
    out
}

/// Plant + controller + devices (+ yielding stories), integrated with DP45.
#[derive(Debug, Clone)]
pub struct EvaluationLoop {
    lp: Loop,
    devices: Vec<Device>,
    /// The MR dampers as applied (preload removed), by channel.
    dampers: Vec<Option<MrDamper>>,
    unit_newtons: f64,
    kin_disp: Option<Mat<f64>>,
    kin_vel: Option<Mat<f64>>,
    stories: Option<HystereticStories>,
    state_names: Vec<String>,
    control_unit: String,
    /// Offsets of each channel's device states within the device block.
    offsets: Vec<usize>,
    nd: usize,
    /// When every algebraic channel is an unlimited ideal actuator and `Dk D22 != 0`: those
    /// channels and `(I - (Dk D22)_aa)^-1`, so the loop is solved exactly, not iterated.
    linear_loop: Option<(Vec<usize>, Mat<f64>)>,
    /// A digital controller in place of the continuous one (then `lp.k` is a zero gain).
    digital: Option<DigitalController>,
    /// Recorded rates `map x'` of the plant state: (map, names, units).
    rates: Option<Rates>,
}

impl EvaluationLoop {
    /// Closes `plant` (last `nmeas` outputs y, last `ncon` inputs u) with `controller` (`None`:
    /// no controller, every desired force zero) through `devices` (one per control), with the
    /// physical outputs `physical` (inputs `[ground acceleration; u]`, the plant's state), as
    /// [`crate::ClosedLoop::new`].
    pub fn new(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: Option<&StateSpace>,
        devices: Vec<Device>,
    ) -> Result<Self, SimError> {
        let lp = Loop::new(plant, nmeas, ncon, physical, controller, 0)?;
        let nu = lp.p.nu();
        if devices.len() != nu {
            return Err(SimError::InvalidOption {
                what: "devices",
                detail: format!("{} devices for {nu} controls", devices.len()),
            });
        }
        for (j, d) in devices.iter().enumerate() {
            d.validate(j)?;
        }
        let mut offsets = Vec::with_capacity(nu);
        let mut nd = 0;
        for d in &devices {
            offsets.push(nd);
            nd += d.nstates();
        }
        let dampers = devices
            .iter()
            .map(|d| match d {
                Device::MrDamper(m) => Some(MrDamper {
                    x0: 0.0,
                    ..m.clone()
                }),
                _ => None,
            })
            .collect();
        let state_names = (1..=lp.nx()).map(|i| format!("x{i}")).collect();
        let alg: Vec<usize> = (0..nu).filter(|&j| devices[j].is_algebraic()).collect();
        let dkd22 = mul(lp.k.d.as_ref(), lp.p.d22.as_ref(), Par::Seq);
        let unlimited = |d: &Device| {
            matches!(
                d,
                Device::Actuator {
                    model: ActuatorModel::Ideal,
                    capacity: None
                }
            )
        };
        let coupled = alg.iter().any(|&j| (0..nu).any(|i| dkd22[(i, j)] != 0.0));
        let linear_loop = if coupled && alg.iter().all(|&j| unlimited(&devices[j])) {
            // (Dk D22)_aa = Dk[a, :] D22[:, a]
            let dk_a = Mat::from_fn(alg.len(), lp.k.d.ncols(), |r, c| lp.k.d[(alg[r], c)]);
            let d22_a = Mat::from_fn(lp.p.d22.nrows(), alg.len(), |r, c| lp.p.d22[(r, alg[c])]);
            Some((alg, loop_inverse(&dk_a, &d22_a)?))
        } else {
            None
        };
        Ok(Self {
            lp,
            devices,
            dampers,
            unit_newtons: 1.0,
            kin_disp: None,
            kin_vel: None,
            stories: None,
            state_names,
            control_unit: String::new(),
            offsets,
            nd,
            linear_loop,
            digital: None,
            rates: None,
        })
    }

    /// Closes `plant` with the digital controller `controller` through `devices`, as
    /// [`EvaluationLoop::new`]: the controller reads the measurements at its sample instants
    /// `t0 + k T` (`t0` the start of the run), `y_k = C2 x + D21 w + D22 u + Dy_r r` with the
    /// forces applied just before the instant, updates its state, and its output, delayed by
    /// `delay_samples`, is the desired force held until the next instant (zero before the
    /// first one arrives), as plumb-sim's [`crate::SampledLoop`] runs it. The continuous part
    /// (plant, devices, stories) is integrated between the instants, each a breakpoint where
    /// the integrator restarts. The sample time and the output step `dt / refine` must be
    /// integer multiples of one another (outputs at `min(T, dt / refine)`).
    pub fn digital(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: &DigitalController,
        devices: Vec<Device>,
    ) -> Result<Self, SimError> {
        check_dt(controller.sample_time_s, "controller sample_time_s")?;
        // The loop's checks of the controller's shapes and finiteness, on its matrices.
        let shape = StateSpace::new(
            controller.a.clone(),
            controller.b.clone(),
            controller.c.clone(),
            controller.d.clone(),
        )?;
        Loop::new(plant, nmeas, ncon, physical, Some(&shape), 0)?;
        let mut lp = Self::new(plant, nmeas, ncon, physical, None, devices)?;
        lp.digital = Some(controller.clone());
        Ok(lp)
    }

    /// Records the rates `map x'` (`map`: one row per rate over the plant state, e.g.
    /// plumb-structure's story drifts, whose rates are the drift rates) named `names`, in
    /// `unit`, beside the outputs; `x'` is the plant's state derivative with every input
    /// acting (the exogenous inputs on the displacement rows, as the seed's f, included).
    pub fn with_rates(
        mut self,
        map: Mat<f64>,
        names: Vec<String>,
        unit: &str,
    ) -> Result<Self, SimError> {
        self.rates = Some(Rates::new(map, names, unit, self.lp.nx())?);
        Ok(self)
    }

    /// The digital controller, if the loop has one.
    pub fn digital_controller(&self) -> Option<&DigitalController> {
        self.digital.as_ref()
    }

    /// Newtons per control unit (default 1), for the devices whose models are in newtons
    /// (hydraulic actuators, MR dampers).
    pub fn with_unit_newtons(mut self, unit_newtons: f64) -> Result<Self, SimError> {
        if !(unit_newtons.is_finite() && unit_newtons > 0.0) {
            return Err(SimError::InvalidOption {
                what: "unit_newtons",
                detail: format!("{unit_newtons} must be finite and positive"),
            });
        }
        self.unit_newtons = unit_newtons;
        Ok(self)
    }

    /// The relative displacement and velocity across each device from the plant state
    /// (ncon x nstates each; for inter-story devices [`crate::inter_story_drift`] and
    /// [`crate::inter_story_velocity`]): `d = displacement x`, `d' = velocity x +
    /// displacement B1 w` (the second term is the derivative's part of inputs that enter the
    /// displacement rows, as the seed's f does; zero for ground motion). Needed by hydraulic
    /// actuators and dampers.
    pub fn with_kinematics(
        mut self,
        displacement: Mat<f64>,
        velocity: Mat<f64>,
    ) -> Result<Self, SimError> {
        let (nu, nx) = (self.lp.p.nu(), self.lp.nx());
        for (what, m) in [("displacement", &displacement), ("velocity", &velocity)] {
            if m.nrows() != nu || m.ncols() != nx {
                return Err(SimError::InvalidOption {
                    what: "device kinematics",
                    detail: format!(
                        "{what} map is {}x{}, expected ncon x nstates = {nu}x{nx}",
                        m.nrows(),
                        m.ncols()
                    ),
                });
            }
        }
        self.kin_disp = Some(displacement);
        self.kin_vel = Some(velocity);
        Ok(self)
    }

    /// Yielding stories: the evaluation model's restoring forces are Bouc-Wen hysteretic.
    pub fn with_stories(mut self, stories: HystereticStories) -> Result<Self, SimError> {
        stories.validate(self.lp.nx(), self.lp.p.ny(), self.lp.phys_names.len())?;
        self.stories = Some(stories);
        Ok(self)
    }

    /// Names of the plant's states, for error messages (default `x1`, `x2`, ...).
    pub fn with_state_names(mut self, names: Vec<String>) -> Result<Self, SimError> {
        if names.len() != self.lp.nx() {
            return Err(SimError::InvalidOption {
                what: "state names",
                detail: format!("{} names for {} plant states", names.len(), self.lp.nx()),
            });
        }
        self.state_names = names;
        Ok(self)
    }

    /// Sets the unit of the controls (e.g. "MN").
    pub fn with_control_unit(mut self, unit: &str) -> Self {
        self.control_unit = unit.to_string();
        self
    }

    /// The device of each channel.
    pub fn devices(&self) -> &[Device] {
        &self.devices
    }

    fn ns(&self) -> usize {
        self.stories.as_ref().map_or(0, HystereticStories::nstories)
    }

    /// Number of integrated states, `[x; xk; device states; story states]` (a digital
    /// controller's state is updated at its instants, not integrated, and not counted here).
    pub fn nstates(&self) -> usize {
        self.lp.nx() + self.lp.nk() + self.nd + 2 * self.ns()
    }

    /// Names of all states, in the order of the state vector.
    pub fn all_state_names(&self) -> Vec<String> {
        let mut names = self.state_names.clone();
        names.extend((1..=self.lp.nk()).map(|i| format!("controller x{i}")));
        for (d, u) in self.devices.iter().zip(&self.lp.u_names) {
            names.extend(d.state_names(u));
        }
        for j in 1..=self.ns() {
            names.push(format!("story {j} Bouc-Wen z"));
        }
        for j in 1..=self.ns() {
            names.push(format!("story {j} hysteretic energy / (k d_y^2)"));
        }
        names
    }

    fn check(&self) -> Result<(), SimError> {
        let needs = self.devices.iter().any(Device::needs_kinematics);
        if needs && self.kin_vel.is_none() {
            let j = self
                .devices
                .iter()
                .position(Device::needs_kinematics)
                .unwrap_or(0);
            return Err(SimError::InvalidOption {
                what: "device kinematics",
                detail: format!(
                    "channel {j} ({}) needs the displacement and velocity across it (with_kinematics)",
                    self.devices[j].name()
                ),
            });
        }
        Ok(())
    }

    /// Simulates under `excitation`; outputs at the excitation's samples (or `dt / refine`).
    pub fn simulate(
        &self,
        excitation: &Disturbance,
        opts: &EvaluationOptions,
    ) -> Result<EvaluationRun, SimError> {
        self.check()?;
        let (w_win, k0, k1) = windowed_w(&self.lp, excitation, opts.integration.window)?;
        let dt = excitation.dt;
        // A digital controller's instants fall on the output grid: `every` output steps per
        // sample, the grid refined when the controller samples faster than it.
        let (factor, every) = match &self.digital {
            None => (opts.integration.refine.max(1), 1),
            Some(k) => digital_grid(k.sample_time_s, dt, opts.integration.refine.max(1))?,
        };
        let t0 = k0 as f64 * dt;
        let n_out = (k1 - k0) * factor + 1;
        let dt_out = dt / factor as f64;
        let t_out: Vec<f64> = (0..n_out).map(|k| t0 + k as f64 * dt_out).collect();
        // Inputs linear between the original samples; read at the output step so that
        // semi-active decisions fall on every output sample.
        let w_out: Vec<Vec<f64>> = w_win.iter().map(|c| resample_linear(c, factor)).collect();
        let inputs = SampledInputs::new(&w_out, dt_out, t0)?;

        let (nx, nk) = (self.lp.nx(), self.lp.nk());
        let n = self.nstates();
        let mut z0 = vec![0.0; n];
        if let Some(x) = loop_x0(&self.lp, opts.integration.x0.as_deref())? {
            z0[..nx + nk].copy_from_slice(&x);
        }
        let bound = match opts.integration.divergence_bound {
            Some(b) => b,
            None => default_divergence_bound(&self.lp, &w_win, &z0, (k1 - k0) as f64 * dt),
        };

        let nu = self.lp.p.nu();
        let np = self.lp.phys_names.len();
        let nmr = self.dampers.iter().filter(|d| d.is_some()).count();
        let ns = self.ns();
        let nr = self.rates.as_ref().map_or(0, |r| r.names.len());
        let ny = if opts.integration.record_measurements {
            self.lp.p.ny()
        } else {
            0
        };
        let nsig = np + 2 * nu + 2 * nmr + 2 * ns + nr + ny;
        let mut signals: Vec<Vec<f64>> = (0..nsig).map(|_| vec![0.0; n_out]).collect();
        let rate_map = self.rates.as_ref().map(|r| pack(&[&r.map], nx));
        let mut rate = vec![0.0; nr];
        let nkd = self.digital.as_ref().map_or(0, DigitalController::nstates);
        let mut final_xk = vec![0.0; nkd];
        let dopts = Dopri45Options {
            rtol: opts.integration.rtol,
            atol: opts.integration.atol,
            max_steps: opts.integration.max_steps,
            divergence_bound: Some(bound),
            ..Default::default()
        };
        let ropts = RosenbrockOptions {
            rtol: opts.integration.rtol,
            atol: opts.integration.atol,
            max_steps: opts.integration.max_steps,
            divergence_bound: Some(bound),
            ..Default::default()
        };
        let mut wk = vec![0.0; w_out.len()];
        let mut phys = vec![0.0; np];
        let mut final_state = z0.clone();
        let mut observe = |r: &mut EvalRhs, k: usize, t: f64, z: &[f64]| {
            // The integrators end their steps on every output time but call no breakpoint at
            // the last: a digital controller's instant there is taken here (a no-op elsewhere).
            r.digital_instant(t, z);
            for (o, c) in wk.iter_mut().zip(&w_out) {
                *o = c[k];
            }
            r.forces(z, &wk);
            r.physical(z, &wk, &mut phys);
            for i in 0..np {
                signals[i][k] = phys[i];
            }
            for j in 0..nu {
                signals[np + j][k] = r.u[j];
                signals[np + nu + j][k] = r.ud[j];
            }
            let mut m = 0;
            for (j, d) in self.dampers.iter().enumerate() {
                if d.is_some() {
                    signals[np + 2 * nu + 2 * m][k] = z[nx + nk + self.offsets[j] + 2];
                    signals[np + 2 * nu + 2 * m + 1][k] = r.cmd[j];
                    m += 1;
                }
            }
            if let Some(st) = &self.stories {
                let base = nx + nk + self.nd;
                for (j, s) in st.stories.iter().enumerate() {
                    signals[np + 2 * nu + 2 * nmr + j][k] = s.force(r.drift[j], z[base + j]);
                    signals[np + 2 * nu + 2 * nmr + ns + j][k] =
                        z[base + ns + j] * s.stiffness * s.yield_drift * s.yield_drift;
                }
            }
            let o = np + 2 * nu + 2 * nmr + 2 * ns;
            if let Some(m) = &rate_map {
                r.plant_rate();
                matvec(&mut rate, m, &r.xdot);
                for (i, v) in rate.iter().enumerate() {
                    signals[o + i][k] = *v;
                }
            }
            for i in 0..ny {
                signals[o + nr + i][k] = r.y[i];
            }
            if k + 1 == n_out {
                final_state.copy_from_slice(z);
                final_xk.copy_from_slice(&r.xk_d);
            }
        };
        let mut used = match opts.integrator {
            Integrator::Auto => Integrator::Dopri45,
            i => i,
        };
        let mut rhs = EvalRhs::new(self, inputs.clone(), every, &z0);
        let mut result = match used {
            Integrator::Rosenbrock => {
                rosenbrock_detailed(&mut rhs, &z0, &t_out, &ropts, &mut observe)
            }
            _ => {
                // Under Auto, DP45 gives up once it is stiff and needs more than
                // AUTO_STEPS_PER_SAMPLE steps per output sample.
                let abort = (opts.integrator == Integrator::Auto).then_some(AUTO_STEPS_PER_SAMPLE);
                dopri45_detailed(&mut rhs, &z0, &t_out, &dopts, abort, &mut observe)
            }
        };
        if opts.integrator == Integrator::Auto {
            if let Err(f) = &result {
                if f.stiff && matches!(f.error, SimError::MaxSteps { .. }) {
                    used = Integrator::Rosenbrock;
                    rhs = EvalRhs::new(self, inputs, every, &z0);
                    result = rosenbrock_detailed(&mut rhs, &z0, &t_out, &ropts, &mut observe);
                }
            }
        }
        let stats = match result {
            Ok(s) => s,
            Err(f) => return Err(self.integration_error(&opts.label, f)),
        };
        if let Some(e) = rhs.failure.take() {
            return Err(match e {
                SimError::AlgebraicLoop { detail } => SimError::AlgebraicLoop {
                    detail: format!("run '{}': {detail}", opts.label),
                },
                e => e,
            });
        }
        // No NaN in an output: name the first non-finite signal.
        let mut names = self.lp.phys_names.clone();
        names.extend(self.lp.u_names.iter().cloned());
        names.extend(self.lp.u_names.iter().map(|n| format!("{n} desired")));
        for (d, u) in self.dampers.iter().zip(&self.lp.u_names) {
            if d.is_some() {
                names.push(format!("{u} voltage"));
                names.push(format!("{u} command voltage"));
            }
        }
        names.extend((1..=ns).map(|j| format!("shear_story{j}")));
        names.extend((1..=ns).map(|j| format!("hysteretic_energy_story{j}")));
        if let Some(r) = &self.rates {
            names.extend(r.names.iter().cloned());
        }
        names.extend(self.lp.y_names.iter().take(ny).cloned());
        for (i, s) in signals.iter().enumerate() {
            if let Some(k) = s.iter().position(|v| !v.is_finite()) {
                return Err(SimError::Integration {
                    run: opts.label.clone(),
                    failure: IntegrationFailure::NonFiniteOutput,
                    time: t_out[k],
                    state: names[i].clone(),
                    value: s[k],
                    detail: "an output is not finite although the state stayed bounded".into(),
                });
            }
        }
        let mut units = self.lp.phys_units.clone();
        units.extend(std::iter::repeat_n(self.control_unit.clone(), 2 * nu));
        units.extend(std::iter::repeat_n("V".to_string(), 2 * nmr));
        units.extend(std::iter::repeat_n("N".to_string(), ns));
        units.extend(std::iter::repeat_n("J".to_string(), ns));
        if let Some(r) = &self.rates {
            units.extend(r.units.iter().cloned());
        }
        units.extend(std::iter::repeat_n(String::new(), ny));
        // A digital controller's state, after its last update, in the place of the
        // continuous controller's: [x; xk; device states; story states].
        if nkd > 0 {
            final_state.splice(nx..nx, final_xk);
        }
        let hysteretic_energy = (0..ns)
            .map(|j| signals[np + 2 * nu + 2 * nmr + ns + j][n_out - 1])
            .collect();
        Ok(EvaluationRun {
            histories: Histories {
                t: t_out,
                names,
                units,
                signals,
                final_state,
                report: None,
            },
            stats,
            integrator: used,
            devices: self.devices.iter().map(Device::name).collect(),
            capacities_n: self
                .devices
                .iter()
                .map(|d| d.capacity().map(|c| c * self.unit_newtons))
                .collect(),
            hysteretic_energy,
        })
    }

    fn integration_error(&self, label: &str, f: OdeFailure) -> SimError {
        let names = self.all_state_names();
        let (state, value) = match f.component {
            Some(i) if i < names.len() => (
                names[i].clone(),
                f.state.get(i).copied().unwrap_or(f64::NAN),
            ),
            _ => ("(none)".to_string(), f64::NAN),
        };
        let stiff_hint = "the explicit DP45 is at its stability limit: a device or controller pole is too fast for the tolerance (loosen rtol/atol, slow the device, or back the controller off)";
        match f.error {
            SimError::Diverged { time, norm, bound } => SimError::Integration {
                run: label.to_string(),
                failure: IntegrationFailure::Diverged,
                time,
                state,
                value,
                detail: format!("state infinity-norm {norm:e} exceeds the bound {bound:e}"),
            },
            SimError::StepSizeUnderflow {
                time,
                step,
                rtol,
                atol,
            } => {
                SimError::Integration {
                    run: label.to_string(),
                    failure: if f.stiff {
                        IntegrationFailure::Stiff
                    } else {
                        IntegrationFailure::StepSizeUnderflow
                    },
                    time,
                    state,
                    value,
                    detail: if f.stiff {
                        format!("h = {step:e} cannot meet rtol = {rtol:e}, atol = {atol:e}; {stiff_hint}")
                    } else {
                        format!("h = {step:e} cannot meet rtol = {rtol:e}, atol = {atol:e} (a discontinuity or a finite-time blow-up)")
                    },
                }
            }
            SimError::MaxSteps { time, max_steps } => SimError::Integration {
                run: label.to_string(),
                failure: if f.stiff {
                    IntegrationFailure::Stiff
                } else {
                    IntegrationFailure::MaxSteps
                },
                time,
                state,
                value,
                detail: if f.stiff {
                    format!("{max_steps} steps used; {stiff_hint}")
                } else {
                    format!("{max_steps} steps used")
                },
            },
            e => e,
        }
    }
}

/// The default divergence bound of the nonlinear loops: `1e6 (|x0| + T |[B1; Bk D21]|_inf
/// max|w|)`, infinite for a loop at rest without input.
pub(crate) fn default_divergence_bound(lp: &Loop, w: &[Vec<f64>], x0: &[f64], tspan: f64) -> f64 {
    let (nx, nk) = (lp.nx(), lp.nk());
    let bk_d21 = mul(lp.k.b.as_ref(), lp.p.d21.as_ref(), Par::Seq);
    let row_sum = |m: &Mat<f64>, i: usize| (0..m.ncols()).map(|j| m[(i, j)].abs()).sum::<f64>();
    let bnorm = (0..nx)
        .map(|i| row_sum(&lp.p.b1, i))
        .chain((0..nk).map(|i| row_sum(&bk_d21, i)))
        .fold(0.0, f64::max);
    let wmax = w.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
    let x0n = x0.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let r = x0n + tspan * bnorm * wmax;
    if r == 0.0 {
        f64::INFINITY
    } else {
        1e6 * r
    }
}

/// Packed loop matrices and work buffers of one evaluation run.
struct EvalRhs<'a> {
    cl: &'a EvaluationLoop,
    inputs: SampledInputs,
    /// `[C2; A; drift; K_disp; K_vel]` (rows) x nx.
    gx: Vec<f64>,
    /// The stories' drift map (ns x nx): `d' = drift x'`.
    gd: Vec<f64>,
    /// `K_disp B1` (nkin x nw): the inputs' part of the relative velocity across devices.
    gkw: Vec<f64>,
    /// `[D21; B1]` x nw, `[D22; B2]` x nu, `[Dy_r; B_r]` x ns.
    gw: Vec<f64>,
    gu: Vec<f64>,
    gr: Vec<f64>,
    /// `[Ck; Ak]` x nk, `[Dk; Bk]` x ny.
    gk: Vec<f64>,
    gy: Vec<f64>,
    /// Dk D22 (nu x nu) when non-zero and some channel is algebraic.
    dkd22: Option<Vec<f64>>,
    /// Physical outputs `[Cp | Df | Dp_r]`.
    cp: Vec<f64>,
    df: Vec<f64>,
    dpr: Vec<f64>,
    w: Vec<f64>,
    ox: Vec<f64>,
    ow: Vec<f64>,
    ou: Vec<f64>,
    or: Vec<f64>,
    ok: Vec<f64>,
    oy: Vec<f64>,
    y0: Vec<f64>,
    y: Vec<f64>,
    base: Vec<f64>,
    u: Vec<f64>,
    ud: Vec<f64>,
    old: Vec<f64>,
    tmp: Vec<f64>,
    r: Vec<f64>,
    drift: Vec<f64>,
    drift_rate: Vec<f64>,
    okw: Vec<f64>,
    kd: Vec<f64>,
    kv: Vec<f64>,
    /// Per channel: the MR damper's command voltage, or the ideal damper's on flag (1 / 0).
    cmd: Vec<f64>,
    algebraic: Vec<bool>,
    failure: Option<SimError>,
    /// The plant's state derivative at the last [`EvalRhs::plant_rate`].
    xdot: Vec<f64>,
    /// A digital controller's desired forces held until its next instant (zero without one),
    /// its state, its outputs computed but not yet applied (the delay), `[Cd Dd; Ad Bd]` on
    /// `[xk; y]`, and its instants: every `every` output steps, the next at step
    /// `next_sample`.
    held: Vec<f64>,
    xk_d: Vec<f64>,
    queue: VecDeque<Vec<f64>>,
    gkd: Vec<f64>,
    kd_in: Vec<f64>,
    kd_out: Vec<f64>,
    every: usize,
    next_sample: usize,
}

/// The output grid of a digital controller of sample time `t` on an excitation of step `dt`
/// read at `dt / refine`: `(refine', every)` with the controller's instants every `every`
/// steps of `dt / refine'` (the grid refined to the sample time when that is shorter).
fn digital_grid(t: f64, dt: f64, refine: usize) -> Result<(usize, usize), SimError> {
    let h = dt / refine as f64;
    let integer = |x: f64| {
        let n = x.round();
        (n >= 1.0 && (x - n).abs() <= RATIO_TOL * x).then_some(n as usize)
    };
    if let Some(r) = integer(t / h) {
        return Ok((refine, r));
    }
    if let Some(m) = integer(h / t) {
        return Ok((refine * m, 1));
    }
    Err(SimError::InvalidOption {
        what: "sample_time_s",
        detail: format!(
            "the controller's sample time {t} s and the output step {h} s must be integer multiples of one another"
        ),
    })
}

/// Relative tolerance of the integer ratio between a sample time and the output step.
const RATIO_TOL: f64 = 1e-9;

impl<'a> EvalRhs<'a> {
    /// The work space of a run from state `z0` at the inputs' start; a digital controller's
    /// instants every `every` input steps, its first update taken at the start.
    fn new(cl: &'a EvaluationLoop, inputs: SampledInputs, every: usize, z0: &[f64]) -> Self {
        let lp = &cl.lp;
        let (p, k) = (&lp.p, &lp.k);
        let (nx, nu, ny, nw) = (lp.nx(), p.nu(), p.ny(), p.nw());
        let nk = lp.nk();
        let ns = cl.ns();
        let zero = |r: usize, c: usize| Mat::<f64>::zeros(r, c);
        let (sd, sbi, syi, spi) = match &cl.stories {
            Some(s) => (
                s.drift.clone(),
                s.state_input.clone(),
                s.measurement_input.clone(),
                s.physical_input.clone(),
            ),
            None => (
                zero(0, nx),
                zero(nx, 0),
                zero(ny, 0),
                zero(lp.phys_names.len(), 0),
            ),
        };
        let (kdm, kvm) = match (&cl.kin_disp, &cl.kin_vel) {
            (Some(d), Some(v)) => (d.clone(), v.clone()),
            _ => (zero(0, nx), zero(0, nx)),
        };
        let nkin = kdm.nrows();
        let gx = pack(&[&p.c2, &p.a, &sd, &kdm, &kvm], nx);
        let gd = pack(&[&sd], nx);
        let gkw = pack(&[&mul(kdm.as_ref(), p.b1.as_ref(), Par::Seq)], nw);
        let gw = pack(&[&p.d21, &p.b1], nw);
        let gu = pack(&[&p.d22, &p.b2], nu);
        let gr = pack(&[&syi, &sbi], ns);
        let gk = pack(&[&k.c, &k.a], nk);
        let gy = pack(&[&k.d, &k.b], ny);
        let algebraic: Vec<bool> = cl.devices.iter().map(Device::is_algebraic).collect();
        let dkd22m = mul(k.d.as_ref(), p.d22.as_ref(), Par::Seq);
        let nonzero = (0..nu).any(|j| (0..nu).any(|i| dkd22m[(i, j)] != 0.0));
        let dkd22 = (nonzero && algebraic.iter().any(|&a| a)).then(|| pack(&[&dkd22m], nu));
        let df = pack(&[&lp.d_force], nu);
        let cp = pack(&[&lp.c_phys], nx);
        let dpr = pack(&[&spi], ns);
        let rows_x = ny + nx + ns + 2 * nkin;
        let (nkd, delay) = cl
            .digital
            .as_ref()
            .map_or((0, 0), |d| (d.nstates(), d.delay_samples));
        let gkd = match &cl.digital {
            Some(d) => {
                let m = Mat::from_fn(nu + nkd, nkd + ny, |i, j| match (i < nu, j < nkd) {
                    (true, true) => d.c[(i, j)],
                    (true, false) => d.d[(i, j - nkd)],
                    (false, true) => d.a[(i - nu, j)],
                    (false, false) => d.b[(i - nu, j - nkd)],
                });
                pack(&[&m], nkd + ny)
            }
            None => Vec::new(),
        };
        let mut s = Self {
            cl,
            w: vec![0.0; inputs.nchannels()],
            inputs,
            gx,
            gd,
            gkw,
            gw,
            gu,
            gr,
            gk,
            gy,
            dkd22,
            cp,
            df,
            dpr,
            ox: vec![0.0; rows_x],
            ow: vec![0.0; ny + nx],
            ou: vec![0.0; ny + nx],
            or: vec![0.0; ny + nx],
            ok: vec![0.0; nu + nk],
            oy: vec![0.0; nu + nk],
            y0: vec![0.0; ny],
            y: vec![0.0; ny],
            base: vec![0.0; nu],
            u: vec![0.0; nu],
            ud: vec![0.0; nu],
            old: vec![0.0; nu],
            tmp: vec![0.0; ny.max(nu)],
            r: vec![0.0; ns],
            drift: vec![0.0; ns],
            drift_rate: vec![0.0; ns],
            okw: vec![0.0; nkin],
            kd: vec![0.0; nkin],
            kv: vec![0.0; nkin],
            cmd: vec![0.0; nu],
            algebraic,
            failure: None,
            xdot: vec![0.0; nx],
            held: vec![0.0; nu],
            xk_d: vec![0.0; nkd],
            queue: (0..delay).map(|_| vec![0.0; nu]).collect(),
            gkd,
            kd_in: vec![0.0; nkd + ny],
            kd_out: vec![0.0; nu + nkd],
            every: every.max(1),
            next_sample: 0,
        };
        if cl.digital.is_some() {
            // The first reading, at the start, before the first output is observed.
            let t0 = s.inputs.t0();
            s.breakpoint(t0, z0);
        }
        s
    }

    /// The plant's state derivative `x' = A x + B1 w + B2 u + B_r r` into `xdot`, from the
    /// signals of the last [`EvalRhs::forces`].
    fn plant_rate(&mut self) {
        let (nx, ny) = (self.cl.lp.nx(), self.cl.lp.p.ny());
        let ns = self.cl.ns();
        for i in 0..nx {
            self.xdot[i] = self.ox[ny + i]
                + self.ow[ny + i]
                + self.ou[ny + i]
                + if ns > 0 { self.or[ny + i] } else { 0.0 };
        }
    }

    /// A digital controller's instant, if `t` is one not yet taken (the outputs and the
    /// breakpoints are the steps of the output grid, the instants every `every` of them):
    /// [`EvalRhs::sample`]. Whether it was one.
    fn digital_instant(&mut self, t: f64, z: &[f64]) -> bool {
        if self.cl.digital.is_none() {
            return false;
        }
        let j = ((t - self.inputs.t0()) / self.inputs.dt()).round();
        if !(j >= 0.0) {
            return false;
        }
        let j = j as usize;
        if j < self.next_sample || j % self.every.max(1) != 0 {
            return false;
        }
        self.sample(t, z);
        self.next_sample = j + self.every;
        true
    }

    /// A digital controller's instant at `t` in state `z`: it reads y with the forces applied
    /// just before, updates its state, and holds its output (delayed) from here on.
    fn sample(&mut self, t: f64, z: &[f64]) {
        let mut w = std::mem::take(&mut self.w);
        self.inputs.eval(t, &mut w);
        self.forces(z, &w);
        self.w = w;
        let nkd = self.xk_d.len();
        let nu = self.held.len();
        self.kd_in[..nkd].copy_from_slice(&self.xk_d);
        self.kd_in[nkd..].copy_from_slice(&self.y);
        matvec(&mut self.kd_out, &self.gkd, &self.kd_in);
        self.xk_d.copy_from_slice(&self.kd_out[nu..]);
        self.queue.push_back(self.kd_out[..nu].to_vec());
        if let Some(v) = self.queue.pop_front() {
            self.held = v;
        }
    }

    /// The applied force of an algebraic channel for desired force `ud`.
    #[inline]
    fn law(&self, j: usize, ud: f64) -> f64 {
        match &self.cl.devices[j] {
            Device::Actuator {
                capacity: Some(c), ..
            } => ud.clamp(-c, *c),
            Device::IdealDamper { max_force } => {
                if self.cmd[j] != 0.0 {
                    ud.clamp(-max_force, *max_force)
                } else {
                    0.0
                }
            }
            _ => ud,
        }
    }

    /// Evaluates every algebraic signal at state `z` and inputs `w`: stories' drift and force
    /// deficit, device kinematics, applied and desired forces, measurements.
    fn forces(&mut self, z: &[f64], w: &[f64]) {
        let cl = self.cl;
        let lp = &cl.lp;
        let (nx, nk, nu, ny) = (lp.nx(), lp.nk(), lp.p.nu(), lp.p.ny());
        let ns = cl.ns();
        let nkin = self.kd.len();
        let x = &z[..nx];
        let xk = &z[nx..nx + nk];
        let xa = &z[nx + nk..nx + nk + cl.nd];
        let zs = &z[nx + nk + cl.nd..];
        matvec(&mut self.ox, &self.gx, x);
        let mut off = ny + nx;
        self.drift.copy_from_slice(&self.ox[off..off + ns]);
        off += ns;
        self.kd.copy_from_slice(&self.ox[off..off + nkin]);
        off += nkin;
        self.kv.copy_from_slice(&self.ox[off..off + nkin]);
        if nkin > 0 && !w.is_empty() {
            matvec(&mut self.okw, &self.gkw, w);
            for (v, a) in self.kv.iter_mut().zip(&self.okw) {
                *v += a;
            }
        }
        if let Some(st) = &cl.stories {
            for (j, s) in st.stories.iter().enumerate() {
                self.r[j] = (1.0 - s.post_yield_ratio)
                    * s.stiffness
                    * (self.drift[j] - s.yield_drift * zs[j]);
            }
        }
        // Forces that are states (or functions of states).
        for (j, d) in cl.devices.iter().enumerate() {
            let o = cl.offsets[j];
            match d {
                Device::Actuator { model, .. } => {
                    if let Some(f) = model.force(&xa[o..o + model.nstates()], cl.unit_newtons) {
                        self.u[j] = f;
                    }
                }
                Device::MrDamper(_) => {
                    let m = cl.dampers[j]
                        .as_ref()
                        .expect("an MR channel has its damper");
                    let s = [xa[o], xa[o + 1], xa[o + 2]];
                    self.u[j] = -m.force(&s, self.kd[j], self.kv[j]) / cl.unit_newtons;
                }
                Device::IdealDamper { .. } => {}
            }
        }
        // y0 = C2 x + D21 w + Dy_r r
        matvec(&mut self.ow, &self.gw, w);
        if ns > 0 {
            matvec(&mut self.or, &self.gr, &self.r);
        }
        for i in 0..ny {
            self.y0[i] = self.ox[i] + self.ow[i] + if ns > 0 { self.or[i] } else { 0.0 };
        }
        // The algebraic channels' forces: u_j = law_j(ud_j), ud = Ck xk + Dk (y0 + D22 u).
        matvec(&mut self.ok, &self.gk, xk);
        if self.algebraic.iter().any(|&a| a) {
            self.tmp[..ny].copy_from_slice(&self.y0);
            matvec(&mut self.oy, &self.gy, &self.tmp[..ny]);
            for i in 0..nu {
                self.base[i] = self.ok[i] + self.oy[i] + self.held[i];
            }
            match &self.dkd22 {
                // Dk D22 = 0: the desired force does not see the applied one.
                None => {
                    for j in 0..nu {
                        if self.algebraic[j] {
                            self.u[j] = self.law(j, self.base[j]);
                        }
                    }
                }
                Some(_) => {
                    let m = self.dkd22.take().unwrap_or_default();
                    match &self.cl.linear_loop {
                        Some((alg, e)) => self.solve_linear(&m, alg, e),
                        None => self.solve_loop(&m),
                    }
                    self.dkd22 = Some(m);
                }
            }
        }
        // y = y0 + D22 u; [ud; Ak xk + Bk y] = [Ck; Ak] xk + [Dk; Bk] y.
        matvec(&mut self.ou, &self.gu, &self.u);
        for i in 0..ny {
            self.y[i] = self.y0[i] + self.ou[i];
        }
        self.tmp[..ny].copy_from_slice(&self.y);
        matvec(&mut self.oy, &self.gy, &self.tmp[..ny]);
        for i in 0..nu {
            self.ud[i] = self.ok[i] + self.oy[i] + self.held[i];
        }
    }

    /// The linear loop on unlimited ideal channels `a`: `u_a = E (base_a + (Dk D22 u_rest)_a)`,
    /// `E = (I - (Dk D22)_aa)^-1`.
    fn solve_linear(&mut self, dkd22: &[f64], alg: &[usize], e: &Mat<f64>) {
        for &a in alg {
            self.u[a] = 0.0;
        }
        matvec(&mut self.ud, dkd22, &self.u);
        for (r, &a) in alg.iter().enumerate() {
            self.old[r] = self.base[a] + self.ud[a];
        }
        for (r, &a) in alg.iter().enumerate() {
            self.u[a] = (0..alg.len()).map(|c| e[(r, c)] * self.old[c]).sum();
        }
    }

    /// Fixed point `u = law(base + Dk D22 u)` on the algebraic channels, warm-started from the
    /// last forces.
    fn solve_loop(&mut self, dkd22: &[f64]) {
        let nu = self.u.len();
        for _ in 0..200 {
            matvec(&mut self.ud, dkd22, &self.u);
            self.old.copy_from_slice(&self.u);
            for j in 0..nu {
                if self.algebraic[j] {
                    self.u[j] = self.law(j, self.base[j] + self.ud[j]);
                }
            }
            let diff = self
                .old
                .iter()
                .zip(&self.u)
                .fold(0.0_f64, |a, (o, n)| a.max((o - n).abs()));
            let scale = self.u.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            // The absolute floor ends a contraction towards a zero fixed point.
            if diff <= 1e-14 * scale || diff <= f64::MIN_POSITIVE.sqrt() {
                return;
            }
        }
        // A trial state with non-finite forces is the integrator's to reject, not a loop failure.
        let finite = self.base.iter().chain(&self.u).all(|v| v.is_finite());
        if finite && self.failure.is_none() {
            self.failure = Some(SimError::AlgebraicLoop {
                detail: "fixed-point iteration u = law(Ck xk + Dk (C2 x + D21 w + D22 u)) did not converge in 200 iterations (|Dk D22| >= 1 or a discontinuous law)".into(),
            });
        }
    }

    fn physical(&self, z: &[f64], w: &[f64], out: &mut [f64]) {
        let lp = &self.cl.lp;
        let nx = lp.nx();
        let np = out.len();
        let wg = w[lp.ground_channel];
        matvec(out, &self.cp, &z[..nx]);
        let mut t = vec![0.0; np];
        matvec(&mut t, &self.df, &self.u);
        for i in 0..np {
            out[i] += t[i] + lp.d_ground[i] * wg;
        }
        if !self.r.is_empty() {
            matvec(&mut t, &self.dpr, &self.r);
            for i in 0..np {
                out[i] += t[i];
            }
        }
    }
}

impl Rhs for EvalRhs<'_> {
    fn dim(&self) -> usize {
        self.cl.nstates()
    }

    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) {
        let mut w = std::mem::take(&mut self.w);
        self.inputs.eval(t, &mut w);
        self.forces(z, &w);
        self.w = w;
        let cl = self.cl;
        let lp = &cl.lp;
        let (nx, nk, nu, ny) = (lp.nx(), lp.nk(), lp.p.nu(), lp.p.ny());
        let ns = cl.ns();
        for i in 0..nk {
            dz[nx + i] = self.ok[nu + i] + self.oy[nu + i];
        }
        // x' = A x + B1 w + B2 u + B_r r
        for i in 0..nx {
            dz[i] = self.ox[ny + i]
                + self.ow[ny + i]
                + self.ou[ny + i]
                + if ns > 0 { self.or[ny + i] } else { 0.0 };
        }
        let a0 = nx + nk;
        for (j, d) in cl.devices.iter().enumerate() {
            let o = a0 + cl.offsets[j];
            match d {
                Device::Actuator { model, capacity } => {
                    let cmd = match capacity {
                        Some(c) => self.ud[j].clamp(-c, *c),
                        None => self.ud[j],
                    };
                    let v = self.kv.get(j).copied().unwrap_or(0.0);
                    let k = model.nstates();
                    model.rates(&z[o..o + k], cmd, v, cl.unit_newtons, &mut dz[o..o + k]);
                }
                Device::MrDamper(_) => {
                    let m = cl.dampers[j]
                        .as_ref()
                        .expect("an MR channel has its damper");
                    let s = [z[o], z[o + 1], z[o + 2]];
                    let (ds, _) = m.rates(&s, self.kd[j], self.kv[j], self.cmd[j]);
                    dz[o..o + 3].copy_from_slice(&ds);
                }
                Device::IdealDamper { .. } => {}
            }
        }
        if let Some(st) = &cl.stories {
            // d' = drift x', with the inputs that enter the displacement rows (the seed's f).
            matvec(&mut self.drift_rate, &self.gd, &dz[..nx]);
            let b = a0 + cl.nd;
            for (j, s) in st.stories.iter().enumerate() {
                let zj = z[b + j];
                let dd = self.drift_rate[j];
                dz[b + j] = s.z_rate(zj, dd);
                dz[b + ns + j] =
                    s.dissipation_rate(zj, dd) / (s.stiffness * s.yield_drift * s.yield_drift);
            }
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.inputs.next_sample_after(t)
    }

    fn breakpoint(&mut self, t: f64, z: &[f64]) -> bool {
        let cl = self.cl;
        let changed = self.digital_instant(t, z);
        let semi = cl
            .devices
            .iter()
            .any(|d| matches!(d, Device::MrDamper(_) | Device::IdealDamper { .. }));
        if !semi {
            return changed;
        }
        let mut changed = changed;
        let mut w = std::mem::take(&mut self.w);
        self.inputs.eval(t, &mut w);
        // The ideal damper's on/off state feeds back through D22 into ud: repeat until stable.
        for _ in 0..cl.devices.len() + 1 {
            self.forces(z, &w);
            let mut again = false;
            for (j, d) in cl.devices.iter().enumerate() {
                let new = match d {
                    Device::MrDamper(_) => {
                        let m = cl.dampers[j]
                            .as_ref()
                            .expect("an MR channel has its damper");
                        m.clipped_optimal(self.ud[j], self.u[j])
                    }
                    Device::IdealDamper { .. } => {
                        f64::from(u8::from(self.ud[j] * self.kv[j] < 0.0))
                    }
                    _ => continue,
                };
                if new != self.cmd[j] {
                    self.cmd[j] = new;
                    changed = true;
                    again |= matches!(d, Device::IdealDamper { .. });
                }
            }
            if !again {
                break;
            }
        }
        self.w = w;
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-story plant (state [q; q'], w = ground, u = force; y = q) and its physical
    /// outputs [q; q'; acc; drift; force].
    fn sdof() -> (StateSpace, StateSpace) {
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-100.0, -1.0]][i][j]);
        let b = Mat::from_fn(2, 2, |i, j| [[0.0, 0.0], [-1.0, 1.0]][i][j]);
        let c = Mat::from_fn(1, 2, |_, j| (j == 0) as u8 as f64);
        let p = StateSpace::new(a.clone(), b.clone(), c, Mat::zeros(1, 2)).unwrap();
        let pc = Mat::from_fn(5, 2, |i, j| match i {
            0 | 3 => (j == 0) as u8 as f64,
            1 => (j == 1) as u8 as f64,
            2 => a[(1, j)],
            _ => 0.0,
        });
        let pd = Mat::from_fn(5, 2, |i, j| ((i == 2 || i == 4) && j == 1) as u8 as f64);
        (p, StateSpace::new(a, b, pc, pd).unwrap())
    }

    #[test]
    fn failures_are_named_by_run_and_state() {
        let (p, phys) = sdof();
        let lp = EvaluationLoop::new(
            &p,
            1,
            1,
            &phys,
            None,
            vec![Device::Actuator {
                model: ActuatorModel::FirstOrder { time_constant: 0.1 },
                capacity: None,
            }],
        )
        .unwrap()
        .with_state_names(vec!["q1".into(), "dq1".into()])
        .unwrap();
        assert_eq!(lp.all_state_names(), ["q1", "dq1", "u2 actuator force"]);
        let underflow = OdeFailure::underflow(
            1.5,
            1e-17,
            (1e-6, 1e-10),
            vec![0.0, 2.0, 3.0],
            Some(2),
            false,
        );
        match lp.integration_error("design / record", underflow) {
            SimError::Integration {
                run,
                failure,
                time,
                state,
                value,
                ..
            } => {
                assert_eq!(run, "design / record");
                assert_eq!(failure, IntegrationFailure::StepSizeUnderflow);
                assert_eq!((time, value), (1.5, 3.0));
                assert_eq!(state, "u2 actuator force");
            }
            e => panic!("{e}"),
        }
        let stiff = OdeFailure::max_steps(0.5, 10, vec![0.0, 7.0, 0.0], Some(1), true);
        let e = lp.integration_error("r", stiff);
        assert!(
            matches!(&e, SimError::Integration { failure: IntegrationFailure::Stiff, state, .. } if state == "dq1"),
            "{e}"
        );
        assert!(e.to_string().contains("run 'r'"), "{e}");
    }
}

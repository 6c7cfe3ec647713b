//! Actuators as they are: force capacity, first-order dynamics, and the servo-hydraulic
//! actuator with control-structure interaction, nonlinear or linearised.
//!
//! Each model maps a commanded force `u_cmd` (control units, the controller's desired force
//! clipped to the capacity) to the applied force `f`:
//!
//! - [`ActuatorModel::Ideal`]: `f = u_cmd`.
//! - [`ActuatorModel::FirstOrder`]: `tau f' + f = u_cmd` (a bandwidth of `1 / tau` rad/s).
//! - [`ActuatorModel::Hydraulic`]: a force-controlled servo-hydraulic actuator with the
//!   servovalve's nonlinear orifice flow (Merritt, *Hydraulic Control Systems*, 1967,
//!   sec. 5.2-5.4: a critically centred four-way valve with matched symmetric orifices on a
//!   double-ended piston, each orifice turbulent, `q ~ x_v sqrt(dp)`), as used for
//!   structural-control and hybrid-testing actuators (Dyke, Spencer, Quast & Sain, "Role of
//!   control-structure interaction in protective system design", J. Eng. Mech. 121(2) (1995)
//!   322-338, linearise it about the valve's null):
//!
//!   ```text
//!   valve flow     q   = A v_v sqrt((dP - sign(v_v) p_L) / dP),   dP = p_s - p_r
//!   oil column     q   = A x_p' + (V_t / (4 beta_e)) p_L' + c_l p_L,  f = A p_L
//!   =>             f'  = k_h (v_v sqrt((dP - sign(v_v) p_L) / dP) - x_p') - lambda_l f
//!   servo-valve    tau_v v_v' + v_v = clamp(g (u_cmd - f), -v_max, v_max)
//!   pressures      |p_L| <= dP
//!   ```
//!
//!   `v_v` is the valve opening expressed as the piston velocity its flow gives at no load
//!   (`v_v = k_q x_v / A`); full opening is `v_max = Q_r / A`, `Q_r` the valve's rated flow at
//!   no load under the supply differential `dP` (supply pressure `p_s`, return pressure
//!   `p_r`): the valve saturates there (the spool's travel), so a free piston moves at most at
//!   `v_max` and the force command reaches the valve only through the inner force loop of
//!   gain `g`. `k_h = 4 beta_e A^2 / V_t` is the oil column's stiffness (compressibility,
//!   effective bulk modulus `beta_e`, both chambers' volume `V_t`), `lambda_l = k_h c_l / A^2`
//!   the leakage across the piston. The load pressure of a chamber that the valve connects to
//!   the supply cannot rise above it while the valve is open (the flow stops, `q -> 0` as
//!   `p_L -> dP`), and where the structure drives the piston against a closed or closing valve
//!   each chamber's check valves to the supply and return lines hold its pressure within
//!   `[p_r, p_s]`: `|p_L| <= dP`, modelled as ideal (the load pressure stops at `dP`), so the
//!   force never exceeds `(p_s - p_r) A < p_s A`. The oil column is taken at mid-stroke (the
//!   chamber volumes `V_t / 2` each; Merritt sec. 5.4), the end stops are not modelled.
//! - [`ActuatorModel::HydraulicLinear`]: the same actuator linearised about the valve's null
//!   (`v_v = 0`, `p_L = 0`; Merritt's flow gain `k_q` and, for the critically centred valve,
//!   flow-pressure coefficient `k_c = 0`), the model of Dyke et al. (1995), eqs. 1-5, without
//!   the saturation and the pressure bound:
//!
//!   ```text
//!   f'  = k_h (v_v - x_p') - lambda_l f,    tau_v v_v' + v_v = g (u_cmd - f)
//!   ```
//!
//!   Its force is not bounded by the supply pressure: the structure's motion feeding back
//!   through `-k_h x_p'` can drive it past what the actuator could deliver.
//!
//! `x_p'` is the structure's relative velocity across the actuator: the term `-k_h x_p'` is
//! Dyke et al.'s natural velocity feedback, through which the structure's motion feeds back
//! into the actuator force (control-structure interaction: the force the actuator can apply
//! drops near the structure's resonances).
//!
//! The linear models are available both as state-space blocks appended to the plant (exact
//! FOH simulation with [`actuated_plant`] and [`crate::ClosedLoop`]) and inside
//! [`crate::EvaluationLoop`] (with the capacity applied to the command); the nonlinear
//! hydraulic actuator inside [`crate::EvaluationLoop`] only.

use faer::Mat;
use plumb_lti::StateSpace;

use crate::SimError;

/// Effective bulk modulus of hydraulic oil with entrained air and hose compliance, Pa
/// (Merritt 1967, sec. 2.5: 100,000 psi is the value to design with).
pub const OIL_BULK_MODULUS: f64 = 6.89e8;
/// Supply pressure of an industrial hydraulic system, Pa (3000 psi).
pub const SUPPLY_PRESSURE: f64 = 2.07e7;
/// Return-line pressure of the hydraulic system, Pa (50 psi of back pressure in the return
/// line to the tank; Merritt 1967 sec. 5.2 takes it as zero against the supply).
pub const RETURN_PRESSURE: f64 = 3.45e5;
/// plumb's sizing rule for the servovalve: its rated flow moves the piston over its whole
/// stroke in this time at no load, s (0.5 m/s for a 0.5 m stroke).
pub const STROKE_TIME: f64 = 1.0;

/// The servo-hydraulic actuator of the module documentation, in SI units. The linearised model
/// ([`ActuatorModel::HydraulicLinear`]) reads the first four fields only.
#[derive(Debug, Clone, PartialEq)]
pub struct HydraulicActuator {
    /// Oil-column stiffness `k_h = 4 beta_e A^2 / V_t` (N/m).
    pub oil_stiffness: f64,
    /// Servo-valve time constant `tau_v` (s).
    pub valve_time_constant: f64,
    /// Inner force-loop gain `g`: valve opening, as no-load piston velocity, per newton of
    /// force error (m/(s N)).
    pub force_gain: f64,
    /// Leakage rate `lambda_l = k_h c_l / A^2` (1/s); 0 for a leak-free actuator.
    pub leakage_rate: f64,
    /// Piston area `A` (m^2).
    pub piston_area: f64,
    /// Supply pressure `p_s` (Pa).
    pub supply_pressure: f64,
    /// Return pressure `p_r` (Pa), below the supply pressure.
    pub return_pressure: f64,
    /// The servovalve's rated flow `Q_r` (m^3/s): at full opening and no load under the
    /// supply differential `p_s - p_r`.
    pub rated_flow: f64,
}

impl HydraulicActuator {
    /// An actuator sized for a force capacity (N) and a stroke (m, the full piston travel):
    /// piston area `A = capacity / p_s` with [`SUPPLY_PRESSURE`] (so the force bound
    /// `(p_s - p_r) A` is the capacity less the return pressure's share, [`RETURN_PRESSURE`],
    /// 1.7 %), oil volume `V_t = A stroke`, [`OIL_BULK_MODULUS`], so `k_h = 4 beta_e A /
    /// stroke`; a 40 Hz servo-valve (`tau_v = 1 / (2 pi 40)` s, the bandwidth of large
    /// two-stage valves) whose rated flow moves the piston over its stroke in
    /// [`STROKE_TIME`] (`Q_r = A stroke / 1 s`); the force loop tuned to a damping ratio of
    /// 1/sqrt(2) with the valve (`k_h g tau_v = 1/2`, blocked piston: poles at
    /// `(-1 +- i) / (2 tau_v)`, about 28 Hz); no leakage. These are plumb's sizing rules for a
    /// building-scale actuator, not a measured device.
    pub fn sized(capacity_n: f64, stroke_m: f64) -> Result<Self, SimError> {
        for (what, v) in [("capacity", capacity_n), ("stroke", stroke_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::InvalidOption {
                    what: "hydraulic actuator",
                    detail: format!("{what} = {v} must be finite and positive"),
                });
            }
        }
        let area = capacity_n / SUPPLY_PRESSURE;
        let oil_stiffness = 4.0 * OIL_BULK_MODULUS * area / stroke_m;
        let valve_time_constant = 1.0 / (2.0 * std::f64::consts::PI * 40.0);
        let a = Self {
            oil_stiffness,
            valve_time_constant,
            force_gain: 0.5 / (oil_stiffness * valve_time_constant),
            leakage_rate: 0.0,
            piston_area: area,
            supply_pressure: SUPPLY_PRESSURE,
            return_pressure: RETURN_PRESSURE,
            rated_flow: area * stroke_m / STROKE_TIME,
        };
        a.validate()?;
        Ok(a)
    }

    /// The actuator from its physical constants: piston area (m^2), total oil volume of both
    /// chambers (m^3), effective bulk modulus (Pa), leakage coefficient across the piston
    /// `c_l` (m^3/(s Pa); for the linearised model at a valve's null with an underlap, add its
    /// flow-pressure coefficient `k_c`), valve time constant (s) and force-loop gain
    /// (m/(s N)). The supply and return pressures are [`SUPPLY_PRESSURE`] and
    /// [`RETURN_PRESSURE`], the rated flow that of [`STROKE_TIME`] over a stroke of
    /// `oil_volume / piston_area`; set them with [`HydraulicActuator::with_pressures`] and
    /// [`HydraulicActuator::with_rated_flow`].
    pub fn from_physical(
        piston_area: f64,
        oil_volume: f64,
        bulk_modulus: f64,
        leakage_coefficient: f64,
        valve_time_constant: f64,
        force_gain: f64,
    ) -> Result<Self, SimError> {
        let k_h = 4.0 * bulk_modulus * piston_area * piston_area / oil_volume;
        let a = Self {
            oil_stiffness: k_h,
            valve_time_constant,
            force_gain,
            leakage_rate: k_h * leakage_coefficient / (piston_area * piston_area),
            piston_area,
            supply_pressure: SUPPLY_PRESSURE,
            return_pressure: RETURN_PRESSURE,
            rated_flow: oil_volume / STROKE_TIME,
        };
        a.validate()?;
        Ok(a)
    }

    /// The same actuator with supply pressure `supply` and return pressure `return_` (Pa).
    pub fn with_pressures(mut self, supply: f64, return_: f64) -> Result<Self, SimError> {
        self.supply_pressure = supply;
        self.return_pressure = return_;
        self.validate()?;
        Ok(self)
    }

    /// The same actuator with the servovalve's rated flow `q` (m^3/s, no load, full opening).
    pub fn with_rated_flow(mut self, q: f64) -> Result<Self, SimError> {
        self.rated_flow = q;
        self.validate()?;
        Ok(self)
    }

    /// The largest force the actuator can hold, `(p_s - p_r) A` (N): the blocked piston's
    /// stall force at full valve opening, and the bound of its force under any drive.
    pub fn max_force(&self) -> f64 {
        (self.supply_pressure - self.return_pressure) * self.piston_area
    }

    /// The no-load piston velocity at full valve opening, `v_max = Q_r / A` (m/s).
    pub fn rated_velocity(&self) -> f64 {
        self.rated_flow / self.piston_area
    }

    /// The nonlinear model's state derivative, in SI units: state `[v_v (m/s); f (N)]`,
    /// commanded force `command` (N), relative velocity across the actuator `velocity` (m/s).
    /// A force state beyond [`HydraulicActuator::max_force`] (by an integrator's step) acts as
    /// the bound itself.
    pub fn rates(&self, state: [f64; 2], command: f64, velocity: f64) -> [f64; 2] {
        let [vv, f] = state;
        let f_max = self.max_force();
        let fc = f.clamp(-f_max, f_max);
        let v_max = self.rated_velocity();
        let dvv = ((self.force_gain * (command - fc)).clamp(-v_max, v_max) - vv)
            / self.valve_time_constant;
        // Merritt's orifice flow: the pressure drop across the metering orifices is
        // (dP - sign(v_v) p_L) / 2 each; it vanishes at the stall force.
        let drop = 1.0 - vv.signum() * fc / f_max;
        let flow_velocity = vv * drop.max(0.0).sqrt();
        let mut df = self.oil_stiffness * (flow_velocity - velocity) - self.leakage_rate * fc;
        // The check valves hold |p_L| <= dP: the force stops at the bound.
        if (f >= f_max && df > 0.0) || (f <= -f_max && df < 0.0) {
            df = 0.0;
        }
        [dvv, df]
    }

    fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("oil_stiffness", self.oil_stiffness),
            ("valve_time_constant", self.valve_time_constant),
            ("force_gain", self.force_gain),
            ("piston_area", self.piston_area),
            ("supply_pressure", self.supply_pressure),
            ("rated_flow", self.rated_flow),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::InvalidOption {
                    what: "hydraulic actuator",
                    detail: format!("{what} = {v} must be finite and positive"),
                });
            }
        }
        let nonneg = [
            ("leakage_rate", self.leakage_rate),
            ("return_pressure", self.return_pressure),
        ];
        for (what, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::InvalidOption {
                    what: "hydraulic actuator",
                    detail: format!("{what} = {v} must be finite and non-negative"),
                });
            }
        }
        if !(self.return_pressure < self.supply_pressure) {
            return Err(SimError::InvalidOption {
                what: "hydraulic actuator",
                detail: format!(
                    "return_pressure = {} Pa must be below supply_pressure = {} Pa",
                    self.return_pressure, self.supply_pressure
                ),
            });
        }
        Ok(())
    }
}

/// How an actuator's force follows its command.
#[derive(Debug, Clone, PartialEq)]
pub enum ActuatorModel {
    /// The force is the command.
    Ideal,
    /// `tau f' + f = u_cmd`, `time_constant = tau` in s.
    FirstOrder { time_constant: f64 },
    /// The servo-hydraulic actuator with the servovalve's nonlinear flow, its saturation and
    /// the supply-pressure bound on its force, with control-structure interaction.
    Hydraulic(HydraulicActuator),
    /// The servo-hydraulic actuator linearised about the valve's null (Dyke et al. 1995):
    /// control-structure interaction, no saturation, no force bound.
    HydraulicLinear(HydraulicActuator),
}

impl ActuatorModel {
    /// The model's name in outputs: `ideal`, `first_order`, `hydraulic`, `hydraulic_linear`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::FirstOrder { .. } => "first_order",
            Self::Hydraulic(_) => "hydraulic",
            Self::HydraulicLinear(_) => "hydraulic_linear",
        }
    }

    /// Number of states: 0, 1 (`f`) or 2 (`[v_v; f]`).
    pub fn nstates(&self) -> usize {
        match self {
            Self::Ideal => 0,
            Self::FirstOrder { .. } => 1,
            Self::Hydraulic(_) | Self::HydraulicLinear(_) => 2,
        }
    }

    /// Whether the force depends on the relative velocity across the actuator.
    pub fn needs_velocity(&self) -> bool {
        matches!(self, Self::Hydraulic(_) | Self::HydraulicLinear(_))
    }

    /// Whether the model is linear (it can be appended to the plant, [`actuated_plant`]).
    pub fn is_linear(&self) -> bool {
        !matches!(self, Self::Hydraulic(_))
    }

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        match self {
            Self::Ideal => Ok(()),
            Self::FirstOrder { time_constant } => {
                if time_constant.is_finite() && *time_constant > 0.0 {
                    Ok(())
                } else {
                    Err(SimError::InvalidOption {
                        what: "first-order actuator",
                        detail: format!(
                            "time_constant = {time_constant} must be finite and positive"
                        ),
                    })
                }
            }
            Self::Hydraulic(h) | Self::HydraulicLinear(h) => h.validate(),
        }
    }

    /// The linear model as `(A, B, c)`: states as in [`ActuatorModel::nstates`], inputs
    /// `[u_cmd; x_p']` (control units; m/s), force `f = c' x` (control units); forces are
    /// `unit_newtons` N per control unit. `None` for the ideal actuator (no states) and for the
    /// nonlinear hydraulic actuator (its linearisation at rest is
    /// [`ActuatorModel::HydraulicLinear`]'s).
    pub fn state_space(&self, unit_newtons: f64) -> Option<(Mat<f64>, Mat<f64>, Vec<f64>)> {
        match self {
            Self::Ideal | Self::Hydraulic(_) => None,
            Self::FirstOrder { time_constant: tau } => Some((
                Mat::from_fn(1, 1, |_, _| -1.0 / tau),
                Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 / tau } else { 0.0 }),
                vec![1.0],
            )),
            Self::HydraulicLinear(h) => {
                let tv = h.valve_time_constant;
                // v_v' = (g s (u - f) - v_v) / tau_v;  f' = (k_h / s)(v_v - x_p') - lambda f
                let gs = h.force_gain * unit_newtons;
                let ks = h.oil_stiffness / unit_newtons;
                let a = Mat::from_fn(2, 2, |i, j| {
                    [[-1.0 / tv, -gs / tv], [ks, -h.leakage_rate]][i][j]
                });
                let b = Mat::from_fn(2, 2, |i, j| [[gs / tv, 0.0], [0.0, -ks]][i][j]);
                Some((a, b, vec![0.0, 1.0]))
            }
        }
    }

    /// The applied force (control units) at actuator state `s`; `None` for the ideal
    /// actuator (its force is the command).
    #[inline]
    pub(crate) fn force(&self, s: &[f64], unit_newtons: f64) -> Option<f64> {
        match self {
            Self::Ideal => None,
            Self::FirstOrder { .. } => Some(s[0]),
            Self::HydraulicLinear(_) => Some(s[1]),
            Self::Hydraulic(h) => {
                let f_max = h.max_force() / unit_newtons;
                Some(s[1].clamp(-f_max, f_max))
            }
        }
    }

    /// The state derivative at actuator state `s` (`nstates()` long), command `u_cmd` and
    /// relative velocity `v` (m/s), into `ds`; returns nothing for the ideal actuator.
    #[inline]
    pub(crate) fn rates(&self, s: &[f64], u_cmd: f64, v: f64, unit_newtons: f64, ds: &mut [f64]) {
        match self {
            Self::Ideal => {}
            Self::FirstOrder { time_constant } => ds[0] = (u_cmd - s[0]) / time_constant,
            Self::HydraulicLinear(h) => {
                let (vv, f) = (s[0], s[1]);
                ds[0] = (h.force_gain * unit_newtons * (u_cmd - f) - vv) / h.valve_time_constant;
                ds[1] = h.oil_stiffness / unit_newtons * (vv - v) - h.leakage_rate * f;
            }
            Self::Hydraulic(h) => {
                let [dvv, df] = h.rates([s[0], s[1] * unit_newtons], u_cmd * unit_newtons, v);
                ds[0] = dvv;
                ds[1] = df / unit_newtons;
            }
        }
    }

    /// Names of the states, for channel `name`.
    pub(crate) fn state_names(&self, name: &str) -> Vec<String> {
        match self {
            Self::Ideal => Vec::new(),
            Self::FirstOrder { .. } => vec![format!("{name} actuator force")],
            Self::Hydraulic(_) | Self::HydraulicLinear(_) => vec![
                format!("{name} servo-valve velocity"),
                format!("{name} actuator force"),
            ],
        }
    }
}

/// The plant and physical-output system with the actuators' states appended: states
/// `[x; actuator states in channel order]`, the same inputs (`u` now the commands) and outputs,
/// the applied forces `f` taking the place of `u` in every output and in the state equation.
/// `actuators` has one linear model per control ([`ActuatorModel::is_linear`]); `kinematics = (displacement, velocity)` (ncon x
/// nstates of the plant each, [`crate::inter_story_drift`], [`crate::inter_story_velocity`])
/// gives the relative velocity across each actuator, `velocity x + displacement B1 w` as in
/// [`crate::EvaluationLoop::with_kinematics`], and is needed when one is hydraulic; forces
/// are `unit_newtons` N per control unit. Simulate the result with [`crate::ClosedLoop`] for
/// the exact (FOH) linear response.
pub fn actuated_plant(
    plant: &StateSpace,
    nmeas: usize,
    ncon: usize,
    physical: &StateSpace,
    actuators: &[ActuatorModel],
    kinematics: Option<(&Mat<f64>, &Mat<f64>)>,
    unit_newtons: f64,
) -> Result<(StateSpace, StateSpace), SimError> {
    let nx = plant.nstates();
    if ncon > plant.ninputs() || nmeas > plant.noutputs() {
        return Err(SimError::Interconnection {
            what: "actuated plant",
            detail: format!(
                "{ncon} controls and {nmeas} measurements for a plant with {} inputs and {} outputs",
                plant.ninputs(),
                plant.noutputs()
            ),
        });
    }
    if actuators.len() != ncon {
        return Err(SimError::InvalidOption {
            what: "actuators",
            detail: format!("{} models for {ncon} controls", actuators.len()),
        });
    }
    if physical.nstates() != nx || physical.ninputs() != 1 + ncon {
        return Err(SimError::Interconnection {
            what: "physical outputs",
            detail: format!(
                "{} states and {} inputs, expected {nx} states and [ground; u] = {} inputs",
                physical.nstates(),
                physical.ninputs(),
                1 + ncon
            ),
        });
    }
    if !(unit_newtons.is_finite() && unit_newtons > 0.0) {
        return Err(SimError::InvalidOption {
            what: "unit_newtons",
            detail: format!("{unit_newtons} must be finite and positive"),
        });
    }
    for (ch, a) in actuators.iter().enumerate() {
        a.validate()?;
        if !a.is_linear() {
            return Err(SimError::InvalidOption {
                what: "actuators",
                detail: format!(
                    "channel {ch}: the {} actuator is nonlinear and cannot be appended to the plant (run it in EvaluationLoop, or use its linearisation, hydraulic_linear)",
                    a.name()
                ),
            });
        }
    }
    if let Some((d, v)) = kinematics {
        for m in [d, v] {
            if m.nrows() != ncon || m.ncols() != nx {
                return Err(SimError::InvalidOption {
                    what: "actuator kinematics",
                    detail: format!("{}x{}, expected {ncon}x{nx}", m.nrows(), m.ncols()),
                });
            }
        }
    } else if actuators.iter().any(ActuatorModel::needs_velocity) {
        return Err(SimError::InvalidOption {
            what: "actuator kinematics",
            detail: "a hydraulic actuator needs the velocity across it".into(),
        });
    }
    let na: usize = actuators.iter().map(ActuatorModel::nstates).sum();
    let n = nx + na;
    let m_w = plant.ninputs() - ncon;
    // Force map: f = F [x; xa] (ideal channels: f = u_cmd, kept as a feedthrough).
    let mut force_x = Mat::<f64>::zeros(ncon, n);
    let mut force_u = Mat::<f64>::zeros(ncon, ncon);
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, plant.ninputs());
    for j in 0..nx {
        for i in 0..nx {
            a[(i, j)] = plant.a[(i, j)];
        }
    }
    for j in 0..m_w {
        for i in 0..nx {
            b[(i, j)] = plant.b[(i, j)];
        }
    }
    let mut off = nx;
    for (ch, act) in actuators.iter().enumerate() {
        match act.state_space(unit_newtons) {
            None => force_u[(ch, ch)] = 1.0,
            Some((aa, ba, c)) => {
                let k = aa.nrows();
                for r in 0..k {
                    for s in 0..k {
                        a[(off + r, off + s)] = aa[(r, s)];
                    }
                    b[(off + r, m_w + ch)] = ba[(r, 0)];
                    if let Some((d, v)) = kinematics {
                        for s in 0..nx {
                            a[(off + r, s)] += ba[(r, 1)] * v[(ch, s)];
                        }
                        for j in 0..m_w {
                            let dw: f64 = (0..nx).map(|s| d[(ch, s)] * plant.b[(s, j)]).sum();
                            b[(off + r, j)] += ba[(r, 1)] * dw;
                        }
                    }
                    force_x[(ch, off + r)] = c[r];
                }
                off += k;
            }
        }
    }
    // The plant's B2 and D columns act on f = force_x z + force_u u_cmd.
    let b2 = Mat::from_fn(nx, ncon, |i, j| plant.b[(i, m_w + j)]);
    for i in 0..nx {
        for j in 0..n {
            a[(i, j)] += (0..ncon).map(|c| b2[(i, c)] * force_x[(c, j)]).sum::<f64>();
        }
        for j in 0..ncon {
            b[(i, m_w + j)] = (0..ncon).map(|c| b2[(i, c)] * force_u[(c, j)]).sum();
        }
    }
    let with_forces = |sys: &StateSpace, u0: usize| -> (Mat<f64>, Mat<f64>) {
        let (no, ni) = (sys.noutputs(), sys.ninputs());
        let mut c = Mat::<f64>::zeros(no, n);
        let mut d = sys.d.clone();
        for i in 0..no {
            for j in 0..nx {
                c[(i, j)] = sys.c[(i, j)];
            }
            for j in 0..n {
                c[(i, j)] += (0..ncon)
                    .map(|k| sys.d[(i, u0 + k)] * force_x[(k, j)])
                    .sum::<f64>();
            }
            for j in 0..ncon {
                d[(i, u0 + j)] = (0..ncon)
                    .map(|k| sys.d[(i, u0 + k)] * force_u[(k, j)])
                    .sum();
            }
        }
        debug_assert_eq!(d.ncols(), ni);
        (c, d)
    };
    let (c, d) = with_forces(plant, m_w);
    let aug = StateSpace::new(a.clone(), b.clone(), c, d)?
        .with_input_names(plant.input_names.clone())?
        .with_output_names(plant.output_names.clone())?;
    // The physical system shares the state; its inputs are [ground (w channel 0); u_cmd].
    let pb = Mat::from_fn(n, 1 + ncon, |i, j| {
        if j == 0 {
            b[(i, 0)]
        } else {
            b[(i, m_w + j - 1)]
        }
    });
    let (pc, pd) = with_forces(physical, 1);
    let phys = StateSpace::new(a, pb, pc, pd)?
        .with_input_names(physical.input_names.clone())?
        .with_output_names(physical.output_names.clone())?;
    Ok((aug, phys))
}

//! Actuators as they are: force capacity, first-order dynamics, and the servo-hydraulic
//! actuator with control-structure interaction.
//!
//! Each model maps a commanded force `u_cmd` (control units, the controller's desired force
//! clipped to the capacity) to the applied force `f`:
//!
//! - [`ActuatorModel::Ideal`]: `f = u_cmd`.
//! - [`ActuatorModel::FirstOrder`]: `tau f' + f = u_cmd` (a bandwidth of `1 / tau` rad/s).
//! - [`ActuatorModel::Hydraulic`]: a force-controlled servo-hydraulic actuator after Dyke,
//!   Spencer, Quast & Sain, "Role of control-structure interaction in protective system
//!   design", J. Eng. Mech. 121(2) (1995) 322-338, eqs. 1-5, with the linearised servo-valve
//!   and oil-column relations of Merritt, *Hydraulic Control Systems* (1967), sec. 5.2-5.4:
//!
//!   ```text
//!   valve flow        q   = k_q x_v - k_c p_L
//!   oil column        q   = A x_p' + (V_t / (4 beta_e)) p_L' + c_l p_L,   f = A p_L
//!   =>                f'  = k_h (v_v - x_p') - lambda_l f,
//!                     k_h = 4 beta_e A^2 / V_t   (oil-column stiffness, N/m)
//!                     v_v = k_q x_v / A          (no-load piston velocity of the valve flow)
//!                     lambda_l = k_h (k_c + c_l) / A^2   (leakage rate, 1/s)
//!   servo-valve       tau_v v_v' + v_v = g (u_cmd - f)   (first-order valve, inner force loop of gain g)
//!   ```
//!
//!   `x_p'` is the structure's relative velocity across the actuator: the term `-k_h x_p'` is
//!   Dyke et al.'s natural velocity feedback, through which the structure's motion feeds back
//!   into the actuator force (control-structure interaction: the force the actuator can apply
//!   drops near the structure's resonances).
//!
//! The linear models are available both as state-space blocks appended to the plant (exact
//! FOH simulation with [`actuated_plant`] and [`crate::ClosedLoop`]) and inside
//! [`crate::EvaluationLoop`] (with the capacity applied to the command).

use faer::Mat;
use plumb_lti::StateSpace;

use crate::SimError;

/// Effective bulk modulus of hydraulic oil with entrained air and hose compliance, Pa
/// (Merritt 1967, sec. 2.5: 100,000 psi is the value to design with).
pub const OIL_BULK_MODULUS: f64 = 6.89e8;
/// Supply pressure of an industrial hydraulic system, Pa (3000 psi).
pub const SUPPLY_PRESSURE: f64 = 2.07e7;

/// The servo-hydraulic actuator of the module documentation, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct HydraulicActuator {
    /// Oil-column stiffness `k_h = 4 beta_e A^2 / V_t` (N/m).
    pub oil_stiffness: f64,
    /// Servo-valve time constant `tau_v` (s).
    pub valve_time_constant: f64,
    /// Inner force-loop gain `g`: valve velocity per newton of force error (m/(s N)).
    pub force_gain: f64,
    /// Leakage rate `lambda_l = k_h (k_c + c_l) / A^2` (1/s); 0 for a leak-free actuator.
    pub leakage_rate: f64,
}

impl HydraulicActuator {
    /// An actuator sized for a force capacity (N) and a stroke (m, the full piston travel):
    /// piston area `A = capacity / p_s` with [`SUPPLY_PRESSURE`], oil volume `V_t = A stroke`,
    /// [`OIL_BULK_MODULUS`], so `k_h = 4 beta_e A / stroke`; a 40 Hz servo-valve
    /// (`tau_v = 1 / (2 pi 40)` s, the bandwidth of large two-stage valves); the force loop
    /// tuned to a damping ratio of 1/sqrt(2) with the valve (`k_h g tau_v = 1/2`, blocked
    /// piston: poles at `(-1 +- i) / (2 tau_v)`, about 28 Hz); no leakage. These are plumb's
    /// sizing rules for a building-scale actuator, not a measured device.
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
        Ok(Self {
            oil_stiffness,
            valve_time_constant,
            force_gain: 0.5 / (oil_stiffness * valve_time_constant),
            leakage_rate: 0.0,
        })
    }

    /// The actuator from its physical constants: piston area (m^2), total oil volume of both
    /// chambers (m^3), effective bulk modulus (Pa), flow-pressure plus leakage coefficient
    /// `k_c + c_l` (m^3/(s Pa)), valve time constant (s) and force-loop gain (m/(s N)).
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
        };
        a.validate()?;
        Ok(a)
    }

    fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("oil_stiffness", self.oil_stiffness),
            ("valve_time_constant", self.valve_time_constant),
            ("force_gain", self.force_gain),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::InvalidOption {
                    what: "hydraulic actuator",
                    detail: format!("{what} = {v} must be finite and positive"),
                });
            }
        }
        if !(self.leakage_rate.is_finite() && self.leakage_rate >= 0.0) {
            return Err(SimError::InvalidOption {
                what: "hydraulic actuator",
                detail: format!(
                    "leakage_rate = {} must be finite and non-negative",
                    self.leakage_rate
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
    /// The servo-hydraulic actuator with control-structure interaction.
    Hydraulic(HydraulicActuator),
}

impl ActuatorModel {
    /// The model's name in outputs: `ideal`, `first_order`, `hydraulic`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::FirstOrder { .. } => "first_order",
            Self::Hydraulic(_) => "hydraulic",
        }
    }

    /// Number of states: 0, 1 (`f`) or 2 (`[v_v; f]`).
    pub fn nstates(&self) -> usize {
        match self {
            Self::Ideal => 0,
            Self::FirstOrder { .. } => 1,
            Self::Hydraulic(_) => 2,
        }
    }

    /// Whether the force depends on the relative velocity across the actuator.
    pub fn needs_velocity(&self) -> bool {
        matches!(self, Self::Hydraulic(_))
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
            Self::Hydraulic(h) => h.validate(),
        }
    }

    /// The linear model as `(A, B, c)`: states as in [`ActuatorModel::nstates`], inputs
    /// `[u_cmd; x_p']` (control units; m/s), force `f = c' x` (control units); forces are
    /// `unit_newtons` N per control unit. `None` for the ideal actuator (no states).
    pub fn state_space(&self, unit_newtons: f64) -> Option<(Mat<f64>, Mat<f64>, Vec<f64>)> {
        match self {
            Self::Ideal => None,
            Self::FirstOrder { time_constant: tau } => Some((
                Mat::from_fn(1, 1, |_, _| -1.0 / tau),
                Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 / tau } else { 0.0 }),
                vec![1.0],
            )),
            Self::Hydraulic(h) => {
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

    /// The state derivative at actuator state `s` (`nstates()` long), command `u_cmd` and
    /// relative velocity `v` (m/s), into `ds`; returns nothing for the ideal actuator.
    #[inline]
    pub(crate) fn rates(&self, s: &[f64], u_cmd: f64, v: f64, unit_newtons: f64, ds: &mut [f64]) {
        match self {
            Self::Ideal => {}
            Self::FirstOrder { time_constant } => ds[0] = (u_cmd - s[0]) / time_constant,
            Self::Hydraulic(h) => {
                let (vv, f) = (s[0], s[1]);
                ds[0] = (h.force_gain * unit_newtons * (u_cmd - f) - vv) / h.valve_time_constant;
                ds[1] = h.oil_stiffness / unit_newtons * (vv - v) - h.leakage_rate * f;
            }
        }
    }

    /// Names of the states, for channel `name`.
    pub(crate) fn state_names(&self, name: &str) -> Vec<String> {
        match self {
            Self::Ideal => Vec::new(),
            Self::FirstOrder { .. } => vec![format!("{name} actuator force")],
            Self::Hydraulic(_) => vec![
                format!("{name} servo-valve velocity"),
                format!("{name} actuator force"),
            ],
        }
    }
}

/// The plant and physical-output system with the actuators' states appended: states
/// `[x; actuator states in channel order]`, the same inputs (`u` now the commands) and outputs,
/// the applied forces `f` taking the place of `u` in every output and in the state equation.
/// `actuators` has one model per control; `kinematics = (displacement, velocity)` (ncon x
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
    for a in actuators {
        a.validate()?;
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

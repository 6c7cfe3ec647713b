//! A designed controller and what every later stage reads of it: the shaping of its
//! regulated outputs, its run plant and closed loops, and the design-failure error. The design
//! driver is [`crate::design`]; this module sits below it so that the steps the driver calls
//! (conditioning, mu, the robustness step) and the assessments can take a [`Designed`]
//! without importing the driver back.

use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;
use plumb_sync::Alpha;

use crate::closed_loop::RunLoop;
use crate::config::Device;
use crate::config::{Controller, Experiment};
use crate::plant::{self, control_unit, Measured, Plant};
use crate::Error;

/// Shaping of the regulated outputs (the experiment's, or a trade-off sweep's override).
#[derive(Debug, Clone)]
pub struct Shaping {
    pub alpha: Alpha,
    pub effort_weight: f64,
    /// The design plant's sensor noise gains over the sensors' `noise_gain` (1: as
    /// configured; larger: the design trusts the sensors less, a lower controller bandwidth).
    /// The runs keep the configured gains.
    pub noise_scale: f64,
}

impl Shaping {
    pub fn of(exp: &Experiment) -> Self {
        Self {
            alpha: exp.regulated.alpha.clone(),
            effort_weight: exp.regulated.effort_weight,
            noise_scale: 1.0,
        }
    }
}

/// `model` with its sensor noise gains times `scale` (the design plant of a
/// [`Shaping::noise_scale`]).
pub fn noise_scaled(model: &StructuralModel, scale: f64) -> StructuralModel {
    let mut m = model.clone();
    m.sensor_noise = &m.sensor_noise * faer::Scale(scale);
    m
}

/// Regulated outputs z = C1 x + D12 u (plumb-sync `RegulatedOutputs`):
/// `w_d (I + alpha T) q` (synchronised; `w_d q` otherwise), `w_drift T q` when the drift
/// weight is positive, and `w_e u` (seed eq. 3-4).
pub fn regulated(
    exp: &Experiment,
    sync: bool,
    shaping: &Shaping,
    nu: usize,
) -> Result<plumb_sync::Regulated, plumb_sync::SyncError> {
    let n = exp.structure.nfloors();
    let reg = &exp.regulated;
    let mut b = plumb_sync::RegulatedOutputs::new(n, nu);
    if reg.displacement_weight > 0.0 {
        b = if sync {
            b.coupled_error(shaping.alpha.clone(), reg.displacement_weight)
        } else {
            b.displacement(reg.displacement_weight)
        };
    }
    if reg.drift_weight > 0.0 {
        b = b.drift(reg.drift_weight);
    }
    b.effort(shaping.effort_weight).build()
}

/// A designed controller with the numbers summary.json reports of its design. The
/// assessments of a design (its fragility, its mu analysis, its nominal loop's verdict) are
/// their own values ([`crate::units::Assessed`]), never written back into it.
#[derive(Debug, Clone)]
pub struct Designed {
    /// Index of the controller in the experiment.
    pub index: usize,
    /// The regulated outputs it was designed for (None for `none`).
    pub z: Option<plumb_sync::Regulated>,
    pub measured: Measured,
    /// The generalised plant it was designed on (None for `none`).
    pub plant: Option<Plant>,
    /// u = K y (positive feedback), None for `none`.
    pub controller: Option<StateSpace>,
    pub gamma: Option<f64>,
    pub gamma_opt: Option<f64>,
    /// The final bracket of the gamma iteration `(highest level failing, gamma_opt)` and the
    /// number of levels it tried (H-infinity designs with the iteration).
    pub bracket: Option<(f64, f64)>,
    pub levels: Option<usize>,
    pub achieved_hinf_norm: Option<f64>,
    /// Stability of the run loop on the nominal building.
    pub closed_loop_stable: bool,
    /// The controller's fastest pole (rad/s; 0 for a static one) and its stability.
    pub fastest_pole: Option<f64>,
    pub controller_stable: Option<bool>,
    /// What the H-infinity conditioning step did (H-infinity designs).
    pub conditioning: Option<crate::summary::ConditioningSummary>,
    /// The reduction of `order = k`.
    pub reduction: Option<crate::summary::ReductionSummary>,
    /// The digital controller of `sample_time_s`: the runs simulate the sampled-data loop.
    pub digital: Option<plumb_lti::DigitalController>,
    /// The spectral radius of the digital controller's sampled loop on the nominal building
    /// (its stability verdict, `closed_loop_stable`).
    pub sampled_spectral_radius: Option<f64>,
    /// The D-K iteration of a `mu` design (reported with the mu analysis of the design,
    /// [`crate::mu::analyse`]).
    pub dk: Option<crate::summary::DkSummary>,
    /// The effort weight the design was made with, and the design's forces
    /// ([`crate::robustness`]).
    pub effort: Option<crate::summary::EffortSummary>,
    /// Robust stability on `[controller_fragility]`'s box ([`crate::robustness`]).
    pub robustness: Option<crate::summary::RobustnessSummary>,
    /// The levels the robust H-infinity step examined (plumb-robust `robust_hinfsyn`) and
    /// whether it raised the level.
    pub robust_levels: Option<(bool, Vec<plumb_robust::LevelTried>)>,
}

impl Designed {
    /// The plant of a run on `model`: the design's measurements and regulated outputs, with
    /// the unmodelled input f (it may act in any run, robust design or not).
    pub fn run_plant(&self, exp: &Experiment, model: &StructuralModel) -> Result<Plant, Error> {
        plant::plant(exp, model, self.z.as_ref(), true, self.measured)
    }

    /// The closed loop of this controller with the building `model`.
    pub fn run_loop(
        &self,
        exp: &Experiment,
        model: &StructuralModel,
        device: &Device,
    ) -> Result<RunLoop, Error> {
        self.loop_on(exp, model, device, None)
    }

    /// The closed loop on the nominal `model`, with the `[yielding]` building when the
    /// experiment has one.
    pub fn nominal_loop(
        &self,
        exp: &Experiment,
        model: &StructuralModel,
        device: &Device,
    ) -> Result<RunLoop, Error> {
        self.loop_on(exp, model, device, Some(&exp.structure.building))
    }

    fn loop_on(
        &self,
        exp: &Experiment,
        model: &StructuralModel,
        device: &Device,
        yielding: Option<&plumb_structure::ShearBuilding>,
    ) -> Result<RunLoop, Error> {
        let p = self.run_plant(exp, model)?;
        let k = self.controller.as_ref();
        let unit = control_unit(exp);
        let c = &exp.controllers[self.index];
        let lp = RunLoop::new(model, &p, k, device, &unit)
            .and_then(|lp| match &self.digital {
                Some(dc) => lp.with_digital(model, &p, dc, &unit),
                None => Ok(lp),
            })
            .and_then(|lp| {
                let dc = self.digital.as_ref();
                let ev = crate::evaluation::Evaluation::new(
                    exp, model, &p, k, dc, device, &unit, yielding,
                )?;
                Ok(lp.with_evaluation(ev))
            });
        lp.map_err(|e| Error::Simulation {
            origin: Box::new(c.origin.clone()),
            run: c.name.clone(),
            detail: format!("closed loop: {e}"),
        })
    }
}

/// A design failure of controller `c`, with what to try.
pub fn failed(c: &Controller, what: &str, e: &dyn std::fmt::Display, hint: &str) -> Error {
    Error::Design {
        origin: Box::new(c.origin.clone()),
        controller: c.name.clone(),
        detail: format!("{what}: {e}"),
        hint: hint.to_owned(),
    }
}

/// The box a design must hold and the options of the robust level step.
#[derive(Debug, Clone)]
pub struct Target {
    pub uncertainty: plumb_structure::ParametricUncertainty,
    pub stiffness: f64,
    pub mass: f64,
    pub level: plumb_robust::RobustLevelOptions,
}

//! Controller design: the regulated outputs, the generalised plant each controller is
//! designed on, and the synthesis (H-infinity with gamma iteration, H2/LQG, LQR).

use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;
use plumb_sync::Alpha;
use plumb_synthesis::{HinfOptions, SynthesisError};

use crate::closed_loop::RunLoop;
use crate::config::Device;
use crate::config::{Controller, Design, Experiment};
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

/// A designed controller with the numbers summary.json reports.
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
    pub conditioning: Option<crate::buildable::ConditioningSummary>,
    /// The reduction of `order = k`.
    pub reduction: Option<crate::buildable::ReductionSummary>,
    /// The digital controller of `sample_time_s`: the runs simulate the sampled-data loop.
    pub digital: Option<plumb_lti::DigitalController>,
    /// `[controller_fragility]`: the closed loop on perturbed buildings.
    pub fragility: Option<crate::perturbed::FragilitySummary>,
    /// The D-K iteration of a `mu` design (moved into `mu` by [`crate::mu::analyse`]).
    pub dk: Option<crate::mu::DkSummary>,
    /// Robust stability against a `mu` controller's box ([`crate::mu::analyse`]).
    pub mu: Option<crate::mu::MuSummary>,
    /// The effort weight the design was made with, and the design's forces
    /// ([`crate::robustness`]).
    pub effort: Option<crate::robustness::EffortSummary>,
    /// Robust stability on `[controller_fragility]`'s box ([`crate::robustness`]).
    pub robustness: Option<crate::robustness::RobustnessSummary>,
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
        let on_yielding = exp
            .runs
            .iter()
            .any(|r| r.controller == self.index && crate::evaluation::on_yielding(exp, *r));
        let lp = RunLoop::new(model, &p, k, device, &unit)
            .and_then(|lp| match &self.digital {
                Some(dc) => lp.with_digital(model, &p, dc, &unit),
                None => Ok(lp),
            })
            .and_then(|lp| {
                let devices = matches!(device, Device::Evaluation(_));
                if self.digital.is_some() && (devices || (yielding.is_some() && on_yielding)) {
                    return Err(plumb_sim::SimError::InvalidOption {
                        what: "sample_time_s",
                        detail: "a digital controller runs through linear actuators on the linear building only".into(),
                    });
                }
                let ev = crate::evaluation::Evaluation::new(exp, model, &p, k, device, &unit, yielding)?;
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
pub(crate) fn failed(c: &Controller, what: &str, e: &dyn std::fmt::Display, hint: &str) -> Error {
    Error::Design {
        origin: Box::new(c.origin.clone()),
        controller: c.name.clone(),
        detail: format!("{what}: {e}"),
        hint: hint.to_owned(),
    }
}

/// What to try when a synthesis fails.
fn synthesis_hint(e: &SynthesisError) -> &'static str {
    match e {
        SynthesisError::NoFeasibleLevel { .. } => {
            "raise `gamma_max`, or check that the actuators can act on what the weights regulate"
        }
        SynthesisError::Infeasible { .. } => {
            "a `backoff` closer to 1 builds the controller nearer the verified optimum"
        }
        SynthesisError::NotStabilisable { .. } => {
            "add actuators (`actuators.stories`) that reach every mode of the building"
        }
        SynthesisError::NotDetectable { .. } => {
            "add sensors (`sensors.floors`) that see every mode of the building"
        }
        SynthesisError::D12RankDeficient { .. } => "give every control a positive effort weight",
        SynthesisError::D21RankDeficient { .. } => "give every sensor a positive `noise_gain`",
        _ => "check the weights, the actuators and the sensors of the design plant",
    }
}

/// Designs controller `index` on the (nominal) model.
pub fn design(
    exp: &Experiment,
    model: &StructuralModel,
    index: usize,
    shaping: &Shaping,
) -> Result<Designed, Error> {
    design_from(exp, model, index, shaping, None)
}

/// [`design`] with the gamma iteration of an H-infinity design started from `bracket`
/// (hinfsyn's `bracket_hint`; e.g. the final bracket of a similar plant's design), unless the
/// controller has a fixed `gamma` or its own hint.
pub fn design_from(
    exp: &Experiment,
    model: &StructuralModel,
    index: usize,
    shaping: &Shaping,
    bracket: Option<(f64, f64)>,
) -> Result<Designed, Error> {
    design_with(exp, model, index, shaping, bracket, None)
}

/// [`design_from`] with robust stability on `target`'s box as a criterion of an H-infinity
/// design's level (plumb-robust `robust_hinfsyn`; other kinds are designed as without it).
pub fn design_with(
    exp: &Experiment,
    model: &StructuralModel,
    index: usize,
    shaping: &Shaping,
    bracket: Option<(f64, f64)>,
    target: Option<&crate::robustness::Target>,
) -> Result<Designed, Error> {
    let c = &exp.controllers[index];
    let scaled;
    let model = if shaping.noise_scale == 1.0 {
        model
    } else {
        scaled = noise_scaled(model, shaping.noise_scale);
        &scaled
    };
    if let Design::ClippedOptimal { primary } = c.design {
        // The primary's design (its reduced controller, if any, but continuous: the MR loop
        // is integrated with error control); the MR dampers are this controller's device.
        let mut d = design_with(exp, model, primary, shaping, bracket, target)?;
        d.index = index;
        d.digital = None;
        return Ok(d);
    }
    let nu = model.ncontrols();
    let measured = match c.design {
        Design::Lqr => Measured::State,
        _ => Measured::Sensors,
    };
    let mut d = Designed {
        index,
        z: None,
        measured,
        plant: None,
        controller: None,
        gamma: None,
        gamma_opt: None,
        bracket: None,
        levels: None,
        achieved_hinf_norm: None,
        closed_loop_stable: false,
        fastest_pole: None,
        controller_stable: None,
        conditioning: None,
        reduction: None,
        digital: None,
        fragility: None,
        dk: None,
        mu: None,
        effort: None,
        robustness: None,
        robust_levels: None,
    };
    if !matches!(c.design, Design::None) {
        let z = regulated(exp, c.sync, shaping, nu).map_err(|e| {
            failed(
                c,
                "regulated outputs",
                &e,
                "check the weights of [regulated]",
            )
        })?;
        let p = plant::plant(exp, model, Some(&z), c.robust, measured)?;
        let (k, gamma, gamma_opt, achieved) = match &c.design {
            Design::Hinf(opts) => {
                let warm;
                let opts = match bracket {
                    Some(b) if opts.gamma.is_none() && opts.bracket_hint.is_none() => {
                        warm = opts.clone().with_bracket_hint(b);
                        &warm
                    }
                    _ => opts,
                };
                let sol = match target {
                    Some(t) if opts.gamma.is_none() => {
                        let (sol, levels) = robust_hinf(exp, c, &z, opts, t, shaping.noise_scale)?;
                        d.robust_levels = Some(levels);
                        sol
                    }
                    _ => hinf(c, &p, opts)?,
                };
                if opts.gamma.is_none() {
                    d.bracket = Some(sol.diagnostics.bracket);
                    d.levels = Some(sol.diagnostics.iterations);
                }
                d.conditioning = Some(crate::buildable::conditioning_summary(
                    &sol.conditioning,
                    sol.gamma,
                    sol.gamma_opt,
                ));
                (
                    sol.controller,
                    Some(sol.gamma),
                    Some(sol.gamma_opt),
                    Some(sol.achieved_norm),
                )
            }
            Design::Mu(mu) => {
                let (k, dk) = crate::mu::synthesise(exp, c, mu, &z)?;
                d.dk = Some(dk);
                (k, None, None, None)
            }
            Design::Lqg => {
                let sol = plumb_synthesis::h2syn(&p.sys, p.nmeas, p.ncon)
                    .map_err(|e| failed(c, "H2 synthesis", &e, synthesis_hint(&e)))?;
                // The H-infinity norm of the design closed loop w -> z (infinite, so none,
                // when it is unstable).
                let achieved = if sol.closed_loop_stable {
                    sol.closed_loop.hinf_norm().ok().map(|h| h.norm)
                } else {
                    None
                };
                (sol.controller, None, None, achieved)
            }
            _ => (lqr(c, &p)?, None, None, None),
        };
        d.z = Some(z);
        d.plant = Some(p);
        d.controller = Some(k);
        d.gamma = gamma;
        d.gamma_opt = gamma_opt;
        d.achieved_hinf_norm = achieved;
        if matches!(c.design, Design::Lqr | Design::Mu(_)) {
            d.achieved_hinf_norm = design_loop_norm(exp, model, &d)?;
        }
        crate::buildable::finish(exp, &mut d)?;
    }
    // Stability of the run loop on the nominal building, checked here independently of the
    // synthesis.
    let run = d.run_loop(exp, model, &Device::Linear)?;
    d.closed_loop_stable = run.is_stable().map_err(|e| {
        failed(
            c,
            "eigenvalues of the closed loop",
            &e,
            "report this as a bug",
        )
    })?;
    Ok(d)
}

/// H-infinity synthesis; a fixed level that fails is reported with the optimum found by the
/// gamma iteration.
fn hinf(
    c: &Controller,
    p: &Plant,
    opts: &HinfOptions,
) -> Result<plumb_synthesis::HinfSolution, Error> {
    plumb_synthesis::hinfsyn(&p.sys, p.nmeas, p.ncon, opts).map_err(|e| match (&e, opts.gamma) {
        (SynthesisError::Infeasible { diagnostics, .. }, Some(g)) => {
            let mut iterate = opts.clone();
            iterate.gamma = None;
            let gamma_opt = plumb_synthesis::hinfsyn(&p.sys, p.nmeas, p.ncon, &iterate)
                .ok()
                .map(|s| s.gamma_opt);
            Error::InfeasibleGamma {
                origin: Box::new(c.origin.clone()),
                controller: c.name.clone(),
                gamma: g,
                gamma_opt,
                detail: diagnostics.failure_text(),
            }
        }
        _ => failed(c, "H-infinity synthesis", &e, synthesis_hint(&e)),
    })
}

/// hinfsyn with robust stability of `t`'s box as a criterion of the level (plumb-robust
/// `robust_hinfsyn` on the uncertain generalised plant of the same regulated outputs): the
/// solution and the levels examined.
fn robust_hinf(
    exp: &Experiment,
    c: &Controller,
    z: &plumb_sync::Regulated,
    opts: &HinfOptions,
    t: &crate::robustness::Target,
    noise_scale: f64,
) -> Result<
    (
        plumb_synthesis::HinfSolution,
        (bool, Vec<plumb_robust::LevelTried>),
    ),
    Error,
> {
    let mut um = crate::mu::uncertain_model(exp, c, &t.uncertainty)?;
    if noise_scale != 1.0 {
        um.nominal = noise_scaled(&um.nominal, noise_scale);
    }
    let up = crate::mu::uncertain_plant(exp, c, &um, z)?;
    let r = plumb_robust::robust_hinfsyn(&up.plant, up.ndelta(), up.nmeas, up.ncon, opts, &t.level)
        .map_err(|e| match e {
            plumb_robust::RobustError::Synthesis { source, .. } => {
                failed(c, "H-infinity synthesis", &source, synthesis_hint(&source))
            }
            e => failed(c, "robust H-infinity level", &e, "report this as a bug"),
        })?;
    Ok((r.solution, (r.raised, r.levels)))
}

/// The H-infinity norm of the design loop w -> z, None when it is unstable.
fn design_loop_norm(
    exp: &Experiment,
    model: &StructuralModel,
    d: &Designed,
) -> Result<Option<f64>, Error> {
    let c = &exp.controllers[d.index];
    let (Some(p), Some(k)) = (&d.plant, &d.controller) else {
        return Ok(None);
    };
    let lp = RunLoop::new(model, p, Some(k), &Device::Linear, &control_unit(exp))
        .map_err(|e| failed(c, "design closed loop", &e, "report this as a bug"))?;
    if !lp.is_stable().unwrap_or(false) {
        return Ok(None);
    }
    Ok(lp
        .regulated()
        .ok()
        .and_then(|cl| cl.hinf_norm().ok())
        .map(|h| h.norm))
}

/// LQR: the state feedback minimising the integral of z'z (Q = C1'C1, R = D12'D12,
/// S = C1'D12), written as the static controller u = -K x on y = x.
fn lqr(c: &Controller, p: &Plant) -> Result<StateSpace, Error> {
    let part = p
        .sys
        .partition(p.nmeas, p.ncon)
        .map_err(|e| failed(c, "plant partition", &e, "report this as a bug"))?;
    let q = part.c1.transpose() * &part.c1;
    let r = part.d12.transpose() * &part.d12;
    let sm = part.c1.transpose() * &part.d12;
    let sol = plumb_synthesis::lqr(
        part.a.as_ref(),
        part.b2.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(sm.as_ref()),
    )
    .map_err(|e| failed(c, "LQR", &e, synthesis_hint(&e)))?;
    StateSpace::gain(sol.k * faer::Scale(-1.0))
        .map_err(|e| failed(c, "LQR gain", &e, "report this as a bug"))
}

//! Controller design: the regulated outputs, the generalised plant each controller is
//! designed on, and the synthesis (H-infinity with gamma iteration, H2/LQG, LQR).

use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;
use plumb_synthesis::{HinfOptions, SynthesisError};

use crate::closed_loop::RunLoop;
use crate::config::Device;
use crate::config::{Controller, Design, Experiment};
use crate::plant::{self, control_unit, Measured, Plant};
use crate::Error;

pub use crate::designed::{failed, noise_scaled, regulated, Designed, Shaping};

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
    target: Option<&crate::designed::Target>,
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
        sampled_spectral_radius: None,
        dk: None,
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
    d.sampled_spectral_radius = run.spectral_radius().transpose().map_err(|e| {
        failed(
            c,
            "eigenvalues of the sampled closed loop",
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
    t: &crate::designed::Target,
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
    let r = plumb_robust::robust_hinfsyn_with(
        &up.plant,
        up.ndelta(),
        up.nmeas,
        up.ncon,
        opts,
        &t.level,
    )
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

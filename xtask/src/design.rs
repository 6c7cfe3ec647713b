//! Controller design: regulated outputs, the generalised plant each controller is designed
//! on, and the synthesis (H-infinity with gamma iteration, H2/LQG, LQR).

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;

use crate::closed::{self, Measured};
use crate::config::{AlphaSpec, ControllerKind, ControllerSpec, Experiment};
use crate::Error;

/// Shaping of the regulated outputs (the experiment's, or a trade-off sweep's override).
#[derive(Debug, Clone, PartialEq)]
pub struct Shaping {
    pub alpha: AlphaSpec,
    pub effort_weight: f64,
}

impl Shaping {
    pub fn of(exp: &Experiment) -> Self {
        Self {
            alpha: exp.regulated.alpha.clone(),
            effort_weight: exp.regulated.effort_weight,
        }
    }
}

/// The plumb-sync alpha of a validated alpha spec.
pub fn alpha_of(a: &AlphaSpec) -> plumb_sync::Alpha {
    match a {
        AlphaSpec::Scalar(x) => plumb_sync::Alpha::Scalar(*x),
        AlphaSpec::PerStory(v) => plumb_sync::Alpha::PerStory(v.clone()),
        AlphaSpec::Matrix(m) => {
            let n = m.len();
            plumb_sync::Alpha::Matrix(Mat::from_fn(n, n, |i, j| m[i][j]))
        }
    }
}

/// Regulated outputs z = C1 x + D12 u (plumb-sync `RegulatedOutputs`):
/// `w_d (I + alpha T) q` (synchronised; `w_d q` otherwise), `w_drift T q` when the drift
/// weight is positive, and `w_e u` (seed eq. 3-4; DESIGN.md's preset).
pub fn regulated(
    exp: &Experiment,
    sync: bool,
    shaping: &Shaping,
    nu: usize,
) -> Result<plumb_sync::Regulated, String> {
    let n = exp.structure.nfloors();
    let reg = &exp.regulated;
    let mut b = plumb_sync::RegulatedOutputs::new(n, nu);
    if reg.displacement_weight > 0.0 {
        b = if sync {
            b.coupled_error(alpha_of(&shaping.alpha), reg.displacement_weight)
        } else {
            b.displacement(reg.displacement_weight)
        };
    }
    if reg.drift_weight > 0.0 {
        b = b.drift(reg.drift_weight);
    }
    b.effort(shaping.effort_weight)
        .build()
        .map_err(|e| format!("regulated outputs: {e}"))
}

/// A designed controller with the numbers summary.json reports.
#[derive(Debug, Clone)]
pub struct Designed {
    pub spec: ControllerSpec,
    /// The generalised plant the controller was designed on (None for `none`).
    pub plant: Option<StateSpace>,
    pub nmeas: usize,
    pub ncon: usize,
    /// u = K y (positive feedback), None for `none`.
    pub controller: Option<StateSpace>,
    pub measured: Measured,
    pub gamma: Option<f64>,
    pub gamma_opt: Option<f64>,
    pub achieved_hinf_norm: Option<f64>,
    pub closed_loop_stable: bool,
}

impl Designed {
    pub fn feedback(&self) -> Option<(&StateSpace, Measured)> {
        self.controller.as_ref().map(|k| (k, self.measured))
    }
}

fn derr(name: &str) -> impl Fn(String) -> Error + '_ {
    move |detail| Error::Design {
        controller: name.to_owned(),
        detail,
    }
}

/// The generalised plant of a controller: w = [a_g; sensor noise; f if robust], u = controls;
/// z = regulated outputs; y = sensors (or the full state for LQR).
pub fn design_plant(
    exp: &Experiment,
    model: &StructuralModel,
    spec: &ControllerSpec,
    shaping: &Shaping,
) -> Result<StateSpace, Error> {
    let nu = model.ncontrols();
    let plumb_sync::Regulated { c1, d12, names, .. } =
        regulated(exp, spec.sync, shaping, nu).map_err(derr(&spec.name))?;
    let extra: Vec<(String, Mat<f64>)> = if spec.robust {
        vec![("f_unmodelled".to_owned(), crate::model::bf_column(exp))]
    } else {
        vec![]
    };
    let p = model
        .generalised_plant(&extra, &c1, &d12, &names)
        .map_err(|e| Error::Structure {
            context: format!("generalised plant of `{}`", spec.name),
            source: e,
        })?;
    if spec.kind != ControllerKind::Lqr {
        return Ok(p);
    }
    // LQR: measurements = the full state, no noise or feedthrough.
    let nx = model.nstates();
    let nz = names.len();
    let nw = p.ninputs() - nu;
    let c = Mat::from_fn(nz + nx, nx, |i, j| {
        if i < nz {
            p.c[(i, j)]
        } else if i - nz == j {
            1.0
        } else {
            0.0
        }
    });
    let d = Mat::from_fn(
        nz + nx,
        nw + nu,
        |i, j| if i < nz { p.d[(i, j)] } else { 0.0 },
    );
    let outs: Vec<String> = names
        .iter()
        .cloned()
        .chain(model.names.states.iter().cloned())
        .collect();
    StateSpace::new(p.a.clone(), p.b.clone(), c, d)
        .and_then(|s| s.with_input_names(p.input_names.clone()))
        .and_then(|s| s.with_output_names(outs))
        .map_err(|e| derr(&spec.name)(e.to_string()))
}

/// Designs one controller on the (nominal) model.
pub fn design(
    exp: &Experiment,
    model: &StructuralModel,
    spec: &ControllerSpec,
    shaping: &Shaping,
) -> Result<Designed, Error> {
    let nu = model.ncontrols();
    let bf = crate::model::bf_column(exp);
    if spec.kind == ControllerKind::None {
        let cl = closed::physical_loop(model, &bf, None).map_err(derr(&spec.name))?;
        return Ok(Designed {
            spec: spec.clone(),
            plant: None,
            nmeas: 0,
            ncon: 0,
            controller: None,
            measured: Measured::Sensors,
            gamma: None,
            gamma_opt: None,
            achieved_hinf_norm: None,
            closed_loop_stable: closed::is_stable(&cl)?,
        });
    }
    let p = design_plant(exp, model, spec, shaping)?;
    let (nmeas, measured) = match spec.kind {
        ControllerKind::Lqr => (model.nstates(), Measured::State),
        _ => (model.nsensors(), Measured::Sensors),
    };
    let (k, gamma, gamma_opt, achieved) = match spec.kind {
        ControllerKind::Hinf => {
            let opts = plumb_synthesis::HinfOptions {
                gamma: spec.gamma,
                rel_tol: spec.gamma_tol,
                backoff: spec.backoff,
                gamma_max: spec.gamma_max,
                ..Default::default()
            };
            let sol = plumb_synthesis::hinfsyn(&p, nmeas, nu, &opts).map_err(|e| {
                match (&e, spec.gamma) {
                    (plumb_synthesis::SynthesisError::Infeasible { .. }, Some(g)) => {
                        Error::InfeasibleGamma {
                            controller: spec.name.clone(),
                            gamma: g,
                            detail: e.to_string(),
                        }
                    }
                    _ => derr(&spec.name)(format!("H-infinity synthesis: {e}")),
                }
            })?;
            (
                sol.controller,
                Some(sol.gamma),
                Some(sol.gamma_opt),
                Some(sol.achieved_norm),
            )
        }
        ControllerKind::Lqg | ControllerKind::Lqr => {
            let k = h2_or_lqr(&p, nmeas, nu, spec)?;
            (k, None, None, None)
        }
        ControllerKind::None => unreachable!("handled above"),
    };
    // Stability of the closed loop on the design plant's own model (the truth plant with the
    // nominal parameters): checked here, independently of the synthesis.
    let cl = closed::physical_loop(model, &bf, Some((&k, measured))).map_err(derr(&spec.name))?;
    let stable = closed::is_stable(&cl)?;
    let achieved = match achieved {
        Some(a) => Some(a),
        None => closed_loop_hinf(&p, &k, nmeas, nu).ok().flatten(),
    };
    Ok(Designed {
        spec: spec.clone(),
        plant: Some(p),
        nmeas,
        ncon: nu,
        controller: Some(k),
        measured,
        gamma,
        gamma_opt,
        achieved_hinf_norm: achieved,
        closed_loop_stable: stable,
    })
}

/// The H-infinity norm of the design closed loop w -> z (plumb-lti's Bruinsma-Steinbuch
/// `hinf_norm`; None when the loop is unstable, where the norm is infinite).
fn closed_loop_hinf(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> Result<Option<f64>, String> {
    let cl = closed::lft_lower(p, k, nmeas, ncon)?;
    if !closed::is_stable(&cl).map_err(|e| e.to_string())? {
        return Ok(None);
    }
    cl.hinf_norm()
        .map(|h| Some(h.norm))
        .map_err(|e| e.to_string())
}

/// H2/LQG (`lqg`, plumb-synthesis `h2syn`: w taken as unit white noise) or LQR (`lqr`: the
/// state feedback minimising the integral of z'z, Q = C1'C1, R = D12'D12, S = C1'D12; the
/// controller is the static gain u = -K x, written as a state-less system on y = x).
fn h2_or_lqr(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    spec: &ControllerSpec,
) -> Result<StateSpace, Error> {
    let fail = |what: &str, e: plumb_synthesis::SynthesisError| Error::Design {
        controller: spec.name.clone(),
        detail: format!("{what}: {e}"),
    };
    match spec.kind {
        ControllerKind::Lqg => Ok(plumb_synthesis::h2syn(p, nmeas, ncon)
            .map_err(|e| fail("H2 synthesis", e))?
            .controller),
        _ => {
            let part = p.partition(nmeas, ncon).map_err(|e| Error::Design {
                controller: spec.name.clone(),
                detail: e.to_string(),
            })?;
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
            .map_err(|e| fail("LQR", e))?;
            let dk = sol.k * faer::Scale(-1.0);
            StateSpace::gain(dk).map_err(|e| Error::Design {
                controller: spec.name.clone(),
                detail: e.to_string(),
            })
        }
    }
}

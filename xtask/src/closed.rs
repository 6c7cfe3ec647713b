//! Closed loops of the truth building with a designed controller, by the libraries:
//! plumb-structure's `StructuralModel::physical_plant` (inputs `[a_g; v; f; u]` equal to the
//! generalised plant's, outputs `[physical; y]`) closed with plumb-lti's
//! `StateSpace::lft_lower` (lower LFT with D22, Zhou, Doyle, Glover, *Robust and Optimal
//! Control*, 1996, sec. 10.1), and plumb-lti's spectral abscissa for stability.

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;

use crate::Error;

/// How a controller reads the building.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measured {
    /// The model's sensors (with their noise inputs).
    Sensors,
    /// The full state x = [q; q'] (LQR).
    State,
}

/// Number of physical output rows of the truth plant: q (n), absolute acceleration (n),
/// drift (n), actuator force in N (nu).
pub fn nphysical(model: &StructuralModel) -> usize {
    3 * model.nfloors() + model.ncontrols()
}

/// Rows of `StructuralModel::physical_plant` kept as the runner's physical outputs
/// [q; a_abs; drift; force] (the library's velocity rows n..2n are not part of the runner's
/// output contract).
fn physical_rows(model: &StructuralModel) -> Vec<usize> {
    let n = model.nfloors();
    (0..n).chain(2 * n..4 * n + model.ncontrols()).collect()
}

/// The truth plant: inputs [a_g; v (one per sensor); f; u], outputs [q; a_abs; drift;
/// force (N); y], y the measurements the controller reads (the sensors, or the state x).
pub fn truth_plant(
    model: &StructuralModel,
    bf: &Mat<f64>,
    measured: Measured,
) -> Result<StateSpace, String> {
    let full = model
        .physical_plant(&[("f".to_string(), bf.clone())])
        .map_err(|e| e.to_string())?;
    let nfull = full.noutputs();
    let mut rows = physical_rows(model);
    match measured {
        Measured::Sensors => {
            rows.extend(nfull - model.nsensors()..nfull);
            full.select_outputs(&rows).map_err(|e| e.to_string())
        }
        Measured::State => {
            let phys = full.select_outputs(&rows).map_err(|e| e.to_string())?;
            let (np, nx, nin) = (phys.noutputs(), phys.nstates(), phys.ninputs());
            let c = Mat::from_fn(np + nx, nx, |i, j| {
                if i < np {
                    phys.c[(i, j)]
                } else if i - np == j {
                    1.0
                } else {
                    0.0
                }
            });
            let d = Mat::from_fn(
                np + nx,
                nin,
                |i, j| if i < np { phys.d[(i, j)] } else { 0.0 },
            );
            StateSpace::new(phys.a.clone(), phys.b.clone(), c, d).map_err(|e| e.to_string())
        }
    }
}

/// The closed loop [a_g; v; f] -> [q; a_abs; drift; force] of the truth plant with an optional
/// controller (None: u = 0, the uncontrolled building).
pub fn physical_loop(
    model: &StructuralModel,
    bf: &Mat<f64>,
    controller: Option<(&StateSpace, Measured)>,
) -> Result<StateSpace, String> {
    let nu = model.ncontrols();
    match controller {
        None => {
            let t = truth_plant(model, bf, Measured::Sensors)?;
            let np = nphysical(model);
            let nw = t.ninputs() - nu;
            t.select_outputs(&(0..np).collect::<Vec<_>>())
                .and_then(|s| s.select_inputs(&(0..nw).collect::<Vec<_>>()))
                .map_err(|e| e.to_string())
        }
        Some((k, measured)) => {
            let t = truth_plant(model, bf, measured)?;
            let nmeas = t.noutputs() - nphysical(model);
            lft_lower(&t, k, nmeas, nu)
        }
    }
}

/// The closed loop w -> z of plant `p` (last `nmeas` outputs measured, last `ncon` inputs
/// controlled) with controller `k` (u = K y, positive feedback): plumb-lti's
/// `StateSpace::lft_lower`, errors as strings.
pub fn lft_lower(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> Result<StateSpace, String> {
    p.lft_lower(k, nmeas, ncon).map_err(|e| e.to_string())
}

/// Asymptotic stability of `sys`: its spectral abscissa (plumb-lti, eigenvalues of the
/// balanced A) strictly below -1e-12 times the largest entry of A.
pub fn is_stable(sys: &StateSpace) -> Result<bool, Error> {
    let scale = sys.a.as_ref().norm_max().max(1e-300);
    let abscissa = sys.spectral_abscissa().map_err(|e| Error::Design {
        controller: String::new(),
        detail: format!("eigenvalues of the closed loop failed: {e}"),
    })?;
    Ok(abscissa < -1e-12 * scale)
}

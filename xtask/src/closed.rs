//! Closed loops: the lower linear fractional transformation of a plant and a controller, the
//! truth plant whose outputs are the physical responses, stability, and one simulated run.
//!
//! Lower LFT with direct feedthrough D22 (Zhou, Doyle, Glover, *Robust and Optimal Control*,
//! 1996, sec. 10.1): with u = K y, K = (Ak, Bk, Ck, Dk) and E = (I - Dk D22)^-1,
//!
//! ```text
//!   u   = E (Dk C2 x + Ck xk + Dk D21 w)
//!   Acl = [A + B2 E Dk C2,          B2 E Ck
//!          Bk (C2 + D22 E Dk C2),   Ak + Bk D22 E Ck]
//!   Bcl = [B1 + B2 E Dk D21;  Bk (I + D22 E Dk) D21]
//!   Ccl = [C1 + D12 E Dk C2,  D12 E Ck],   Dcl = D11 + D12 E Dk D21
//! ```

use faer::linalg::solvers::Solve;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;

use crate::Error;

fn block(rows: &[&[&Mat<f64>]]) -> Mat<f64> {
    let nr: usize = rows.iter().map(|r| r[0].nrows()).sum();
    let nc: usize = rows[0].iter().map(|b| b.ncols()).sum();
    let mut out = Mat::zeros(nr, nc);
    let mut r0 = 0;
    for r in rows {
        let mut c0 = 0;
        let h = r[0].nrows();
        for b in *r {
            for j in 0..b.ncols() {
                for i in 0..b.nrows() {
                    out[(r0 + i, c0 + j)] = b[(i, j)];
                }
            }
            c0 += b.ncols();
        }
        r0 += h;
    }
    out
}

fn sub(m: &Mat<f64>, r0: usize, nr: usize, c0: usize, nc: usize) -> Mat<f64> {
    m.as_ref().submatrix(r0, c0, nr, nc).to_owned()
}

/// The closed loop w -> z of plant `p` (last `nmeas` outputs measured, last `ncon` inputs
/// controlled) with controller `k` (u = K y, positive feedback). Errors if I - Dk D22 is
/// singular (an ill-posed loop).
pub fn lft_lower(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> Result<StateSpace, String> {
    let n = p.nstates();
    let nk = k.nstates();
    let (nz, nw) = (p.noutputs() - nmeas, p.ninputs() - ncon);
    if k.ninputs() != nmeas || k.noutputs() != ncon {
        return Err(format!(
            "controller is {}x{} (outputs x inputs), the plant needs {ncon}x{nmeas}",
            k.noutputs(),
            k.ninputs()
        ));
    }
    let a = &p.a;
    let b1 = sub(&p.b, 0, n, 0, nw);
    let b2 = sub(&p.b, 0, n, nw, ncon);
    let c1 = sub(&p.c, 0, nz, 0, n);
    let c2 = sub(&p.c, nz, nmeas, 0, n);
    let d11 = sub(&p.d, 0, nz, 0, nw);
    let d12 = sub(&p.d, 0, nz, nw, ncon);
    let d21 = sub(&p.d, nz, nmeas, 0, nw);
    let d22 = sub(&p.d, nz, nmeas, nw, ncon);
    let (ak, bk, ck, dk) = (&k.a, &k.b, &k.c, &k.d);
    let i_u = Mat::<f64>::identity(ncon, ncon);
    let m = &i_u - dk * &d22;
    let lu = m.partial_piv_lu();
    let e = lu.solve(&i_u);
    let cond_ok = e.as_ref().norm_max().is_finite() && e.as_ref().norm_max() < 1e12;
    if !cond_ok {
        return Err("I - Dk D22 is singular: the feedback loop is ill-posed".into());
    }
    let edk = &e * dk;
    let ux = &edk * &c2; // u from x
    let uk = &e * ck; // u from xk
    let uw = &edk * &d21; // u from w
    let i_y = Mat::<f64>::identity(nmeas, nmeas);
    let yfac = &i_y + &d22 * &edk;
    let acl = block(&[
        &[&(a + &b2 * &ux), &(&b2 * &uk)],
        &[&(bk * &(&yfac * &c2)), &(ak + bk * &(&d22 * &uk))],
    ]);
    let bcl = block(&[&[&(&b1 + &b2 * &uw)], &[&(bk * &(&yfac * &d21))]]);
    let ccl = block(&[&[&(&c1 + &d12 * &ux), &(&d12 * &uk)]]);
    let dcl = &d11 + &d12 * &uw;
    let _ = nk;
    let names_in = p.input_names[..nw].to_vec();
    let names_out = p.output_names[..nz].to_vec();
    StateSpace::new(acl, bcl, ccl, dcl)
        .and_then(|s| s.with_input_names(names_in))
        .and_then(|s| s.with_output_names(names_out))
        .map_err(|e| e.to_string())
}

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

/// The truth plant: inputs [a_g; v (one per sensor); f; u], outputs [q; a_abs; drift;
/// force (N); y], y the measurements the controller reads.
pub fn truth_plant(
    model: &StructuralModel,
    bf: &Mat<f64>,
    measured: Measured,
) -> Result<StateSpace, String> {
    let nx = model.nstates();
    let nu = model.ncontrols();
    let ny = model.nsensors();
    let zero = |r, c| Mat::<f64>::zeros(r, c);
    let b = block(&[&[&model.b_ground, &zero(nx, ny), bf, &model.b_force]]);
    let (cp, dp) = (
        block(&[
            &[&model.displacement.0],
            &[&model.abs_acceleration.0],
            &[&model.drift.0],
            &[&model.story_force.0],
        ]),
        block(&[
            &[&model.displacement.1],
            &[&model.abs_acceleration.1],
            &[&model.drift.1],
            &[&model.story_force.1],
        ]),
    );
    let np = cp.nrows();
    let (c2, d2w, d22) = match measured {
        Measured::Sensors => (
            model.c_sensor.clone(),
            block(&[&[&zero(ny, 1), &model.sensor_noise, &zero(ny, 1)]]),
            model.d_sensor_force.clone(),
        ),
        Measured::State => (Mat::identity(nx, nx), zero(nx, 2 + ny), zero(nx, nu)),
    };
    let nm = c2.nrows();
    let c = block(&[&[&cp], &[&c2]]);
    let d = block(&[&[&zero(np, 2 + ny), &dp], &[&d2w, &d22]]);
    let _ = nm;
    StateSpace::new(model.a.clone(), b, c, d).map_err(|e| e.to_string())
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
            StateSpace::new(
                t.a.clone(),
                sub(&t.b, 0, t.nstates(), 0, nw),
                sub(&t.c, 0, np, 0, t.nstates()),
                sub(&t.d, 0, np, 0, nw),
            )
            .map_err(|e| e.to_string())
        }
        Some((k, measured)) => {
            let t = truth_plant(model, bf, measured)?;
            let nmeas = t.noutputs() - nphysical(model);
            lft_lower(&t, k, nmeas, nu)
        }
    }
}

/// Largest real part of the eigenvalues of `a` (-inf for an empty matrix).
pub fn spectral_abscissa(a: &Mat<f64>) -> Result<f64, Error> {
    if a.nrows() == 0 {
        return Ok(f64::NEG_INFINITY);
    }
    let ev = a.eigenvalues().map_err(|e| Error::Design {
        controller: String::new(),
        detail: format!("eigenvalues of the closed loop failed: {e:?}"),
    })?;
    Ok(ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}

/// Asymptotic stability: every eigenvalue strictly in the left half plane.
pub fn is_stable(a: &Mat<f64>) -> Result<bool, Error> {
    let scale = a.as_ref().norm_max().max(1e-300);
    Ok(spectral_abscissa(a)? < -1e-12 * scale)
}

//! H-infinity state feedback (the full-information problem with static gain), Zhou, Doyle and
//! Glover 1996, Theorem 16.9 (Doyle, Glover, Khargonekar, Francis 1989, sec. III), with a
//! general full-column-rank D12 and the cross term D12'C1: with `D12 = U [0; R12]`,
//! `U' C1 = [C1a; C1b]`, `B2~ = B2 R12^-1`,
//!
//! ```text
//!   (A - B2~ C1b)'X + X (A - B2~ C1b) - X (B2~ B2~' - gamma^-2 B1 B1') X + C1a'C1a = 0,
//!   u = F x,  F = -R12^-1 (B2~' X + C1b),
//! ```
//!
//! feasible iff the stabilising X exists and `X >= 0`; each accepted level is verified by the
//! stability and the H-infinity norm (plumb-lti) of `(A + B2 F, B1, C1 + D12 F, 0)`.

use faer::{Mat, Par};
use plumb_lti::StateSpace;
use plumb_riccati::{care_with, CareOptions};

use crate::checks::{check_stabilisable, control_axis};
use crate::hinf::{iterate, HinfDiagnostics, HinfOptions};
use crate::verified::{LevelDiagnostics, LevelFailure};
use plumb_dense::{
    check_finite, cols, hcat, mul, rows, scaled as scale, svd, symmetrise as sym, transposed as t,
};

use crate::linalg::sym_eig_range;
use crate::normalise::{apply_state_scaling, balance_states, scale_cols, scale_rows_inv, RANK_TOL};
use crate::SynthesisError;

/// Result of [`hinf_state_feedback`].
#[derive(Debug, Clone)]
pub struct HinfStateFeedback {
    /// The level the gain was built for.
    pub gamma: f64,
    /// The smallest feasible level found (the fixed gamma when one was given).
    pub gamma_opt: f64,
    /// State-feedback gain, u = F x.
    pub f: Mat<f64>,
    /// Riccati solution (original coordinates, normalised u).
    pub x: Mat<f64>,
    /// Verified closed-loop H-infinity norm.
    pub achieved_norm: f64,
    /// The closed loop w -> z.
    pub closed_loop: StateSpace,
    pub diagnostics: HinfDiagnostics,
}

struct Fi {
    a: Mat<f64>,
    b1: Mat<f64>,
    b2: Mat<f64>,
    c1: Mat<f64>,
    r12_inv: Mat<f64>,
    s: Vec<f64>,
}

/// [`hinf_state_feedback_with`] with the default [`HinfOptions`]: the gamma iteration to
/// 1e-4 relative on the balanced plant, the gain at gamma_opt (no back-off).
pub fn hinf_state_feedback(
    a: &Mat<f64>,
    b1: &Mat<f64>,
    b2: &Mat<f64>,
    c1: &Mat<f64>,
    d12: &Mat<f64>,
) -> Result<HinfStateFeedback, SynthesisError> {
    hinf_state_feedback_with(a, b1, b2, c1, d12, &HinfOptions::default())
}

/// H-infinity state feedback for `x' = A x + B1 w + B2 u`, `z = C1 x + D12 u`: the fixed level
/// `opts.gamma`, or the gamma iteration of [`crate::hinfsyn`] (same options).
pub fn hinf_state_feedback_with(
    a: &Mat<f64>,
    b1: &Mat<f64>,
    b2: &Mat<f64>,
    c1: &Mat<f64>,
    d12: &Mat<f64>,
    opts: &HinfOptions,
) -> Result<HinfStateFeedback, SynthesisError> {
    opts.validate()?;
    let n = a.nrows();
    let par = opts.parallelism.par(2 * n);
    let dim = |what, e: String, f: String| {
        Err(SynthesisError::Dimension {
            what,
            expected: e,
            found: f,
        })
    };
    if a.ncols() != n {
        return dim("A", "square".to_string(), format!("{}x{}", n, a.ncols()));
    }
    if b1.nrows() != n || b2.nrows() != n || c1.ncols() != n {
        return dim(
            "B1, B2 rows / C1 columns",
            format!("{n}"),
            format!("{}, {}, {}", b1.nrows(), b2.nrows(), c1.ncols()),
        );
    }
    let (nz, nu) = (c1.nrows(), b2.ncols());
    if d12.nrows() != nz || d12.ncols() != nu {
        return dim(
            "D12",
            format!("{nz}x{nu}"),
            format!("{}x{}", d12.nrows(), d12.ncols()),
        );
    }
    for (m, what) in [(a, "A"), (b1, "B1"), (b2, "B2"), (c1, "C1"), (d12, "D12")] {
        check_finite(m, what)?;
    }
    if nu == 0 {
        return Err(SynthesisError::Empty {
            what: "control input",
        });
    }
    if nz < nu {
        return Err(SynthesisError::D12RankDeficient {
            rows: nz,
            cols: nu,
            ratio: 0.0,
        });
    }
    let svd = svd(d12, par).map_err(|_| SynthesisError::Numerical { what: "SVD of D12" })?;
    let sv: Vec<f64> = (0..nu).map(|i| svd.s[i]).collect();
    let ratio = if sv[0] > 0.0 { sv[nu - 1] / sv[0] } else { 0.0 };
    if !(ratio > RANK_TOL) {
        return Err(SynthesisError::D12RankDeficient {
            rows: nz,
            cols: nu,
            ratio,
        });
    }
    let u = svd.u;
    let u_new = hcat(cols(&u, nu, nz - nu), cols(&u, 0, nu));
    let v = svd.v;
    let r12_inv = Mat::from_fn(nu, nu, |i, j| v[(i, j)] / sv[j]);
    let mut fi = Fi {
        a: a.clone(),
        b1: b1.clone(),
        b2: mul(b2, &r12_inv, par),
        c1: mul(t(&u_new), c1, par),
        r12_inv,
        s: vec![1.0; n],
    };
    if opts.balance {
        let s = balance_states(&fi.a, &hcat(&fi.b1, &fi.b2), &fi.c1);
        apply_state_scaling(&mut fi.a, &s);
        scale_rows_inv(&mut fi.b1, &s);
        scale_rows_inv(&mut fi.b2, &s);
        scale_cols(&mut fi.c1, &s);
        fi.s = s;
    }
    check_stabilisable(&fi.a, &fi.b2, par)?;
    control_axis(&fi.a, &fi.b2, &fi.c1, par)?;
    let level = |g: f64| {
        fi_level(
            &fi,
            a,
            b1,
            b2,
            c1,
            d12,
            g,
            opts.psd_tol,
            opts.norm_slack,
            par,
        )
    };
    let (gamma_opt, best, mut diagnostics) = match opts.gamma {
        Some(g) => {
            let (d, acc) = level(g);
            match acc {
                Some(acc) if d.feasible() => {
                    let diagnostics = HinfDiagnostics {
                        iterations: 1,
                        bracket: (g, g),
                        history: vec![(g, true)],
                        last_feasible: Some(d),
                        ..Default::default()
                    };
                    (g, acc, diagnostics)
                }
                _ => {
                    return Err(SynthesisError::Infeasible {
                        gamma: g,
                        diagnostics: Box::new(d),
                    })
                }
            }
        }
        None => {
            let it = iterate(0.0, opts, |g, _, _| level(g))?;
            (it.gamma_opt, it.best, it.diagnostics)
        }
    };
    let (gamma, best) = if opts.gamma.is_none() && opts.backoff > 1.0 {
        let g = opts.backoff * gamma_opt;
        let (d, acc) = level(g);
        match acc {
            Some(acc) if d.feasible() => (g, acc),
            _ => {
                return Err(SynthesisError::Infeasible {
                    gamma: g,
                    diagnostics: Box::new(d),
                })
            }
        }
    } else {
        (gamma_opt, best)
    };
    diagnostics.state_scaling = fi.s.clone();
    Ok(HinfStateFeedback {
        gamma,
        gamma_opt,
        f: best.0,
        x: best.1,
        achieved_norm: best.2,
        closed_loop: best.3,
        diagnostics,
    })
}

/// (F, X, achieved norm, closed loop) of an accepted level.
type FiAccepted = (Mat<f64>, Mat<f64>, f64, StateSpace);

#[allow(clippy::too_many_arguments)]
fn fi_level(
    fi: &Fi,
    a: &Mat<f64>,
    b1: &Mat<f64>,
    b2: &Mat<f64>,
    c1: &Mat<f64>,
    d12: &Mat<f64>,
    gamma: f64,
    psd_tol: f64,
    norm_slack: f64,
    par: Par,
) -> (LevelDiagnostics, Option<FiAccepted>) {
    let mut d = LevelDiagnostics {
        gamma,
        ..Default::default()
    };
    let (nz, nu) = (fi.c1.nrows(), fi.b2.ncols());
    let c1a = rows(&fi.c1, 0, nz - nu);
    let c1b = rows(&fi.c1, nz - nu, nu);
    let ax = &fi.a - mul(&fi.b2, &c1b, par);
    let g =
        sym(&(mul(&fi.b2, t(&fi.b2), par)
            - scale(1.0 / (gamma * gamma), mul(&fi.b1, t(&fi.b1), par))));
    let q = sym(mul(t(&c1a), &c1a, par));
    let care_opts = CareOptions::default().with_parallelism(par.into());
    let x = match care_with(ax.as_ref(), g.as_ref(), q.as_ref(), &care_opts) {
        Ok(c) => {
            d.x_residual = Some(c.residual);
            sym(&c.x)
        }
        Err(e) => {
            d.failure = Some(LevelFailure::RiccatiX(e));
            return (d, None);
        }
    };
    match sym_eig_range(&x, par) {
        Ok((lo, hi)) => {
            d.min_eig_x = Some(lo);
            d.max_eig_x = Some(hi);
            if lo < -psd_tol * hi.abs().max(f64::MIN_POSITIVE) {
                d.failure = Some(LevelFailure::XNotPsd {
                    min_eig: lo,
                    max_eig: hi,
                });
                return (d, None);
            }
        }
        Err(e) => {
            d.failure = Some(LevelFailure::Controller(e.to_string()));
            return (d, None);
        }
    }
    let s = &fi.s;
    let f_bal = scale(-1.0, &(mul(t(&fi.b2), &x, par) + &c1b));
    let f_n = mul(&fi.r12_inv, &f_bal, par);
    // back to original state coordinates: u = F_bal x_bal = F_bal D^-1 x
    let f = Mat::from_fn(f_n.nrows(), f_n.ncols(), |i, j| f_n[(i, j)] / s[j]);
    let x_orig = Mat::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)] / (s[i] * s[j]));
    let acl = a + mul(b2, &f, par);
    let ccl = c1 + mul(d12, &f, par);
    let cl = match StateSpace::new(acl, b1.clone(), ccl, Mat::zeros(c1.nrows(), b1.ncols())) {
        Ok(cl) => cl,
        Err(e) => {
            d.failure = Some(LevelFailure::Verification(e.to_string()));
            return (d, None);
        }
    };
    let poles = match cl.poles() {
        Ok(p) => p,
        Err(e) => {
            d.failure = Some(LevelFailure::Verification(e.to_string()));
            return (d, None);
        }
    };
    let max_re = poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    d.closed_loop_max_real_pole = Some(max_re);
    if !plumb_lti::stable_abscissa(max_re, cl.a.as_ref()) {
        d.failure = Some(LevelFailure::ClosedLoopUnstable {
            max_real_pole: max_re,
        });
        return (d, None);
    }
    let level = gamma * (1.0 + norm_slack);
    let h = match cl.hinf_norm_with_poles(&poles, plumb_lti::HINF_TARGET_GAP) {
        Ok(h) => crate::verified::certify_at(&cl, &poles, h, level),
        Err(e) => {
            d.failure = Some(LevelFailure::Verification(e.to_string()));
            return (d, None);
        }
    };
    d.achieved_norm = Some(h.norm);
    d.achieved_upper_bound = Some(h.upper_bound);
    // accepted on the certified upper bound of the closed-loop norm
    if !(h.upper_bound <= level) {
        d.failure = Some(LevelFailure::NormAboveGamma {
            achieved: h.upper_bound,
        });
        return (d, None);
    }
    (d, Some((f, x_orig, h.norm, cl)))
}

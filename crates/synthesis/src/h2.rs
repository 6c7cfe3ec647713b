//! LQR, the Kalman filter (LQE) and H2-optimal (LQG) output feedback.
//!
//! - [`lqr`]: `u = -K x` minimising `int x'Qx + u'Ru + 2x'Su dt`; `K = R^-1 (B'X + S')`, X the
//!   stabilising solution of `A'X + XA - (XB + S) R^-1 (B'X + S') + Q = 0` (Kalman 1960; the
//!   names and return values of python-control's `lqr`).
//! - [`lqe`]: the steady-state Kalman-Bucy filter of `x' = Ax + Bu + Gw`, `y = Cx + Du + v`,
//!   `E[ww'] = Qn`, `E[vv'] = Rn`, `E[wv'] = Nn`: `L = (P C' + G Nn) Rn^-1`, P the stabilising
//!   solution of `AP + PA' - (PC' + G Nn) Rn^-1 (C P + Nn' G') + G Qn G' = 0` (python-control's
//!   `lqe`).
//! - [`h2syn`]: the H2-optimal controller of a generalised plant (Zhou, Doyle and Glover 1996,
//!   Theorem 14.7, with the cross terms of sec. 14.9 and the scalings of sec. 17.2): on the
//!   normalised plant (`D12 = [0; I]`, `D21 = [0 I]`),
//!   `F2 = -(B2'X2 + D12'C1)`, `L2 = -(Y2 C2' + B1 D21')`,
//!   `K = [A + B2 F2 + L2 C2, -L2; F2, 0]` and
//!   `min ||Tzw||_2^2 = tr(B1' X2 B1) + tr(F2 Y2 F2')`; D22 is put back as for H-infinity.

use faer::{c64, Mat, MatRef};
use plumb_lti::StateSpace;
use plumb_riccati::{care_lqr, care_lqr_with, CareOptions};

use crate::checks::check_all;
use crate::hinf::{denormalise_controller, name_controller};
use plumb_dense::{
    cols, eye, mul, mul3, rows, scaled as scale, symmetrise, transposed as t, Parallelism,
};

use crate::linalg::eigenvalues;
use crate::normalise::normalise;
use crate::SynthesisError;

/// Result of [`lqr`].
#[derive(Debug, Clone)]
pub struct Lqr {
    /// State-feedback gain, `u = -K x`.
    pub k: Mat<f64>,
    /// Stabilising Riccati solution.
    pub x: Mat<f64>,
    /// Eigenvalues of `A - B K`.
    pub poles: Vec<c64>,
    /// Scale-free residual of the Riccati equation X solves (plumb-riccati's `Care::residual`).
    pub residual: f64,
}

/// Result of [`lqe`].
#[derive(Debug, Clone)]
pub struct Lqe {
    /// Observer gain, `xhat' = A xhat + B u + L (y - C xhat - D u)`.
    pub l: Mat<f64>,
    /// Steady-state error covariance.
    pub p: Mat<f64>,
    /// Eigenvalues of `A - L C`.
    pub poles: Vec<c64>,
    /// Scale-free residual of the Riccati equation P solves (plumb-riccati's `Care::residual`).
    pub residual: f64,
}

fn riccati(which: &'static str) -> impl Fn(plumb_riccati::RiccatiError) -> SynthesisError {
    move |source| SynthesisError::Riccati { which, source }
}

/// Linear-quadratic regulator (python-control `lqr(A, B, Q, R, N)`), see the module docs.
pub fn lqr(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
    s: Option<MatRef<f64>>,
) -> Result<Lqr, SynthesisError> {
    let sol = care_lqr(a, b, q, r, s).map_err(riccati("LQR"))?;
    let par = Parallelism::Auto.par(2 * a.nrows());
    let acl = a.to_owned() - mul(b, &sol.k, par);
    Ok(Lqr {
        poles: eigenvalues(&acl, par)?,
        residual: sol.care.residual,
        k: sol.k,
        x: sol.x,
    })
}

/// Kalman filter gain (python-control `lqe(A, G, C, QN, RN, NN)`), see the module docs.
pub fn lqe(
    a: MatRef<f64>,
    g: MatRef<f64>,
    c: MatRef<f64>,
    qn: MatRef<f64>,
    rn: MatRef<f64>,
    nn: Option<MatRef<f64>>,
) -> Result<Lqe, SynthesisError> {
    if g.ncols() != qn.nrows() || qn.nrows() != qn.ncols() {
        return Err(SynthesisError::Dimension {
            what: "Qn (must be square with as many rows as G has columns)",
            expected: format!("{0}x{0}", g.ncols()),
            found: format!("{}x{}", qn.nrows(), qn.ncols()),
        });
    }
    let par = Parallelism::Auto.par(2 * a.nrows());
    let gq = mul(g, qn, par);
    let qq = mul(&gq, g.transpose(), par);
    let q = symmetrise(&qq);
    let gn = nn.map(|nn| mul(g, nn, par));
    let at = a.transpose().to_owned();
    let ct = c.transpose().to_owned();
    let sol = care_lqr(
        at.as_ref(),
        ct.as_ref(),
        q.as_ref(),
        rn,
        gn.as_ref().map(|m| m.as_ref()),
    )
    .map_err(riccati("LQE"))?;
    let l = t(&sol.k);
    let acl = a.to_owned() - mul(&l, c, par);
    Ok(Lqe {
        poles: eigenvalues(&acl, par)?,
        residual: sol.care.residual,
        l,
        p: sol.x,
    })
}

/// Result of [`h2syn`].
#[derive(Debug, Clone)]
pub struct H2Solution {
    /// The controller, u = K y (positive feedback), in the plant's units.
    pub controller: StateSpace,
    /// Closed-loop H2 norm, computed independently (plumb-lti `h2_norm`, a Lyapunov equation).
    pub h2_norm: f64,
    /// `sqrt(tr(B1'X2B1) + tr(F2 Y2 F2'))`, ZDG Thm 14.7.
    pub h2_norm_formula: f64,
    /// The closed loop w -> z.
    pub closed_loop: StateSpace,
    pub closed_loop_stable: bool,
    /// Control and filter Riccati solutions (original state coordinates, normalised signals).
    pub x2: Mat<f64>,
    pub y2: Mat<f64>,
}

/// Options of [`h2syn_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct H2Options {
    /// Parallelism of the normalisation, the two Riccati equations and the products (default
    /// [`Parallelism::Auto`], sequential at every order at present).
    pub parallelism: Parallelism,
}

impl H2Options {
    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

/// H2-optimal (LQG) output feedback of a generalised plant; D11 must be zero
/// ([`SynthesisError::D11NonzeroH2`]). See the module docs. [`h2syn_with`] with the default
/// [`H2Options`].
pub fn h2syn(p: &StateSpace, nmeas: usize, ncon: usize) -> Result<H2Solution, SynthesisError> {
    h2syn_with(p, nmeas, ncon, &H2Options::default())
}

/// [`h2syn`] with chosen options.
pub fn h2syn_with(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    opts: &H2Options,
) -> Result<H2Solution, SynthesisError> {
    let part = p.partition(nmeas, ncon)?;
    let d11_max = part.d11.norm_max();
    if d11_max > 0.0 {
        return Err(SynthesisError::D11NonzeroH2 { max_abs: d11_max });
    }
    let care_opts = CareOptions::default().with_parallelism(opts.parallelism);
    let par = opts.parallelism.par(2 * p.nstates());
    let n = normalise(&part, true, par)?;
    check_all(&n)?;
    let (nw, nu, nz, ny) = (n.nw(), n.nu(), n.nz(), n.ny());
    let c1b = rows(&n.c1, nz - nu, nu);
    let b1b = cols(&n.b1, nw - ny, ny);
    let q = mul(t(&n.c1), &n.c1, par);
    let s = t(&c1b);
    let x = care_lqr_with(
        n.a.as_ref(),
        n.b2.as_ref(),
        q.as_ref(),
        eye(nu).as_ref(),
        Some(s.as_ref()),
        &care_opts,
    )
    .map_err(riccati("H2 control (X2)"))?;
    let at = t(&n.a);
    let c2t = t(&n.c2);
    let qy = mul(&n.b1, t(&n.b1), par);
    let y = care_lqr_with(
        at.as_ref(),
        c2t.as_ref(),
        qy.as_ref(),
        eye(ny).as_ref(),
        Some(b1b.as_ref()),
        &care_opts,
    )
    .map_err(riccati("H2 filter (Y2)"))?;
    let f2 = scale(-1.0, &x.k);
    let l2 = scale(-1.0, t(&y.k));
    let ak = &n.a + mul(&n.b2, &f2, par) + mul(&l2, &n.c2, par);
    let bk = scale(-1.0, &l2);
    let dk = Mat::zeros(nu, ny);
    let formula2 = mul3(t(&n.b1), &x.x, &n.b1, par)
        .diagonal()
        .column_vector()
        .iter()
        .sum::<f64>()
        + mul3(&f2, &y.x, t(&f2), par)
            .diagonal()
            .column_vector()
            .iter()
            .sum::<f64>();
    let k = denormalise_controller(&n, ak, bk, f2, dk)?;
    let k = name_controller(k, p, nmeas, ncon);
    let cl = p.lft_lower(&k, nmeas, ncon)?;
    let stable = cl.is_stable()?;
    let h2 = cl.h2_norm()?;
    let s = &n.state_scale;
    let x2 = Mat::from_fn(n.a.nrows(), n.a.nrows(), |i, j| x.x[(i, j)] / (s[i] * s[j]));
    let y2 = Mat::from_fn(n.a.nrows(), n.a.nrows(), |i, j| y.x[(i, j)] * s[i] * s[j]);
    Ok(H2Solution {
        controller: k,
        h2_norm: h2,
        h2_norm_formula: formula2.max(0.0).sqrt(),
        closed_loop: cl,
        closed_loop_stable: stable,
        x2,
        y2,
    })
}

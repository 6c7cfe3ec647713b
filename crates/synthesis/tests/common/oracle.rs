//! An H-infinity and H2 reference for the synthesis tests, independent of plumb: nalgebra
//! only, from the matrices of the plant and the controller. Nothing here calls plumb's
//! `lft_lower`, `hinf_norm`, `h2_norm`, `care` or eigenvalue routines.
//!
//! - [`closed_loop`]: `Fl(P, K)` built from the plant's blocks and the controller's
//!   matrices (the loop equations `u = Ck xk + Dk y`, `y = C2 x + D21 w + D22 u` solved for
//!   u), [`max_real_pole`] its stability by nalgebra's eigenvalues.
//! - [`hinf_sweep`]: the H-infinity norm by a dense frequency sweep refined by golden-section
//!   search around its local maxima. Every value is some `sigma_max(G(jw))`, so the result is
//!   a lower bound of the norm: `sweep <= gamma (1 + slack)` fails for a controller whose
//!   closed loop exceeds its level at a frequency the sweep visits.
//! - [`dgkf`]: the conditions of Zhou, Doyle and Glover, *Robust and Optimal Control* (1996),
//!   Thm 17.1 (Glover and Doyle 1988, DGKF 1989) at one level, written for the plant as it is
//!   (no normalisation: the conditions are invariant under the scalings of u and y and the
//!   orthogonal changes of w and z that normalise D12 and D21), with both Riccati equations
//!   solved from the Hamiltonian's eigenvectors ([`care_eigvec`]; plumb uses Schur vectors
//!   and the matrix sign function). D22 is left out: loop shifting maps the controllers of
//!   the plant with D22 one to one onto those of the plant without, so gamma_opt does not
//!   depend on it (ZDG sec. 17.2).
//! - [`h2_lyapunov`]: the H2 norm of a strictly proper system, `tr(C P C')` with
//!   `A P + P A' + B B' = 0` solved by a Kronecker product; [`h2_separation`] the optimal cost
//!   of ZDG Thm 14.7 from the control and filter Riccati solutions.
#![allow(dead_code)]

use nalgebra::{Complex, DMatrix};
use plumb_lti::StateSpace;

pub type M = DMatrix<f64>;
type C = Complex<f64>;
type CM = DMatrix<C>;

fn dm(x: &faer::Mat<f64>) -> M {
    M::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)])
}

/// A state-space system as nalgebra matrices.
#[derive(Clone, Debug)]
pub struct Sys {
    pub a: M,
    pub b: M,
    pub c: M,
    pub d: M,
}

impl Sys {
    pub fn of(s: &StateSpace) -> Self {
        Self {
            a: dm(&s.a),
            b: dm(&s.b),
            c: dm(&s.c),
            d: dm(&s.d),
        }
    }
}

/// The nine blocks of a generalised plant (the last `nmeas` outputs are y, the last `ncon`
/// inputs u), sliced from its matrices.
#[derive(Clone, Debug)]
pub struct Blocks {
    pub a: M,
    pub b1: M,
    pub b2: M,
    pub c1: M,
    pub c2: M,
    pub d11: M,
    pub d12: M,
    pub d21: M,
    pub d22: M,
}

pub fn blocks(p: &StateSpace, nmeas: usize, ncon: usize) -> Blocks {
    let s = Sys::of(p);
    let (nz, nw) = (s.c.nrows() - nmeas, s.b.ncols() - ncon);
    let n = s.a.nrows();
    Blocks {
        b1: s.b.view((0, 0), (n, nw)).into_owned(),
        b2: s.b.view((0, nw), (n, ncon)).into_owned(),
        c1: s.c.view((0, 0), (nz, n)).into_owned(),
        c2: s.c.view((nz, 0), (nmeas, n)).into_owned(),
        d11: s.d.view((0, 0), (nz, nw)).into_owned(),
        d12: s.d.view((0, nw), (nz, ncon)).into_owned(),
        d21: s.d.view((nz, 0), (nmeas, nw)).into_owned(),
        d22: s.d.view((nz, nw), (nmeas, ncon)).into_owned(),
        a: s.a,
    }
}

fn hstack(a: &M, b: &M) -> M {
    let mut m = M::zeros(a.nrows(), a.ncols() + b.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((0, a.ncols()), b.shape()).copy_from(b);
    m
}

fn vstack(a: &M, b: &M) -> M {
    let mut m = M::zeros(a.nrows() + b.nrows(), a.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((a.nrows(), 0), b.shape()).copy_from(b);
    m
}

fn block2(a11: &M, a12: &M, a21: &M, a22: &M) -> M {
    vstack(&hstack(a11, a12), &hstack(a21, a22))
}

/// `Fl(P, K)`, w -> z, states `[x; xk]`, for `u = K y` (positive feedback): with
/// `E = (I - Dk D22)^-1`, `u = E (Dk C2 x + Ck xk + Dk D21 w)` and
/// `y = C2 x + D21 w + D22 u`.
pub fn closed_loop(p: &StateSpace, k: &StateSpace, nmeas: usize, ncon: usize) -> Sys {
    let pb = blocks(p, nmeas, ncon);
    let ks = Sys::of(k);
    let e = (M::identity(ncon, ncon) - &ks.d * &pb.d22)
        .try_inverse()
        .expect("closed loop: I - Dk D22 singular");
    // u = Ux x + Uk xk + Uw w; y = Yx x + Yk xk + Yw w
    let ux = &e * &ks.d * &pb.c2;
    let uk = &e * &ks.c;
    let uw = &e * &ks.d * &pb.d21;
    let yx = &pb.c2 + &pb.d22 * &ux;
    let yk = &pb.d22 * &uk;
    let yw = &pb.d21 + &pb.d22 * &uw;
    Sys {
        a: block2(
            &(&pb.a + &pb.b2 * &ux),
            &(&pb.b2 * &uk),
            &(&ks.b * &yx),
            &(&ks.a + &ks.b * &yk),
        ),
        b: vstack(&(&pb.b1 + &pb.b2 * &uw), &(&ks.b * &yw)),
        c: hstack(&(&pb.c1 + &pb.d12 * &ux), &(&pb.d12 * &uk)),
        d: &pb.d11 + &pb.d12 * &uw,
    }
}

/// The largest real part of the eigenvalues of `a` (nalgebra's; -inf for an empty matrix).
pub fn max_real_pole(a: &M) -> f64 {
    if a.nrows() == 0 {
        return f64::NEG_INFINITY;
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn cm(x: &M) -> CM {
    x.map(|v| C::new(v, 0.0))
}

/// `sigma_max(C (jw I - A)^-1 B + D)` by nalgebra's complex LU and SVD (infinite at a pole).
pub fn sigma_max(s: &Sys, w: f64) -> f64 {
    match response(s, w) {
        None => f64::INFINITY,
        Some(g) if g.is_empty() => 0.0,
        Some(g) => g.singular_values().max(),
    }
}

/// The same transfer matrix with A balanced (`D^-1 A D`, `D^-1 B`, `C D`, [`balance`]):
/// the closed loops at gamma_opt have poles from 1 to 1e9 rad/s.
pub fn balanced(s: &Sys) -> Sys {
    let d = balance(&s.a);
    Sys {
        a: M::from_fn(s.a.nrows(), s.a.ncols(), |i, j| s.a[(i, j)] * d[j] / d[i]),
        b: M::from_fn(s.b.nrows(), s.b.ncols(), |i, j| s.b[(i, j)] / d[i]),
        c: M::from_fn(s.c.nrows(), s.c.ncols(), |i, j| s.c[(i, j)] * d[j]),
        d: s.d.clone(),
    }
}

/// `G(jw) = C (jw I - A)^-1 B + D` by nalgebra's complex LU; None at a pole (or where the
/// response is not finite).
pub fn response(s: &Sys, w: f64) -> Option<CM> {
    let n = s.a.nrows();
    let g = if n == 0 {
        cm(&s.d)
    } else {
        let jwa = CM::from_diagonal_element(n, n, C::new(0.0, w)) - cm(&s.a);
        cm(&s.c) * jwa.lu().solve(&cm(&s.b))? + cm(&s.d)
    };
    g.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(g)
}

/// `Fl(P, K)(jw) = P11 + P12 K (I - P22 K)^-1 P21` from the responses of P and K: the
/// frequency-domain form of [`closed_loop`], a second route to the same matrix. None at a
/// pole of P or K.
pub fn lft_response(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
    w: f64,
) -> Option<CM> {
    let g = response(&Sys::of(p), w)?;
    let kk = response(&Sys::of(k), w)?;
    let (nz, nw) = (g.nrows() - nmeas, g.ncols() - ncon);
    let p11 = g.view((0, 0), (nz, nw)).into_owned();
    let p12 = g.view((0, nw), (nz, ncon)).into_owned();
    let p21 = g.view((nz, 0), (nmeas, nw)).into_owned();
    let p22 = g.view((nz, nw), (nmeas, ncon)).into_owned();
    let ipk = CM::identity(nmeas, nmeas) - &p22 * &kk;
    let x = ipk.lu().solve(&p21)?;
    Some(p11 + p12 * kk * x)
}

/// A lower bound of the H-infinity norm and where it was found.
#[derive(Clone, Copy, Debug)]
pub struct Peak {
    pub norm: f64,
    pub frequency: f64,
}

/// Frequencies per decade of the sweep's grid.
const PER_DECADE: usize = 40;

/// `sup_w sigma_max(G(jw))` from below: a logarithmic grid of [`PER_DECADE`] points a
/// decade from 1e-3 times the slowest pole to 1e3 times the fastest, with 0, the pole
/// moduli and the imaginary parts of the poles added (a lightly damped peak lies within its
/// half-power width of them), then golden-section search in ln w on the two grid intervals
/// around each of the 8 largest local maxima, to a relative width of 1e-12; and
/// `sigma_max(D)`, the value at infinity.
pub fn hinf_sweep(s: &Sys) -> Peak {
    let mut best = Peak {
        norm: if s.d.is_empty() {
            0.0
        } else {
            s.d.singular_values().max()
        },
        frequency: f64::INFINITY,
    };
    let n = s.a.nrows();
    if n == 0 || s.b.ncols() == 0 || s.c.nrows() == 0 {
        return best;
    }
    let poles = s.a.complex_eigenvalues();
    let moduli: Vec<f64> = poles
        .iter()
        .map(|z| z.norm())
        .filter(|&r| r > 0.0)
        .collect();
    let lo = moduli
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .min(1.0)
        * 1e-3;
    let hi = moduli.iter().copied().fold(0.0, f64::max).max(1.0) * 1e3;
    let decades = (hi / lo).log10();
    let count = (decades * PER_DECADE as f64).ceil() as usize;
    let mut ws: Vec<f64> = (0..=count)
        .map(|i| lo * (hi / lo).powf(i as f64 / count as f64))
        .collect();
    ws.extend(moduli.iter().copied());
    ws.extend(poles.iter().map(|z| z.im.abs()).filter(|&w| w > 0.0));
    ws.sort_by(f64::total_cmp);
    ws.dedup();
    ws.insert(0, 0.0);
    let vals: Vec<f64> = ws.iter().map(|&w| sigma_max(s, w)).collect();
    for (w, v) in ws.iter().zip(&vals) {
        if *v > best.norm {
            best = Peak {
                norm: *v,
                frequency: *w,
            };
        }
    }
    let mut maxima: Vec<usize> = (1..ws.len() - 1)
        .filter(|&i| vals[i] >= vals[i - 1] && vals[i] >= vals[i + 1])
        .collect();
    maxima.sort_by(|&i, &j| vals[j].total_cmp(&vals[i]));
    for &i in maxima.iter().take(8) {
        let (a, b) = (ws[i - 1].max(ws[i] * 1e-3), ws[i + 1]);
        let p = golden_max(|t| sigma_max(s, t.exp()), a.ln(), b.ln());
        if p.norm > best.norm {
            best = Peak {
                norm: p.norm,
                frequency: p.frequency.exp(),
            };
        }
    }
    best
}

/// The largest value of `f` met by golden-section search for a maximum on `[a, b]`, and
/// where (a local maximum when `f` is unimodal there; any value is a value of `f`).
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> Peak {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    let mut best = if f1 > f2 {
        Peak {
            norm: f1,
            frequency: x1,
        }
    } else {
        Peak {
            norm: f2,
            frequency: x2,
        }
    };
    while (b - a) > 1e-12 * (1.0 + a.abs().max(b.abs())) {
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - r * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + r * (b - a);
            f2 = f(x2);
        }
        for (x, v) in [(x1, f1), (x2, f2)] {
            if v > best.norm {
                best = Peak {
                    norm: v,
                    frequency: x,
                };
            }
        }
    }
    best
}

/// Stability and the swept norm of `Fl(P, K)`: (stable by nalgebra's eigenvalues, the
/// sweep's lower bound of the norm, infinite when unstable).
pub fn closed_loop_check(
    p: &StateSpace,
    k: &StateSpace,
    nmeas: usize,
    ncon: usize,
) -> (bool, Peak) {
    let cl = closed_loop(p, k, nmeas, ncon);
    if max_real_pole(&cl.a) >= 0.0 {
        return (
            false,
            Peak {
                norm: f64::INFINITY,
                frequency: f64::NAN,
            },
        );
    }
    (true, hinf_sweep(&cl))
}

// ---- Riccati equations from the Hamiltonian's eigenvectors ----

/// Diagonal balancing (Parlett and Reinsch 1969, powers of 2): `d` with `D^-1 H D` of
/// balanced row and column norms.
fn balance(h: &M) -> Vec<f64> {
    let n = h.nrows();
    let mut d = vec![1.0; n];
    let mut h = h.clone();
    loop {
        let mut done = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| h[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| h[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                done = false;
                d[i] *= f;
                for j in 0..n {
                    h[(i, j)] /= f;
                    h[(j, i)] *= f;
                }
            }
        }
        if done {
            return d;
        }
    }
}

/// A Riccati solution from [`care_eigvec`] and its scale-free residual
/// `||A'X + XA - XGX + Q||_F / (||Q||_F + 2 ||A'X||_F + ||XGX||_F)`.
#[derive(Clone, Debug)]
pub struct Ric {
    pub x: M,
    pub residual: f64,
}

/// The stabilising solution of `A'X + XA - X G X + Q = 0` (G, Q symmetric, possibly
/// indefinite) from the eigenvectors of the Hamiltonian `H = [A, -G; -Q, -A']`: the
/// eigenvalues of the balanced H by nalgebra, an eigenvector for each of the n in the open
/// left half-plane by inverse iteration, `X = V2 V1^-1` (Laub 1979 with eigenvectors in
/// place of Schur vectors; MacFarlane 1963, Potter 1966). None when H does not have n
/// eigenvalues in each half-plane off the axis (relative distance 1e-10), V1 is singular, or
/// `A - G X` is not stable.
pub fn care_eigvec(a: &M, g: &M, q: &M) -> Option<Ric> {
    let n = a.nrows();
    if n == 0 {
        return Some(Ric {
            x: M::zeros(0, 0),
            residual: 0.0,
        });
    }
    let h = block2(a, &(-g), &(-q), &(-a.transpose()));
    let d = balance(&h);
    let hb = M::from_fn(2 * n, 2 * n, |i, j| h[(i, j)] * d[j] / d[i]);
    let scale = hb.norm();
    let ev = hb.complex_eigenvalues();
    if ev.iter().any(|z| z.re.abs() <= 1e-10 * scale) {
        return None;
    }
    let stable: Vec<C> = ev.iter().copied().filter(|z| z.re < 0.0).collect();
    if stable.len() != n {
        return None;
    }
    let hc = cm(&hb);
    let mut v = CM::zeros(2 * n, n);
    for (k, lam) in stable.iter().enumerate() {
        // shifted a little off the eigenvalue so the LU stays finite; two steps from a
        // start with every component nonzero
        let shift = lam + C::new(1e-13, 1e-13) * scale;
        let lu = (&hc - CM::from_diagonal_element(2 * n, 2 * n, shift)).lu();
        let mut x = CM::from_fn(2 * n, 1, |i, _| C::new(1.0 + 0.1 * i as f64, 0.3));
        for _ in 0..3 {
            x = lu.solve(&x)?;
            let nrm = x.norm();
            if !(nrm.is_finite() && nrm > 0.0) {
                return None;
            }
            x /= C::new(nrm, 0.0);
        }
        // undo the balancing: eigenvectors of H are D times those of D^-1 H D
        for i in 0..2 * n {
            v[(i, k)] = x[(i, 0)] * d[i];
        }
    }
    let v1 = v.view((0, 0), (n, n)).into_owned();
    let v2 = v.view((n, 0), (n, n)).into_owned();
    // X' = V1^-T V2^T: solve V1^T X^T = V2^T
    let xt = v1.transpose().lu().solve(&v2.transpose())?;
    let x = xt.transpose().map(|z| z.re);
    let x = (&x + x.transpose()) * 0.5;
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    // stabilising: A - G X is the restriction of H to the stable subspace
    if max_real_pole(&(a - g * &x)) >= 0.0 {
        return None;
    }
    let ax = a.transpose() * &x;
    let xgx = &x * g * &x;
    let res = &ax + ax.transpose() - &xgx + q;
    let residual = res.norm() / (q.norm() + 2.0 * ax.norm() + xgx.norm()).max(f64::MIN_POSITIVE);
    Some(Ric { x, residual })
}

/// Extreme eigenvalues (min, max) of a symmetric matrix.
pub fn sym_range(x: &M) -> (f64, f64) {
    if x.nrows() == 0 {
        return (0.0, 0.0);
    }
    let e = x.clone().symmetric_eigen().eigenvalues;
    (e.min(), e.max())
}

/// The spectral radius of a square matrix.
pub fn spectral_radius(x: &M) -> f64 {
    if x.nrows() == 0 {
        return 0.0;
    }
    x.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// What the DGKF conditions say at one level.
#[derive(Clone, Debug)]
pub struct Level {
    pub gamma: f64,
    /// `gamma` above the part of D11 neither D12 nor D21 reaches.
    pub d11_ok: bool,
    pub x: Option<Ric>,
    pub y: Option<Ric>,
    /// Smallest eigenvalue over the largest modulus (X, Y).
    pub x_min_rel: Option<f64>,
    pub y_min_rel: Option<f64>,
    /// `rho(X Y) / gamma^2`.
    pub rho_over_g2: Option<f64>,
    pub feasible: bool,
}

/// The PSD test of X and Y: smallest eigenvalue >= -PSD_TOL times the larger of the largest
/// modulus and the data's Lyapunov scale.
pub const PSD_TOL: f64 = 1e-9;

/// `(I - A (A'A)^-1 A') x`: the part of x outside the range of the tall, full-rank A.
fn outside_range(a: &M, x: &M) -> M {
    let gram = a.transpose() * a;
    x - a * gram
        .lu()
        .solve(&(a.transpose() * x))
        .expect("full column rank")
}

/// The conditions of ZDG Thm 17.1 at `gamma` (see the module docs): with
/// `D1. = [D11 D12]`, `R = D1.'D1. - diag(gamma^2 I, 0)`, `B = [B1 B2]`, X solves
/// `Ax'X + X Ax - X B R^-1 B'X + C1'(I - D1. R^-1 D1.')C1 = 0`, `Ax = A - B R^-1 D1.'C1`,
/// and Y the dual equation with `D.1 = [D11; D21]`, `C = [C1; C2]`.
pub fn dgkf(p: &Blocks, gamma: f64) -> Level {
    let mut level = Level {
        gamma,
        d11_ok: false,
        x: None,
        y: None,
        x_min_rel: None,
        y_min_rel: None,
        rho_over_g2: None,
        feasible: false,
    };
    let g2 = gamma * gamma;
    let smax = |m: &M| {
        if m.is_empty() {
            0.0
        } else {
            m.singular_values().max()
        }
    };
    let left = outside_range(&p.d12, &p.d11);
    let right = outside_range(&p.d21.transpose(), &p.d11.transpose());
    level.d11_ok = smax(&left) < gamma && smax(&right) < gamma;
    if !level.d11_ok {
        return level;
    }
    let (nw, nz) = (p.b1.ncols(), p.c1.nrows());
    // X
    let d1 = hstack(&p.d11, &p.d12);
    let mut r = d1.transpose() * &d1;
    for i in 0..nw {
        r[(i, i)] -= g2;
    }
    let ri = r.try_inverse().expect("R invertible above the D11 bound");
    let b = hstack(&p.b1, &p.b2);
    let ax = &p.a - &b * &ri * d1.transpose() * &p.c1;
    let gx = &b * &ri * b.transpose();
    let qx = p.c1.transpose() * (M::identity(nz, nz) - &d1 * &ri * d1.transpose()) * &p.c1;
    let sym = |m: M| (&m + m.transpose()) * 0.5;
    level.x = care_eigvec(&ax, &sym(gx), &sym(qx));
    // Y: the dual equation A~'Y + Y A~ - Y G~ Y + Q~ = 0 with A~ = Ay'
    let d1t = vstack(&p.d11, &p.d21);
    let mut rt = &d1t * d1t.transpose();
    for i in 0..nz {
        rt[(i, i)] -= g2;
    }
    let rti = rt.try_inverse().expect("R~ invertible above the D11 bound");
    let c = vstack(&p.c1, &p.c2);
    let ay = &p.a - &p.b1 * d1t.transpose() * &rti * &c;
    let gy = c.transpose() * &rti * &c;
    let qy = &p.b1 * (M::identity(nw, nw) - d1t.transpose() * &rti * &d1t) * p.b1.transpose();
    level.y = care_eigvec(&ay.transpose(), &sym(gy), &sym(qy));
    // Relative to the larger of the solution's modulus and the Lyapunov scale of its data,
    // |C1|^2 / |A| for X and |B1|^2 / |A| for Y: a solution that is zero (no disturbance
    // reaches the filter's error, say) has eigenvalues of rounding size of either sign.
    let a_scale = p.a.norm().max(f64::MIN_POSITIVE);
    let rel = |r: &Ric, data: &M| {
        let (lo, hi) = sym_range(&r.x);
        let big = lo.abs().max(hi.abs()).max(data.norm_squared() / a_scale);
        if big == 0.0 {
            0.0
        } else {
            lo / big
        }
    };
    level.x_min_rel = level.x.as_ref().map(|r| rel(r, &p.c1));
    level.y_min_rel = level.y.as_ref().map(|r| rel(r, &p.b1));
    if let (Some(x), Some(y)) = (&level.x, &level.y) {
        let rho = spectral_radius(&(&x.x * &y.x)) / g2;
        level.rho_over_g2 = Some(rho);
        level.feasible = level.x_min_rel.unwrap() >= -PSD_TOL
            && level.y_min_rel.unwrap() >= -PSD_TOL
            && rho < 1.0;
    }
    level
}

/// The lowest level meeting the DGKF conditions, by log bisection between `lo` (failing
/// them) and `hi` (meeting them) to `hi / lo <= 1 + rel_tol`: `(lo, hi)`.
pub fn dgkf_gamma_opt(p: &Blocks, mut lo: f64, mut hi: f64, rel_tol: f64) -> (f64, f64) {
    assert!(!dgkf(p, lo).feasible, "DGKF bisection: feasible at {lo}");
    assert!(dgkf(p, hi).feasible, "DGKF bisection: infeasible at {hi}");
    while hi / lo > 1.0 + rel_tol {
        let mid = (lo * hi).sqrt();
        if dgkf(p, mid).feasible {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo, hi)
}

// ---- H2 ----

/// The H2 norm of a stable, strictly proper system: `sqrt(tr(C P C'))`, `A P + P A' + B B'
/// = 0` solved as `(I kron A + A kron I) vec P = -vec(B B')` by nalgebra's LU on the
/// [`balanced`] realisation, and the scale-free residual of P. None when D is not zero.
pub fn h2_lyapunov(s: &Sys) -> Option<(f64, f64)> {
    if s.d.iter().any(|v| *v != 0.0) {
        return None;
    }
    let s = &balanced(s);
    let n = s.a.nrows();
    let i = M::identity(n, n);
    let k = i.kronecker(&s.a) + s.a.kronecker(&i);
    let bb = &s.b * s.b.transpose();
    let rhs = M::from_iterator(n * n, 1, bb.iter().map(|v| -v));
    let vp = k.lu().solve(&rhs)?;
    let p = M::from_iterator(n, n, vp.iter().copied());
    let p = (&p + p.transpose()) * 0.5;
    let ap = &s.a * &p;
    let res = (&ap + ap.transpose() + &bb).norm() / (2.0 * ap.norm() + bb.norm());
    let cpc = &s.c * &p * s.c.transpose();
    Some((cpc.trace().max(0.0).sqrt(), res))
}

/// The H2-optimal cost of ZDG Thm 14.7 (with the cross terms of sec. 14.9), written for the
/// plant as it is (D11 = 0; D12 full column rank, D21 full row rank; D22 does not change
/// it): with `R1 = D12'D12`, `R2 = D21 D21'`, X2 the stabilising solution of
/// `Ax'X + X Ax - X B2 R1^-1 B2'X + C1'(I - D12 R1^-1 D12')C1 = 0`, `Ax = A - B2 R1^-1 D12'C1`,
/// `F2 = -R1^-1 (B2'X2 + D12'C1)`, and Y2 of the dual equation,
/// `min ||Tzw||_2^2 = tr(B1'X2 B1) + tr(R1 F2 Y2 F2')`. Returns the norm and (X2, Y2).
pub fn h2_separation(p: &Blocks) -> (f64, Ric, Ric) {
    let (nz, nw) = (p.c1.nrows(), p.b1.ncols());
    let r1 = p.d12.transpose() * &p.d12;
    let r1i = r1.clone().try_inverse().expect("D12 full column rank");
    let ax = &p.a - &p.b2 * &r1i * p.d12.transpose() * &p.c1;
    let gx = &p.b2 * &r1i * p.b2.transpose();
    let qx = p.c1.transpose() * (M::identity(nz, nz) - &p.d12 * &r1i * p.d12.transpose()) * &p.c1;
    let sym = |m: M| (&m + m.transpose()) * 0.5;
    let x = care_eigvec(&ax, &sym(gx), &sym(qx)).expect("H2 control Riccati equation");
    let r2 = &p.d21 * p.d21.transpose();
    let r2i = r2.try_inverse().expect("D21 full row rank");
    let ay = &p.a - &p.b1 * p.d21.transpose() * &r2i * &p.c2;
    let gy = p.c2.transpose() * &r2i * &p.c2;
    let qy = &p.b1 * (M::identity(nw, nw) - p.d21.transpose() * &r2i * &p.d21) * p.b1.transpose();
    let y = care_eigvec(&ay.transpose(), &sym(gy), &sym(qy)).expect("H2 filter Riccati equation");
    let f2 = -&r1i * (p.b2.transpose() * &x.x + p.d12.transpose() * &p.c1);
    let cost =
        (p.b1.transpose() * &x.x * &p.b1).trace() + (&r1 * &f2 * &y.x * f2.transpose()).trace();
    (cost.max(0.0).sqrt(), x, y)
}

//! The modal run of a classically damped [`SecondOrderSystem`]: a plan built once from the
//! modes (per-mode recursion coefficients, the outputs on modal coordinates), run on any
//! ground acceleration and forces.
//!
//! In modal coordinates each mode is an independent 2-state recursion, so a step is one pass
//! over contiguous per-mode arrays (structure of arrays, no allocation, no branch): the
//! compiler vectorises it across modes. The outputs are not recovered step by step: the modal
//! histories of a block of [`BLOCK`] steps are kept and multiplied once by the output rows
//! (a dense product, outputs x modes times modes x steps), skipping the rows of an output map
//! that are zero (an absolute acceleration has no displacement row, and the benchmark's
//! outputs have no velocity rows at all).
//!
//! - Newmark's average acceleration (N. M. Newmark, J. Eng. Mech. Div. ASCE 85(EM3), 1959), per
//!   mode `eta'' + c eta' + w^2 eta = p` in the form of Chopra, *Dynamics of Structures*,
//!   table 15.3.3, with the mode's `K^ = w^2 + gamma/(beta h) c + 1/(beta h^2)`.
//! - The exact solution for a load linear between samples: each mode's first-order-hold
//!   discretisation `x1 = Phi x0 + Gamma0 p0 + Gamma1 p1` of its 2-state system (plumb-lti's
//!   `c2d_foh`; Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
//!   sec. 6.3.2).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef};

use plumb_dense::mul;
use plumb_lti::StateSpace;

use crate::second_order::{
    check_model, check_signals, modes, sample, Coordinates, Modes, SecondOrderMethod,
    SecondOrderOptions, SecondOrderOutputs, SecondOrderRun, SecondOrderSystem,
};
use crate::SimError;

/// Steps per output product: the modal histories of a block (3 x n x BLOCK values) stay in
/// cache while the recursion writes them.
const BLOCK: usize = 256;

/// The per-mode recursion, one array per coefficient.
#[derive(Debug, Clone)]
enum Recursion {
    /// `u1 = (p1 + cu u0 + cv v0 + ca a0) / K^`, then `v1`, `a1` from `u1 - u0`.
    Newmark {
        beta: f64,
        gamma: f64,
        cu: Vec<f64>,
        cv: Vec<f64>,
        ca: Vec<f64>,
        inv_khat: Vec<f64>,
    },
    /// `[u1; v1] = Phi [u0; v0] + Gamma0 p0 + Gamma1 p1`, `a1 = p1 - c v1 - w^2 u1`.
    Foh {
        f00: Vec<f64>,
        f01: Vec<f64>,
        f10: Vec<f64>,
        f11: Vec<f64>,
        g0u: Vec<f64>,
        g0v: Vec<f64>,
        g1u: Vec<f64>,
        g1v: Vec<f64>,
    },
}

/// The nonzero rows of one output map on modal coordinates (`rows.len()` x n).
#[derive(Debug, Clone)]
struct OutputRows {
    rows: Vec<usize>,
    map: Mat<f64>,
}

impl OutputRows {
    /// The rows of `out_map Phi` whose row of `out_map` is not all zero.
    fn new(out_map: &Mat<f64>, phi: &Mat<f64>, par: faer::Par) -> Self {
        let rows: Vec<usize> = (0..out_map.nrows())
            .filter(|&o| (0..out_map.ncols()).any(|j| out_map[(o, j)] != 0.0))
            .collect();
        let sub = Mat::from_fn(rows.len(), out_map.ncols(), |r, j| out_map[(rows[r], j)]);
        let map = if rows.is_empty() {
            Mat::zeros(0, phi.ncols())
        } else {
            mul(&sub, phi, par)
        };
        Self { rows, map }
    }
}

/// The modal state of a run and its history block (column-major, n x [`BLOCK`]).
struct Block {
    eta: Vec<f64>,
    deta: Vec<f64>,
    ddeta: Vec<f64>,
    p_now: Vec<f64>,
    p_next: Vec<f64>,
    hist: [Vec<f64>; 3],
}

/// A modal run of a classically damped [`SecondOrderSystem`], planned once for a time step,
/// method and outputs: the modal analysis and the per-mode coefficients are done by
/// [`ModalSecondOrderPlan::new`], each [`ModalSecondOrderPlan::run`] only steps the modes and
/// forms the outputs. [`crate::simulate_second_order`] in modal coordinates is one plan and
/// one run.
#[derive(Debug, Clone)]
pub struct ModalSecondOrderPlan {
    n: usize,
    nf: usize,
    substeps: usize,
    /// Modal participation `Gamma = Phi' M r`.
    gamma: Vec<f64>,
    /// `Phi' B`, one column per force.
    pb: Mat<f64>,
    cdiag: Vec<f64>,
    w2: Vec<f64>,
    recursion: Recursion,
    disp: OutputRows,
    vel: OutputRows,
    acc: OutputRows,
    ground_feed: Vec<f64>,
    force_feed: Mat<f64>,
    dt: f64,
    coupling: f64,
    par: faer::Par,
}

impl ModalSecondOrderPlan {
    /// Plans the modal run of `sys` at input step `dt` with `opts`'s method and substeps (an
    /// error if the damping is not classical to `opts.classical_tol`, or if `opts` asks for
    /// physical coordinates).
    pub fn new(
        sys: &SecondOrderSystem,
        outputs: &SecondOrderOutputs,
        dt: f64,
        opts: &SecondOrderOptions,
    ) -> Result<Self, SimError> {
        check_model(sys, outputs, dt, opts)?;
        if opts.coordinates == Coordinates::Physical {
            return Err(SimError::InvalidOption {
                what: "coordinates",
                detail: "a modal plan runs in modal coordinates".into(),
            });
        }
        let par = opts.parallelism.par(sys.ndof());
        let m = modes(sys, par)?;
        if m.coupling > opts.classical_tol {
            return Err(SimError::InvalidOption {
                what: "coordinates",
                detail: format!("modal coordinates need classical damping: C M^-1 K is asymmetric by {:e} (> classical_tol {:e})", m.coupling, opts.classical_tol),
            });
        }
        Self::from_modes(sys, &m, outputs, dt, opts, par)
    }

    /// The plan from modes already computed (inputs already checked).
    pub(crate) fn from_modes(
        sys: &SecondOrderSystem,
        m: &Modes,
        out: &SecondOrderOutputs,
        dt: f64,
        opts: &SecondOrderOptions,
        par: faer::Par,
    ) -> Result<Self, SimError> {
        let n = sys.ndof();
        // modal loads: p_modal = -Gamma a_g + Phi' B f, Gamma = Phi' M r
        let mr = Mat::from_fn(n, 1, |i, _| {
            (0..n).map(|j| sys.m[(i, j)] * sys.r[j]).sum::<f64>()
        });
        let gm = mul(m.phi.transpose(), &mr, par);
        let gamma: Vec<f64> = (0..n).map(|i| gm[(i, 0)]).collect();
        let pb = mul(m.phi.transpose(), &sys.b, par);
        let s = opts.substeps;
        let h = dt / s as f64;
        let w2: Vec<f64> = m.w.iter().map(|w| w * w).collect();
        let cm = &m.cdiag;
        let recursion = match opts.method {
            SecondOrderMethod::Newmark { beta: b, gamma: g } => Recursion::Newmark {
                beta: b,
                gamma: g,
                cu: (0..n)
                    .map(|i| 1.0 / (b * h * h) + cm[i] * g / (b * h))
                    .collect(),
                cv: (0..n)
                    .map(|i| 1.0 / (b * h) + cm[i] * (g / b - 1.0))
                    .collect(),
                ca: (0..n)
                    .map(|i| (0.5 / b - 1.0) + cm[i] * h * (g / (2.0 * b) - 1.0))
                    .collect(),
                inv_khat: (0..n)
                    .map(|i| 1.0 / (w2[i] + g / (b * h) * cm[i] + 1.0 / (b * h * h)))
                    .collect(),
            },
            SecondOrderMethod::ExactFoh => {
                let mut c = [(); 8].map(|_| Vec::with_capacity(n));
                for i in 0..n {
                    let a = Mat::from_fn(2, 2, |r, col| [[0.0, 1.0], [-w2[i], -cm[i]]][r][col]);
                    let b = Mat::from_fn(2, 1, |r, _| if r == 1 { 1.0 } else { 0.0 });
                    let ss = StateSpace::new(a, b, Mat::zeros(0, 2), Mat::zeros(0, 1))?;
                    let f = ss.c2d_foh(h)?;
                    for (dst, v) in c.iter_mut().zip([
                        f.phi[(0, 0)],
                        f.phi[(0, 1)],
                        f.phi[(1, 0)],
                        f.phi[(1, 1)],
                        f.gamma0[(0, 0)],
                        f.gamma0[(1, 0)],
                        f.gamma1[(0, 0)],
                        f.gamma1[(1, 0)],
                    ]) {
                        dst.push(v);
                    }
                }
                let [f00, f01, f10, f11, g0u, g0v, g1u, g1v] = c;
                Recursion::Foh {
                    f00,
                    f01,
                    f10,
                    f11,
                    g0u,
                    g0v,
                    g1u,
                    g1v,
                }
            }
        };
        Ok(Self {
            n,
            nf: sys.nforces(),
            substeps: s,
            gamma,
            pb,
            cdiag: m.cdiag.clone(),
            w2,
            recursion,
            disp: OutputRows::new(&out.displacement, &m.phi, par),
            vel: OutputRows::new(&out.velocity, &m.phi, par),
            acc: OutputRows::new(&out.acceleration, &m.phi, par),
            ground_feed: out.ground.clone(),
            force_feed: out.force.clone(),
            dt,
            coupling: m.coupling,
            par,
        })
    }

    /// The asymmetry of `C M^-1 K` (see [`SecondOrderOptions::classical_tol`]).
    pub fn modal_coupling(&self) -> f64 {
        self.coupling
    }

    /// The outputs at `t = k dt` for `ground[k]` and `forces[c][k]` (linear between samples),
    /// from rest.
    pub fn run(&self, ground: &[f64], forces: &[Vec<f64>]) -> Result<SecondOrderRun, SimError> {
        check_signals(self.nf, ground, forces)?;
        let y = self.outputs(ground, forces);
        crate::second_order::finish(
            y,
            ground.len(),
            self.dt,
            Coordinates::Modal,
            Some(self.coupling),
        )
    }

    /// The modal loads at sub-step `j` after sample `k`: `-Gamma a_g + (Phi' B) f`.
    #[inline(always)]
    fn load(&self, ground: &[f64], forces: &[Vec<f64>], k: usize, j: usize, dst: &mut [f64]) {
        let s = self.substeps;
        let ag = sample(ground, k, j, s);
        for (d, g) in dst.iter_mut().zip(&self.gamma) {
            *d = -g * ag;
        }
        for (c, f) in forces.iter().enumerate() {
            let fc = sample(f, k, j, s);
            for (d, b) in dst.iter_mut().zip(self.pb.col_as_slice(c)) {
                *d += b * fc;
            }
        }
    }

    /// One step of every mode from `(u, v, a)` at load `p0` to load `p1`, in place.
    #[inline(always)]
    fn step(&self, u: &mut [f64], v: &mut [f64], a: &mut [f64], p0: &[f64], p1: &[f64]) {
        let n = self.n;
        let (u, v, a, p0, p1) = (&mut u[..n], &mut v[..n], &mut a[..n], &p0[..n], &p1[..n]);
        let h = self.dt / self.substeps as f64;
        match &self.recursion {
            Recursion::Newmark {
                beta,
                gamma,
                cu,
                cv,
                ca,
                inv_khat,
            } => {
                let (b, g) = (*beta, *gamma);
                let (c1, c2, c3) = (1.0 / (b * h * h), 1.0 / (b * h), 0.5 / b - 1.0);
                let (d1, d2, d3) = (g / (b * h), 1.0 - g / b, h * (1.0 - g / (2.0 * b)));
                let (cu, cv, ca, ik) = (&cu[..n], &cv[..n], &ca[..n], &inv_khat[..n]);
                for i in 0..n {
                    let (u0, v0, a0) = (u[i], v[i], a[i]);
                    let u1 = (p1[i] + cu[i] * u0 + cv[i] * v0 + ca[i] * a0) * ik[i];
                    let du = u1 - u0;
                    u[i] = u1;
                    v[i] = d1 * du + d2 * v0 + d3 * a0;
                    a[i] = c1 * du - c2 * v0 - c3 * a0;
                }
            }
            Recursion::Foh {
                f00,
                f01,
                f10,
                f11,
                g0u,
                g0v,
                g1u,
                g1v,
            } => {
                let (f00, f01, f10, f11) = (&f00[..n], &f01[..n], &f10[..n], &f11[..n]);
                let (g0u, g0v, g1u, g1v) = (&g0u[..n], &g0v[..n], &g1u[..n], &g1v[..n]);
                let (cm, w2) = (&self.cdiag[..n], &self.w2[..n]);
                for i in 0..n {
                    let (u0, v0) = (u[i], v[i]);
                    let u1 = f00[i] * u0 + f01[i] * v0 + g0u[i] * p0[i] + g1u[i] * p1[i];
                    let v1 = f10[i] * u0 + f11[i] * v0 + g0v[i] * p0[i] + g1v[i] * p1[i];
                    u[i] = u1;
                    v[i] = v1;
                    a[i] = p1[i] - cm[i] * v1 - w2[i] * u1;
                }
            }
        }
    }

    /// Steps `len` samples from sample `start`, writing each sample's modal displacements,
    /// velocities and accelerations into the history columns that are kept (an empty history
    /// is not kept). The loops run in the widest instruction set the processor has (pulp's
    /// runtime dispatch, as faer's kernels): every mode by the same operations at any width.
    fn step_block(
        &self,
        st: &mut Block,
        ground: &[f64],
        forces: &[Vec<f64>],
        start: usize,
        len: usize,
    ) {
        struct Op<'a> {
            plan: &'a ModalSecondOrderPlan,
            st: &'a mut Block,
            ground: &'a [f64],
            forces: &'a [Vec<f64>],
            start: usize,
            len: usize,
        }
        impl pulp::WithSimd for Op<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) {
                self.plan
                    .step_block_kernel(self.st, self.ground, self.forces, self.start, self.len)
            }
        }
        pulp::Arch::new().dispatch(Op {
            plan: self,
            st,
            ground,
            forces,
            start,
            len,
        })
    }

    #[inline(always)]
    fn step_block_kernel(
        &self,
        st: &mut Block,
        ground: &[f64],
        forces: &[Vec<f64>],
        start: usize,
        len: usize,
    ) {
        let (n, s) = (self.n, self.substeps);
        for col in 0..len {
            let k = start + col;
            if k > 0 {
                for j in 1..=s {
                    // the load at the end of sub-step j of the interval from sample k-1
                    let (kk, jj) = if j == s { (k, 0) } else { (k - 1, j) };
                    self.load(ground, forces, kk, jj, &mut st.p_next);
                    self.step(
                        &mut st.eta,
                        &mut st.deta,
                        &mut st.ddeta,
                        &st.p_now,
                        &st.p_next,
                    );
                    std::mem::swap(&mut st.p_now, &mut st.p_next);
                }
            }
            let cols = col * n..(col + 1) * n;
            for (h, x) in st.hist.iter_mut().zip([&st.eta, &st.deta, &st.ddeta]) {
                if !h.is_empty() {
                    h[cols.clone()].copy_from_slice(x);
                }
            }
        }
    }

    /// The output histories (inputs checked).
    fn outputs(&self, ground: &[f64], forces: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = self.n;
        let p = self.ground_feed.len();
        let steps = ground.len();
        let mut p_now = vec![0.0; n];
        self.load(ground, forces, 0, 0, &mut p_now);
        // column-major blocks of the modal histories (n x BLOCK); only the kinds some output
        // reads are kept
        let buf = |o: &OutputRows| vec![0.0; if o.rows.is_empty() { 0 } else { n * BLOCK }];
        let mut st = Block {
            eta: vec![0.0; n],
            deta: vec![0.0; n],
            ddeta: p_now.clone(), // from rest: eta'' = p
            p_now,
            p_next: vec![0.0; n],
            hist: [buf(&self.disp), buf(&self.vel), buf(&self.acc)],
        };
        // one allocation per output (`vec![v; p]` would clone v without its capacity)
        let mut y: Vec<Vec<f64>> = (0..p).map(|_| Vec::with_capacity(steps)).collect();
        let mut yb = Mat::<f64>::zeros(p, BLOCK);
        let mut part = Mat::<f64>::zeros(p, BLOCK);
        let mut start = 0;
        while start < steps {
            let len = BLOCK.min(steps - start);
            self.step_block(&mut st, ground, forces, start, len);
            // y = Cd Phi eta + Cv Phi eta' + Ca Phi eta'' on the nonzero rows
            yb.as_mut().subcols_mut(0, len).fill(0.0);
            for (o, b) in [&self.disp, &self.vel, &self.acc].into_iter().zip(&st.hist) {
                let r = o.rows.len();
                if r == 0 {
                    continue;
                }
                let hist = MatRef::from_column_major_slice(&b[..n * len], n, len);
                let mut dst = part.as_mut().submatrix_mut(0, 0, r, len);
                matmul(
                    dst.as_mut(),
                    Accum::Replace,
                    o.map.as_ref(),
                    hist,
                    1.0,
                    self.par,
                );
                for (local, &row) in o.rows.iter().enumerate() {
                    for col in 0..len {
                        yb[(row, col)] += part[(local, col)];
                    }
                }
            }
            for (o, yo) in y.iter_mut().enumerate() {
                let g = self.ground_feed[o];
                for col in 0..len {
                    let k = start + col;
                    let mut v = yb[(o, col)] + g * ground[k];
                    for (c, f) in forces.iter().enumerate() {
                        v += self.force_feed[(o, c)] * f[k];
                    }
                    yo.push(v);
                }
            }
            start += len;
        }
        y
    }
}

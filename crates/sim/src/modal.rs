//! The modal (block-diagonal) recursion of [`crate::LsimPlan`].
//!
//! The dense step `xi[k+1] = Phi xi[k] + S_u u[k]`, `r[k] = C_r xi[k] + D_r' u[k]` (see
//! [`crate::lsim`]) costs `2 n^2` flops and each step waits for the last. With
//! `Phi = V Lambda V^-1`, Lambda block diagonal with 1x1 and 2x2 blocks (plumb-lti's
//! [`plumb_lti::bdschur`]: real Schur form, then Bavely-Stewart decoupling by Sylvester
//! equations), the state `z = V^-1 xi` obeys
//!
//! ```text
//!   z[k+1] = Lambda z[k] + (V^-1 S_u) u[k],      r[k] = (C_r V) z[k] + D_r' u[k],
//! ```
//!
//! the same recursion in other coordinates: a step is O(n) (independent 1x1 and 2x2 blocks,
//! stored as separate arrays so that the loop vectorises), the input terms of a block of
//! steps are one matrix product and the recorded signals of the block another, as in the dense
//! loop. Clusters of eigenvalues that cannot be decoupled well stay together as small
//! quasi-triangular blocks.
//!
//! ## Error bound
//!
//! The modal run differs from the exact recursion on the same `Phi, S_u` by the error of the
//! transformation and by rounding. With `W` the computed `V^-1`, `E = W Phi V - Lambda` and
//! `F = W V - I` (both measured when the plan is built), each step commits in state component
//! i a local error of at most
//!
//! ```text
//!   f_i = sum_j (|E| + |F| + 2 eps |Lambda|)_ij zmax_j
//!       + sum_l ((|F| + 2 eps) |W S_u| + n eps |W| |S_u|)_il umax_l
//! ```
//!
//! (`zmax_j`, `umax_l`: the largest magnitude of state component j and input l over the run),
//! which block b of Lambda carries forward with the gain `A_b(N) = sum_{j<N} ||Lambda_b^j||`
//! over the run's N steps (a complex pair is scaled to rho times a rotation, so that
//! `A_b <= sqrt(2) sum rho_b^j`; larger clusters sum their powers). The bound on recorded
//! signal i is
//!
//! ```text
//!   e_i = sum_j |C~_ij| A_b(j)(N) max_{k in b(j)} f_k
//!       + sum_j (d_ij + eps ((n + m + 2) |C~_ij| + n (|C_r| |V|)_ij)) zmax_j
//! ```
//!
//! (`C~ = C_r V`; the second sum: output directions dropped from the product, `d_ij`, and the
//! rounding of the output product and of `C~`), and a run reports `max_i e_i / peak_i`. It is
//! a first-order bound on the deviation from the exact recursion; the tests check it against
//! the exact recursion in double-double arithmetic.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use plumb_dense::Parallelism;
use plumb_lti::{bdschur_with, BdschurOptions};

use crate::dense::{fill_inputs, record_block, DensePlan, Kernel, RunSetup, BLOCK};
use crate::histories::Histories;
use crate::matvec::matvec;
use crate::report::{LsimMethod, LsimPath, LsimReport, ModalReport};
use crate::SimError;

/// Bounds of the modal path.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ModalOptions {
    /// Largest entry of each Bavely-Stewart decoupling solution (plumb-lti
    /// [`BdschurOptions::pmax`]); default 100.
    pub pmax: f64,
    /// Largest diagonal block of Lambda (clusters of close eigenvalues); default 8.
    pub max_block: usize,
    /// `Auto` only: largest condition number `||V||_1 ||V^-1||_1` accepted; default 1e8.
    pub max_cond: f64,
    /// `Auto` only: largest error bound of a run relative to the peak of each recorded
    /// signal (see the module documentation); above it the run is repeated densely. Default
    /// 1e-9. The bound is conservative: on shear buildings of 5 to 200 stories under El
    /// Centro it is 70 to 330 times the observed deviation from the dense recursion.
    pub tolerance: f64,
    /// Parallelism of the set-up (`bdschur` and the transformed matrices); default
    /// [`Parallelism::Auto`], sequential at every order at present. The step loop's
    /// products take `LsimOptions::parallelism`.
    pub parallelism: Parallelism,
}

impl ModalOptions {
    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            pmax: 100.0,
            max_block: 8,
            max_cond: 1e8,
            tolerance: 1e-9,
            parallelism: Parallelism::Auto,
        }
    }
}

/// `Auto` takes the modal step only below this fraction of the dense step's cost, counted in
/// multiply-adds with the step recursion (sequential, one matrix-vector product after the
/// other) weighted [`SEQUENTIAL_WEIGHT`] times the blocked products of inputs and outputs:
/// the decomposition costs O(n^3) once.
const MODAL_COST_RATIO: f64 = 0.75;
/// A pair's second output direction is dropped when it is this small relative to the first
/// (its size enters the error bound).
const OUTPUT_DROP: f64 = 1e-11;
/// Relative cost of a multiply-add in the step recursion and in a blocked matrix product
/// (measured on the shear buildings of 5 to 200 stories: the dense recursion runs at about
/// half the rate of the output product).
const SEQUENTIAL_WEIGHT: usize = 2;
/// The set-up of the modal form (block diagonalisation, transformed matrices, error model)
/// in the units of the step costs: `SETUP_COST n^3 + SETUP_FIXED`, fitted to criterion
/// timings of single El Centro calls (benches/results/kernel-choices.md) so that such a call
/// takes the modal path from about 30 to 100 states, a reused plan wherever its step is
/// cheaper.
const SETUP_COST: f64 = 120.0;
const SETUP_FIXED: f64 = 4e6;
/// `Auto` keeps the dense recursion below this many states (the decomposition is not worth
/// its set-up there).
const MIN_MODAL_STATES: usize = 6;

/// A plan's choice: the modal plan when built, with the reason when not.
#[derive(Debug, Clone)]
pub(crate) struct ModalChoice {
    requested: LsimMethod,
    plan: Option<Box<ModalPlan>>,
    report: Option<ModalReport>,
    reason: Option<String>,
    tolerance: f64,
}

impl ModalChoice {
    /// The dense recursion, nothing asked.
    pub(crate) fn dense() -> Self {
        Self {
            requested: LsimMethod::Dense,
            plan: None,
            report: None,
            reason: None,
            tolerance: 0.0,
        }
    }

    /// `steps`: the samples the plan will run in all (a single call of `lsim_with` or
    /// `lsim_batch`); `None` for a plan kept for reuse, whose set-up is not counted.
    pub(crate) fn build(
        plan: &DensePlan,
        method: LsimMethod,
        opts: &ModalOptions,
        steps: Option<usize>,
    ) -> Result<Self, SimError> {
        let mut choice = Self {
            requested: method,
            tolerance: opts.tolerance,
            ..Self::dense()
        };
        if method == LsimMethod::Dense {
            return Ok(choice);
        }
        if !(opts.tolerance >= 0.0) || !(opts.max_cond >= 1.0) || !(opts.pmax >= 1.0) {
            return Err(SimError::InvalidOption {
                what: "modal",
                detail: format!(
                    "need tolerance >= 0, max_cond >= 1, pmax >= 1 (got {}, {}, {})",
                    opts.tolerance, opts.max_cond, opts.pmax
                ),
            });
        }
        let auto = method == LsimMethod::Auto;
        let n = plan.parts().2;
        if auto && n < MIN_MODAL_STATES {
            choice.reason = Some(format!(
                "{n} states: below {MIN_MODAL_STATES}, the dense step is as cheap"
            ));
            return Ok(choice);
        }
        if let (true, Some(steps)) = (auto, steps) {
            // One call: the O(n^3) set-up must pay for itself over the run (estimated step
            // costs: every block a pair, every state in the output product).
            let (_, _, n, m, r) = plan.parts();
            let dense = SEQUENTIAL_WEIGHT * n * (n + m) + r * (n + m);
            let modal = SEQUENTIAL_WEIGHT * 2 * n + n * m + r * (n + m) + n;
            let saved = steps as f64 * dense.saturating_sub(modal) as f64;
            let setup = SETUP_COST * (n as f64).powi(3) + SETUP_FIXED;
            if saved < setup {
                choice.reason = Some(format!(
                    "{steps} steps save about {saved:.1e} of the {setup:.1e} the block \
                     diagonalisation costs (in multiply-adds of the cost model)"
                ));
                return Ok(choice);
            }
        }
        let mp = match ModalPlan::new(plan, opts, auto) {
            Ok(Ok(mp)) => mp,
            Ok(Err(costly)) => {
                choice.reason = Some(costly);
                return Ok(choice);
            }
            Err(e) if auto => {
                choice.reason = Some(format!("no block-diagonal form: {e}"));
                return Ok(choice);
            }
            Err(e) => return Err(e),
        };
        let rep = mp.report.clone();
        choice.report = Some(rep.clone());
        if auto && !(rep.cond <= opts.max_cond) {
            choice.reason = Some(format!(
                "transformation condition {:.1e} above max_cond {:.1e}",
                rep.cond, opts.max_cond
            ));
        } else if auto && rep.step_cost as f64 > MODAL_COST_RATIO * rep.dense_step_cost as f64 {
            choice.reason = Some(format!(
                "modal step (cost {}) not cheaper than {MODAL_COST_RATIO} x the dense one ({})",
                rep.step_cost, rep.dense_step_cost
            ));
        } else {
            choice.plan = Some(Box::new(mp));
        }
        Ok(choice)
    }

    pub(crate) fn modal_plan(&self) -> Option<&ModalPlan> {
        self.plan.as_deref()
    }

    pub(crate) fn requested(&self) -> LsimMethod {
        self.requested
    }

    pub(crate) fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The plan-level report (no run yet).
    pub(crate) fn report(&self) -> LsimReport {
        LsimReport {
            requested: self.requested,
            path: if self.plan.is_some() {
                LsimPath::Modal
            } else {
                LsimPath::Dense
            },
            modal: self.report.clone(),
            fallback: self.reason.clone(),
        }
    }

    /// Runs `plan` by the chosen recursion and attaches the report.
    pub(crate) fn run<U: AsRef<[f64]>>(
        &self,
        plan: &DensePlan,
        u: &[U],
        setup: &RunSetup,
        kernel: Kernel,
    ) -> Result<Histories, SimError> {
        let mut report = self.report();
        let Some(mp) = &self.plan else {
            let mut h = plan.run(u, setup, kernel)?;
            h.report = Some(report);
            return Ok(h);
        };
        let (mut h, bound) = mp.run(plan, u, setup)?;
        if let Some(m) = report.modal.as_mut() {
            m.error_bound = Some(bound);
        }
        if self.requested == LsimMethod::Auto && !(bound <= self.tolerance) {
            h = plan.run(u, setup, kernel)?;
            report.path = LsimPath::Dense;
            report.fallback = Some(format!(
                "modal error bound {bound:.1e} of the peaks above the tolerance {:.1e}",
                self.tolerance
            ));
        }
        h.report = Some(report);
        Ok(h)
    }
}

/// A small diagonal block of Lambda kept whole (a cluster), column-major.
#[derive(Debug, Clone)]
struct Cluster {
    off: usize,
    k: usize,
    mat: Vec<f64>,
}

/// How a block of Lambda carries an error forward: `A(N) = sum_{j<N} ||Lambda_b^j||_inf`.
#[derive(Debug, Clone)]
enum Gain {
    /// `kappa sum_{j<N} rho^j`.
    Geometric { kappa: f64, rho: f64 },
    /// Sums of the powers' norms up to `2^i` steps, i = 0..=POWER_LOG2, and
    /// `||Lambda_b^H||`, H = 2^POWER_LOG2, for longer runs.
    Powers { sums: Vec<f64>, tail: f64 },
}

const POWER_LOG2: usize = 14;

impl Gain {
    fn of_powers(mat: &[f64], k: usize) -> Gain {
        let norm = |p: &[f64]| {
            (0..k)
                .map(|i| (0..k).map(|l| p[i + k * l].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let mut p: Vec<f64> = (0..k * k)
            .map(|x| if x % (k + 1) == 0 { 1.0 } else { 0.0 })
            .collect();
        let mut next = vec![0.0; k * k];
        let mut sums = Vec::with_capacity(POWER_LOG2 + 1);
        let mut sum = 0.0;
        let h = 1usize << POWER_LOG2;
        for j in 0..h {
            let pn = norm(&p);
            sum += pn;
            if (j + 1).is_power_of_two() {
                sums.push(sum);
            }
            if pn == 0.0 {
                break;
            }
            for c in 0..k {
                for i in 0..k {
                    next[i + k * c] = (0..k).map(|l| p[i + k * l] * mat[l + k * c]).sum();
                }
            }
            std::mem::swap(&mut p, &mut next);
        }
        let tail = norm(&p);
        while sums.len() <= POWER_LOG2 {
            sums.push(sum);
        }
        Gain::Powers { sums, tail }
    }

    fn over(&self, steps: usize) -> f64 {
        let nsteps = steps.max(1);
        match *self {
            Gain::Geometric { kappa, rho } => {
                let n = nsteps as f64;
                let sum = if (1.0 - rho).abs() < 1e-12 {
                    n
                } else {
                    (1.0 - rho.powf(n)) / (1.0 - rho)
                };
                kappa * sum
            }
            Gain::Powers { ref sums, tail } => {
                let h = 1usize << POWER_LOG2;
                if nsteps <= h {
                    sums[nsteps.next_power_of_two().trailing_zeros() as usize]
                } else {
                    let q = nsteps.div_ceil(h) as f64;
                    sums[POWER_LOG2] * q * tail.max(1.0).powf(q - 1.0)
                }
            }
        }
    }
}

/// The modal plan: Lambda in arrays, the transformed input and output matrices, and the error
/// model.
#[derive(Debug, Clone)]
pub(crate) struct ModalPlan {
    n: usize,
    m: usize,
    r: usize,
    /// 1x1 blocks (components 0..n1).
    n1: usize,
    /// 2x2 blocks of complex pairs. Layout of the state: second pair coordinates 0..n2, 1x1
    /// blocks n2..n2+n1, first pair coordinates n2+n1..n1+2 n2, clusters.
    n2: usize,
    /// The first `dropped` state components do not enter the recorded signals.
    dropped: usize,
    lam: Vec<f64>,
    /// Each pair block `[p q; r s]`, as four arrays.
    pair: [Vec<f64>; 4],
    /// The other blocks, after the pairs.
    clusters: Vec<Cluster>,
    /// `W S_u`, n x m column-major.
    bt: Vec<f64>,
    /// `[C_r V, D_r']`, r x (n + m) column-major.
    out: Vec<f64>,
    /// V (n x n, column-major), for the final state and the divergence check.
    v: Vec<f64>,
    /// W (n x n, column-major), for the initial state.
    w: Vec<f64>,
    v_inf: f64,
    /// Error model (see the module docs): `|C_r V|` (r x n), the block of each component and
    /// each block's components and gain, the local error per unit state component
    /// `|E| + |F| + 2 eps |Lambda|` (n x n) and per unit input `(|F| + 2 eps) |W S_u| +
    /// n eps |W| |S_u|` (n x m), and the output rounding per unit state component (r x n),
    /// all column-major.
    abs_c: Vec<f64>,
    block_of: Vec<usize>,
    gains: Vec<Gain>,
    err_state: Vec<f64>,
    err_input: Vec<f64>,
    out_round: Vec<f64>,
    pub(crate) report: ModalReport,
}

fn inf_norm(a: MatRef<'_, f64>) -> f64 {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn col_major(a: MatRef<'_, f64>) -> Vec<f64> {
    (0..a.ncols())
        .flat_map(|j| (0..a.nrows()).map(move |i| a[(i, j)]))
        .collect()
}

impl ModalPlan {
    /// The plan; with `reject_costly`, `Ok(Err(reason))` as soon as the block structure shows
    /// that its step would not be cheaper than [`MODAL_COST_RATIO`] times the dense one, before
    /// the error model's powers of the clusters (2^POWER_LOG2 products of each, the bulk of
    /// the set-up when a cluster is large) are computed.
    fn new(
        plan: &DensePlan,
        opts: &ModalOptions,
        reject_costly: bool,
    ) -> Result<Result<Self, String>, SimError> {
        let (step, _, n, m, r) = plan.parts();
        let nr = n + r;
        let top = MatRef::from_column_major_slice(step, nr, n + m);
        let phi = top.submatrix(0, 0, n, n);
        let s_u = top.submatrix(0, n, n, m);
        let c_r = top.submatrix(n, 0, r, n);
        let d_r = top.submatrix(n, n, r, m);
        let mut bd_opts = BdschurOptions::default();
        bd_opts.pmax = opts.pmax;
        bd_opts.max_block = opts.max_block;
        bd_opts.parallelism = opts.parallelism;
        let par = opts.parallelism.par(n);
        let mul = |a: MatRef<'_, f64>, b: MatRef<'_, f64>| plumb_dense::mul(a, b, par);
        let bd = bdschur_with(phi, &bd_opts)?;
        // Blocks: 1x1, complex pairs (2x2 in standard form), clusters.
        let is_pair = |&(s, k): &(usize, usize)| k == 2 && bd.d[(s + 1, s)] != 0.0;
        let reals: Vec<usize> = bd.blocks.iter().filter(|b| b.1 == 1).map(|b| b.0).collect();
        let others: Vec<(usize, usize)> = bd
            .blocks
            .iter()
            .filter(|b| b.1 > 1 && !is_pair(b))
            .copied()
            .collect();
        // Each pair's coordinates: a pair block in standard form `[a b; c a]`, b c < 0,
        // becomes rho times a rotation (a normal matrix, whose powers have 2-norm rho^j) after
        // the scaling diag(1, delta), delta = sqrt(|c| / |b|), of its second coordinate; a
        // rotation G of the two coordinates keeps that form and is chosen so that the second
        // column of `C_r V` is the smaller singular direction. Where it is negligible (a mode
        // seen through one combination of its coordinates, as displacements and drifts see a
        // classically damped mode) it is dropped from the output product.
        struct PairBasis {
            s: usize,
            t: Mat<f64>,
            droppable: bool,
        }
        let mut bases: Vec<PairBasis> = Vec::new();
        for &(s, _) in bd.blocks.iter().filter(|b| is_pair(b)) {
            let (b, c) = (bd.d[(s, s + 1)], bd.d[(s + 1, s)]);
            let dl = (c.abs() / b.abs()).sqrt();
            let vs = Mat::from_fn(n, 2, |i, j| {
                bd.v[(i, s + j)] * if j == 1 { dl } else { 1.0 }
            });
            let cs = mul(c_r, vs.as_ref());
            let dot = |x: usize, y: usize| (0..r).map(|i| cs[(i, x)] * cs[(i, y)]).sum::<f64>();
            let (g11, g12, g22) = (dot(0, 0), dot(0, 1), dot(1, 1));
            let th = 0.5 * (2.0 * g12).atan2(g11 - g22);
            let (co, si) = (th.cos(), th.sin());
            // T = diag(1, delta) G, G = [co -si; si co]: first column the larger direction
            let t = faer::mat![[co, -si], [dl * si, dl * co]];
            let ct2 = mul(cs.as_ref(), faer::mat![[co, -si], [si, co]].as_ref());
            let norm = |j: usize| (0..r).map(|i| ct2[(i, j)].powi(2)).sum::<f64>().sqrt();
            let droppable = r > 0 && norm(1) <= OUTPUT_DROP * norm(0);
            bases.push(PairBasis { s, t, droppable });
        }
        bases.sort_by_key(|p| !p.droppable);
        let (n1, n2) = (reals.len(), bases.len());
        let dropped = bases.iter().filter(|p| p.droppable).count();
        let cluster_cost: usize = others.iter().map(|&(_, k)| k * k).sum();
        let step_cost =
            SEQUENTIAL_WEIGHT * (n1 + 4 * n2 + cluster_cost) + n * m + r * (n - dropped + m) + n;
        let dense_step_cost = SEQUENTIAL_WEIGHT * n * (n + m) + r * (n + m);
        if reject_costly && step_cost as f64 > MODAL_COST_RATIO * dense_step_cost as f64 {
            return Ok(Err(format!(
                "modal step (cost {step_cost}) not cheaper than {MODAL_COST_RATIO} x the dense one ({dense_step_cost})"
            )));
        }
        // Layout: second pair coordinates (the dropped ones first), 1x1 blocks, first pair
        // coordinates, clusters. V = bd.v T, W = T^-1 bd.v_inv, Lambda = T^-1 D T.
        let mut v = Mat::<f64>::zeros(n, n);
        let mut w = Mat::<f64>::zeros(n, n);
        let mut lam_mat = Mat::<f64>::zeros(n, n);
        let (off_r, off_a, off_c) = (n2, n2 + n1, 2 * n2 + n1);
        let mut gains = Vec::new();
        let mut gain_of = vec![0; n];
        for (i, &s) in reals.iter().enumerate() {
            let j = off_r + i;
            v.col_mut(j).copy_from(bd.v.col(s));
            w.row_mut(j).copy_from(bd.v_inv.row(s));
            lam_mat[(j, j)] = bd.d[(s, s)];
            gain_of[j] = gains.len();
            gains.push(Gain::Geometric {
                kappa: 1.0,
                rho: bd.d[(s, s)].abs(),
            });
        }
        let mut pair = [vec![], vec![], vec![], vec![]];
        for (i, pb) in bases.iter().enumerate() {
            let s = pb.s;
            let t = &pb.t;
            let det = t[(0, 0)] * t[(1, 1)] - t[(0, 1)] * t[(1, 0)];
            let ti = faer::mat![
                [t[(1, 1)] / det, -t[(0, 1)] / det],
                [-t[(1, 0)] / det, t[(0, 0)] / det]
            ];
            let vs = mul(bd.v.as_ref().subcols(s, 2), t.as_ref());
            let ws = mul(ti.as_ref(), bd.v_inv.as_ref().subrows(s, 2));
            let blk = mul(
                mul(ti.as_ref(), bd.d.as_ref().submatrix(s, s, 2, 2)).as_ref(),
                t.as_ref(),
            );
            let (ja, jb) = (off_a + i, i);
            for (k, j) in [(0, ja), (1, jb)] {
                v.col_mut(j).copy_from(vs.col(k));
                w.row_mut(j).copy_from(ws.row(k));
            }
            lam_mat[(ja, ja)] = blk[(0, 0)];
            lam_mat[(ja, jb)] = blk[(0, 1)];
            lam_mat[(jb, ja)] = blk[(1, 0)];
            lam_mat[(jb, jb)] = blk[(1, 1)];
            for (arr, x) in
                pair.iter_mut()
                    .zip([blk[(0, 0)], blk[(0, 1)], blk[(1, 0)], blk[(1, 1)]])
            {
                arr.push(x);
            }
            gain_of[ja] = gains.len();
            gain_of[jb] = gains.len();
            let (a, b, c, d) = (
                bd.d[(s, s)],
                bd.d[(s, s + 1)],
                bd.d[(s + 1, s)],
                bd.d[(s + 1, s + 1)],
            );
            gains.push(Gain::Geometric {
                kappa: std::f64::consts::SQRT_2,
                rho: (a * d - b * c).abs().sqrt(),
            });
        }
        let mut clusters = Vec::new();
        let mut off = off_c;
        for &(s, k) in &others {
            for l in 0..k {
                v.col_mut(off + l).copy_from(bd.v.col(s + l));
                w.row_mut(off + l).copy_from(bd.v_inv.row(s + l));
                for i in 0..k {
                    lam_mat[(off + i, off + l)] = bd.d[(s + i, s + l)];
                }
                gain_of[off + l] = gains.len();
            }
            let mat = col_major(bd.d.as_ref().submatrix(s, s, k, k));
            gains.push(Gain::of_powers(&mat, k));
            clusters.push(Cluster { off, k, mat });
            off += k;
        }
        debug_assert_eq!(off, n);
        let eps = f64::EPSILON;
        let e = mul(w.as_ref(), mul(phi, v.as_ref()).as_ref()) - &lam_mat;
        let mut f = mul(w.as_ref(), v.as_ref());
        for i in 0..n {
            f[(i, i)] -= 1.0;
        }
        let bt = mul(w.as_ref(), s_u);
        let mut ct = mul(c_r, v.as_ref());
        let dropped_part = Mat::from_fn(r, dropped, |i, j| ct[(i, j)].abs());
        ct.as_mut().subcols_mut(0, dropped).fill(0.0);
        let abs = |a: MatRef<'_, f64>| Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)].abs());
        let (e_n, f_n) = (inf_norm(e.as_ref()), inf_norm(f.as_ref()));
        let ws = mul(abs(w.as_ref()).as_ref(), abs(s_u).as_ref());
        let cv = mul(abs(c_r).as_ref(), abs(v.as_ref()).as_ref());
        let abs_ct = abs(ct.as_ref());
        let out_round = Mat::from_fn(r, n, |i, j| {
            let d = if j < dropped {
                dropped_part[(i, j)]
            } else {
                0.0
            };
            d + eps * ((n + m + 2) as f64 * abs_ct[(i, j)] + n as f64 * cv[(i, j)])
        });
        let abs_f = abs(f.as_ref());
        let err_state = Mat::from_fn(n, n, |i, j| {
            e[(i, j)].abs() + abs_f[(i, j)] + 2.0 * eps * lam_mat[(i, j)].abs()
        });
        let mut err_input = mul(abs_f.as_ref(), abs(bt.as_ref()).as_ref());
        for j in 0..m {
            for i in 0..n {
                err_input[(i, j)] += 2.0 * eps * bt[(i, j)].abs() + n as f64 * eps * ws[(i, j)];
            }
        }

        let mut out = Mat::zeros(r, n + m);
        out.as_mut().submatrix_mut(0, 0, r, n).copy_from(&ct);
        out.as_mut().submatrix_mut(0, n, r, m).copy_from(d_r);
        let report = ModalReport {
            cond: bd.cond,
            blocks: bd.blocks.len(),
            largest_block: bd.largest_block(),
            residual: e_n,
            inverse_residual: f_n,
            output_states: n - dropped,
            step_cost,
            dense_step_cost,
            error_bound: None,
        };
        Ok(Ok(Self {
            n,
            m,
            r,
            n1,
            n2,
            dropped,
            lam: reals.iter().map(|&s| bd.d[(s, s)]).collect(),
            pair,
            clusters,
            bt: col_major(bt.as_ref()),
            out: col_major(out.as_ref()),
            v_inf: inf_norm(v.as_ref()),
            v: col_major(v.as_ref()),
            w: col_major(w.as_ref()),
            abs_c: col_major(abs_ct.as_ref()),
            block_of: gain_of,
            gains,
            err_state: col_major(err_state.as_ref()),
            err_input: col_major(err_input.as_ref()),
            out_round: col_major(out_round.as_ref()),
            report,
        }))
    }

    /// The error bound of a run relative to the recorded peaks (see the module docs), from
    /// the largest magnitude of each state component and each input over the run.
    fn error_bound(&self, peaks: &[f64], z_max: &[f64], u_max: &[f64], steps: usize) -> f64 {
        let (n, m, r) = (self.n, self.m, self.r);
        // local error of each component per step, then the largest in each block, carried
        let mut local = vec![0.0; n];
        for (j, &zj) in z_max.iter().enumerate() {
            for (i, l) in local.iter_mut().enumerate() {
                *l += self.err_state[i + n * j] * zj;
            }
        }
        for (j, &uj) in u_max.iter().enumerate().take(m) {
            for (i, l) in local.iter_mut().enumerate() {
                *l += self.err_input[i + n * j] * uj;
            }
        }
        let mut carried = vec![0.0_f64; self.gains.len()];
        for (&b, &l) in self.block_of.iter().zip(&local) {
            carried[b] = carried[b].max(l);
        }
        for (c, g) in carried.iter_mut().zip(&self.gains) {
            *c *= g.over(steps);
        }
        let mut worst = 0.0_f64;
        for (i, &peak) in peaks.iter().enumerate() {
            let e: f64 = (0..n)
                .map(|j| {
                    self.abs_c[i + r * j] * carried[self.block_of[j]]
                        + self.out_round[i + r * j] * z_max[j]
                })
                .sum();
            if e > 0.0 {
                worst = worst.max(if peak > 0.0 { e / peak } else { f64::INFINITY });
            } else if e.is_nan() {
                worst = f64::INFINITY;
            }
        }
        worst
    }

    /// One run; returns the histories and the error bound relative to the peaks.
    pub(crate) fn run<U: AsRef<[f64]>>(
        &self,
        plan: &DensePlan,
        u: &[U],
        setup: &RunSetup,
    ) -> Result<(Histories, f64), SimError> {
        let (n, m, r) = (self.n, self.m, self.r);
        let nm = n + m;
        let nsamp = setup.nsamp;
        let mut vblk = vec![0.0; nm * (BLOCK + 1)];
        let mut wblk = vec![0.0; if m > FUSED_INPUTS { n * BLOCK } else { 0 }];
        let mut yblk = vec![0.0; (BLOCK + 1) * r];
        let mut signals: Vec<Vec<f64>> = (0..r).map(|_| Vec::with_capacity(nsamp)).collect();
        self.state_to_modal(&setup.xi0, &mut vblk[..n]);
        for j in 0..m {
            vblk[n + j] = u[j].as_ref()[0];
        }
        let mut z_max: Vec<f64> = vblk[..n].iter().map(|x| x.abs()).collect();
        let u_max: Vec<f64> = u
            .iter()
            .map(|c| c.as_ref().iter().fold(0.0_f64, |a, x| a.max(x.abs())))
            .collect();
        // |xi| <= |V| |z|: only a z above this can be a divergence (then checked exactly).
        let z_limit = if self.v_inf > 0.0 {
            setup.bound / self.v_inf
        } else {
            f64::INFINITY
        };
        let bt = MatRef::from_column_major_slice(&self.bt, n, m);
        let s_out = MatRef::from_column_major_slice(&self.out, r, nm);
        let mut xi = vec![0.0; n];
        let mut block_max = vec![0.0; n];
        let mut k0 = 0;
        loop {
            let len = (nsamp - 1 - k0).min(BLOCK);
            fill_inputs(&mut vblk, nm, n, u, k0, len);
            if len > 0 {
                if m > FUSED_INPUTS {
                    let ublk = MatRef::from_column_major_slice(&vblk[..nm * len], nm, len);
                    let dst = MatMut::from_column_major_slice_mut(&mut wblk[..n * len], n, len);
                    matmul(dst, Accum::Replace, bt, ublk.subrows(n, m), 1.0, Par::Seq);
                }
                self.steps(&mut vblk, &wblk, len);
            }
            if !scan(&vblk, nm, n, len, &mut z_max, &mut block_max, z_limit) {
                for c in 1..=len {
                    let z = &vblk[c * nm..c * nm + n];
                    if z.iter().all(|x| x.abs() <= z_limit) {
                        continue;
                    }
                    self.modal_to_state(z, &mut xi);
                    let norm = xi.iter().fold(0.0_f64, |a, x| {
                        if x.is_nan() {
                            f64::INFINITY
                        } else {
                            a.max(x.abs())
                        }
                    });
                    if !(norm <= setup.bound) {
                        return Err(SimError::Diverged {
                            time: (k0 + c) as f64 * plan.dt(),
                            norm,
                            bound: setup.bound,
                        });
                    }
                }
            }
            let last = k0 + len == nsamp - 1;
            let cols = if last { len + 1 } else { len };
            record_block(
                &vblk,
                nm,
                cols,
                self.dropped,
                s_out,
                &mut yblk,
                &mut signals,
                Par::Seq,
            );
            vblk.copy_within(len * nm..(len + 1) * nm, 0);
            if last {
                break;
            }
            k0 += len;
        }
        // x[N-1] = V z[N-1] + Gamma1 u[N-1].
        let mut final_state = vec![0.0; n];
        self.modal_to_state(&vblk[..n], &mut final_state);
        let gamma1 = plan.parts().1;
        for j in 0..m {
            let uj = u[j].as_ref()[nsamp - 1];
            for i in 0..n {
                final_state[i] += gamma1[j * n + i] * uj;
            }
        }
        let h = plan.histories(nsamp, signals, final_state);
        let bound = self.error_bound(&h.peaks(), &z_max, &u_max, nsamp);
        Ok((h, bound))
    }

    /// `len` steps `z[c+1] = Lambda z[c] + w[c]` on the block buffer (columns of `n + m`
    /// rows, the state first) with the input terms `wblk` (n x len).
    fn steps(&self, vblk: &mut [f64], wblk: &[f64], len: usize) {
        #[cfg(target_arch = "x86_64")]
        {
            if has_fma() {
                // SAFETY: the processor has AVX2 and FMA (checked by has_fma), the only
                // requirement of the target-feature function.
                unsafe { chain_avx2_fma(self, vblk, wblk, len) };
                return;
            }
        }
        chain::<false>(self, vblk, wblk, len)
    }

    /// `z = W xi`.
    fn state_to_modal(&self, xi: &[f64], z: &mut [f64]) {
        matvec(z, &self.w, xi);
    }

    /// `xi = V z`.
    fn modal_to_state(&self, z: &[f64], xi: &mut [f64]) {
        matvec(xi, &self.v, z);
    }
}

/// Up to this many inputs the input terms `W S_u u[k]` are summed inside the step loop;
/// with more, each block's are one matrix product first.
const FUSED_INPUTS: usize = 4;

/// Updates the largest magnitude of each state component over columns `1..=len` of the
/// block buffer (`block_max`: this block's, `z_max`: the run's); returns false when a
/// column may exceed `limit` or holds a NaN (the caller then checks exactly). The maxima are
/// selects that vectorise (and skip NaNs); a NaN in a block's state stays in it (the blocks
/// are decoupled and `NaN x + w` is NaN), so the last column shows it.
fn scan(
    vblk: &[f64],
    nm: usize,
    n: usize,
    len: usize,
    z_max: &mut [f64],
    block_max: &mut [f64],
    limit: f64,
) -> bool {
    block_max.fill(0.0);
    for c in 1..=len {
        for (bm, &x) in block_max.iter_mut().zip(&vblk[c * nm..c * nm + n]) {
            let a = x.abs();
            *bm = if a > *bm { a } else { *bm };
        }
    }
    let mut ok = true;
    for (zm, &bm) in z_max.iter_mut().zip(block_max.iter()) {
        *zm = zm.max(bm);
        ok &= bm <= limit;
    }
    ok && vblk[len * nm..len * nm + n].iter().all(|x| !x.is_nan())
}

#[cfg(target_arch = "x86_64")]
fn has_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn chain_avx2_fma(p: &ModalPlan, vblk: &mut [f64], wblk: &[f64], len: usize) {
    chain::<true>(p, vblk, wblk, len)
}

#[inline(always)]
fn fma<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Successive steps of one run through the block buffer (column c+1 from column c), with
/// the input terms from `wblk` or, for few inputs, summed here from the buffer's inputs.
#[inline(always)]
fn chain<const FMA: bool>(p: &ModalPlan, vblk: &mut [f64], wblk: &[f64], len: usize) {
    let (n, m) = (p.n, p.m);
    let nm = n + m;
    for c in 0..len {
        let (done, rest) = vblk.split_at_mut((c + 1) * nm);
        let (z, u) = done[c * nm..].split_at(n);
        let next = &mut rest[..n];
        if m > FUSED_INPUTS {
            next.copy_from_slice(&wblk[c * n..(c + 1) * n]);
        } else {
            next.fill(0.0);
            for (j, &uj) in u.iter().enumerate() {
                for (x, &b) in next.iter_mut().zip(&p.bt[j * n..(j + 1) * n]) {
                    *x = fma::<FMA>(b, uj, *x);
                }
            }
        }
        step::<FMA>(p, z, next);
    }
}

/// `next = Lambda z + next` (next holding the input terms): the 1x1 blocks, the pairs (as
/// four arrays, so that the loop vectorises), then the clusters.
#[inline(always)]
fn step<const FMA: bool>(p: &ModalPlan, z: &[f64], next: &mut [f64]) {
    let (n1, n2) = (p.n1, p.n2);
    let [pa, pb, pc, pd] = &p.pair;
    let (pa, pb, pc, pd) = (&pa[..n2], &pb[..n2], &pc[..n2], &pd[..n2]);
    let lam = &p.lam[..n1];
    {
        let (nb, next_rest) = next.split_at_mut(n2);
        let (next_r, next_rest) = next_rest.split_at_mut(n1);
        let na = &mut next_rest[..n2];
        let zr = &z[n2..n2 + n1];
        for i in 0..n1 {
            next_r[i] = fma::<FMA>(lam[i], zr[i], next_r[i]);
        }
        let (za, zb) = (&z[n2 + n1..n1 + 2 * n2], &z[..n2]);
        for j in 0..n2 {
            na[j] = fma::<FMA>(pa[j], za[j], fma::<FMA>(pb[j], zb[j], na[j]));
            nb[j] = fma::<FMA>(pc[j], za[j], fma::<FMA>(pd[j], zb[j], nb[j]));
        }
    }
    for cl in &p.clusters {
        let (off, k) = (cl.off, cl.k);
        for i in 0..k {
            let mut acc = next[off + i];
            for l in 0..k {
                acc = fma::<FMA>(cl.mat[i + k * l], z[off + l], acc);
            }
            next[off + i] = acc;
        }
    }
}

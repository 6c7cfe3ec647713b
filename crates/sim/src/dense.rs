//! The dense recursion of an exact LTI simulation ([`crate::LsimPlan`]): the discretised
//! step matrix `[Phi, Phi Gamma1 + Gamma0; C_r, C_r Gamma1 + D_r]` on `xi[k] = x[k] - Gamma1
//! u[k]` (see [`crate::lsim`]), what a run is set up with (hold, recorded signals, divergence
//! rule, kernel) and the block buffers that the modal recursion (module `modal`) shares.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use plumb_dense::{mul, norm_inf, Parallelism};
use plumb_lti::StateSpace;

use crate::histories::Histories;
use crate::inputs::{check_channels, check_dt};
use crate::SimError;

/// How the inputs behave between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Hold {
    /// Piecewise constant (zero-order hold).
    Zoh,
    /// Piecewise linear (first-order / triangle hold): exact for records.
    #[default]
    Foh,
}

/// Which signals to record, chosen before the run.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Recording {
    /// All states, named `x1`, `x2`, ...
    States,
    /// All outputs, with the system's output names.
    #[default]
    Outputs,
    /// All states, then all outputs.
    StatesAndOutputs,
    /// The outputs with these indices (0-based), in this order.
    OutputIndices(Vec<usize>),
    /// The outputs with these names, in this order.
    OutputNames(Vec<String>),
}

/// When a run counts as diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Divergence {
    /// `|x|_inf > growth * (|x0|_inf + N (|Gamma0|_inf + |Gamma1|_inf) max|u|)`, N the number of
    /// steps: the bracket bounds the state of a system whose transition matrix powers have norm
    /// at most 1, so `growth` is the transient amplification allowed. Default `Growth(1e6)`.
    Growth(f64),
    /// `|x|_inf > bound` (absolute, in the state's units).
    Bound(f64),
}

impl Default for Divergence {
    fn default() -> Self {
        Divergence::Growth(1e6)
    }
}

/// The dense kernel of the step loop's state recursion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kernel {
    /// Hand-written register-blocked matrix-vector product (AVX2 + FMA where the processor
    /// has them, chosen at run time): faster than faer's general product at step-loop sizes
    /// (`cargo bench -p plumb-sim --bench lsim`; benches/results/kernel-choices.md).
    #[default]
    Loops,
    /// faer's `matmul` per step (the general routine; kept as a cross-check).
    Faer,
}

/// The dense recursion of a plan: the step matrix and its recorded rows, reusable across
/// input sets.
#[derive(Debug, Clone)]
pub(crate) struct DensePlan {
    n: usize,
    m: usize,
    r: usize,
    dt: f64,
    /// (n + r) x (n + m), column-major contiguous.
    step: Vec<f64>,
    /// Gamma1 (n x m, column-major): x = xi + Gamma1 u.
    gamma1: Vec<f64>,
    /// inf-norms of Gamma0 + Gamma1 (for the growth rule).
    gamma_norm: f64,
    names: Vec<String>,
    /// Parallelism of the block products of the recorded signals.
    par: Par,
}

/// What a run needs besides the inputs: checked sizes, the shifted initial state
/// `xi[0] = x0 - Gamma1 u[0]` and the divergence bound.
#[derive(Clone)]
pub(crate) struct RunSetup {
    pub(crate) nsamp: usize,
    pub(crate) xi0: Vec<f64>,
    pub(crate) bound: f64,
}

/// Samples per block of the step loops: the block buffers stay in cache.
pub(crate) const BLOCK: usize = 256;

/// Rows of C and D to record.
fn record_rows(sys: &StateSpace, record: &Recording) -> Result<(Vec<usize>, bool), SimError> {
    let p = sys.noutputs();
    Ok(match record {
        Recording::States => (vec![], true),
        Recording::Outputs => ((0..p).collect(), false),
        Recording::StatesAndOutputs => ((0..p).collect(), true),
        Recording::OutputIndices(ix) => {
            if let Some(&i) = ix.iter().find(|&&i| i >= p) {
                return Err(SimError::Index {
                    what: "output",
                    index: i,
                    available: p,
                });
            }
            (ix.clone(), false)
        }
        Recording::OutputNames(names) => {
            let mut rows = Vec::with_capacity(names.len());
            for name in names {
                let i = sys
                    .output_names
                    .iter()
                    .position(|n| n == name)
                    .ok_or_else(|| SimError::UnknownSignal {
                        what: "output",
                        name: name.clone(),
                    })?;
                rows.push(i);
            }
            (rows, false)
        }
    })
}

impl DensePlan {
    /// Discretises `sys` at step `dt` with `hold` (plumb-lti `c2d_foh` / `c2d_zoh`) and fixes
    /// the recorded signals.
    pub(crate) fn new(
        sys: &StateSpace,
        dt: f64,
        hold: Hold,
        record: &Recording,
    ) -> Result<Self, SimError> {
        check_dt(dt, "dt")?;
        let (phi, gamma0, gamma1) = match hold {
            Hold::Foh => {
                let f = sys.c2d_foh(dt)?;
                (f.phi, f.gamma0, f.gamma1)
            }
            Hold::Zoh => {
                let z = sys.c2d_zoh(dt)?;
                let g1 = Mat::zeros(z.b.nrows(), z.b.ncols());
                (z.a, z.b, g1)
            }
        };
        Self::from_matrices(sys, phi, gamma0, gamma1, dt, record)
    }

    /// The recursion of given discrete matrices `x[k+1] = phi x[k] + gamma0 u[k] + gamma1
    /// u[k+1]` (ZOH: `gamma1 = 0`), recording from `sys`'s C and D.
    pub(crate) fn from_matrices(
        sys: &StateSpace,
        phi: Mat<f64>,
        gamma0: Mat<f64>,
        gamma1: Mat<f64>,
        dt: f64,
        record: &Recording,
    ) -> Result<Self, SimError> {
        let (n, m) = (sys.nstates(), sys.ninputs());
        for (mat, what, r, c) in [
            (&phi, "Phi", n, n),
            (&gamma0, "Gamma0", n, m),
            (&gamma1, "Gamma1", n, m),
        ] {
            if mat.nrows() != r || mat.ncols() != c {
                return Err(SimError::Interconnection {
                    what,
                    detail: format!(
                        "discrete matrix is {}x{}, expected {r}x{c}",
                        mat.nrows(),
                        mat.ncols()
                    ),
                });
            }
        }
        let (rows, states) = record_rows(sys, record)?;
        let mut names: Vec<String> = Vec::new();
        if states {
            names.extend((1..=n).map(|i| format!("x{i}")));
        }
        names.extend(rows.iter().map(|&i| sys.output_names[i].clone()));
        let r = names.len();
        let ns = if states { n } else { 0 };

        // Top block: [Phi, Phi Gamma1 + Gamma0].
        let par = Parallelism::Auto.par(n);
        let mut top_u = mul(&phi, &gamma1, par);
        top_u += &gamma0;
        // Recorded outputs: [C_r, C_r Gamma1 + D_r].
        let cr = Mat::from_fn(rows.len(), n, |i, j| sys.c[(rows[i], j)]);
        let dr = Mat::from_fn(rows.len(), m, |i, j| sys.d[(rows[i], j)]);
        let mut out_u = mul(&cr, &gamma1, par);
        out_u += &dr;

        let nr = n + r;
        let mut step = vec![0.0; nr * (n + m)];
        for j in 0..n + m {
            let col = &mut step[j * nr..(j + 1) * nr];
            for i in 0..n {
                col[i] = if j < n {
                    phi[(i, j)]
                } else {
                    top_u[(i, j - n)]
                };
            }
            for i in 0..ns {
                col[n + i] = if j < n {
                    if i == j {
                        1.0
                    } else {
                        0.0
                    }
                } else {
                    gamma1[(i, j - n)]
                };
            }
            for i in 0..rows.len() {
                col[n + ns + i] = if j < n { cr[(i, j)] } else { out_u[(i, j - n)] };
            }
        }
        let g1: Vec<f64> = (0..m)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .map(|(i, j)| gamma1[(i, j)])
            .collect();
        Ok(Self {
            n,
            m,
            r,
            dt,
            step,
            gamma1: g1,
            gamma_norm: norm_inf(&gamma0) + norm_inf(&gamma1),
            names,
            par,
        })
    }

    /// The step matrix `[Phi, S_u; C_r, D_r']` ((n + r) x (n + m), column-major), the
    /// shift `Gamma1` (n x m) and the sizes (n, m, r).
    pub(crate) fn parts(&self) -> (&[f64], &[f64], usize, usize, usize) {
        (&self.step, &self.gamma1, self.n, self.m, self.r)
    }

    /// Sets the parallelism of the block products of the recorded signals.
    pub(crate) fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.par = parallelism.par(self.n + self.r);
        self
    }

    pub(crate) fn nrecorded(&self) -> usize {
        self.r
    }

    pub(crate) fn names(&self) -> &[String] {
        &self.names
    }

    pub(crate) fn dt(&self) -> f64 {
        self.dt
    }

    /// Checks the inputs and the initial state and fixes the divergence bound.
    pub(crate) fn setup<U: AsRef<[f64]>>(
        &self,
        u: &[U],
        x0: Option<&[f64]>,
        divergence: Divergence,
    ) -> Result<RunSetup, SimError> {
        let (n, m) = (self.n, self.m);
        if u.len() != m {
            return Err(SimError::ChannelCount {
                what: "lsim inputs",
                expected: m,
                found: u.len(),
            });
        }
        let nsamp = check_channels(u, "lsim inputs", None)?;
        if nsamp == 0 {
            return Err(SimError::InputLength {
                what: "lsim inputs",
                channel: 0,
                expected: 1,
                found: 0,
            });
        }
        let mut xi = vec![0.0; n];
        if let Some(x0) = x0 {
            if x0.len() != n {
                return Err(SimError::InitialState {
                    expected: n,
                    detail: format!("{} entries given", x0.len()),
                });
            }
            if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
                return Err(SimError::InitialState {
                    expected: n,
                    detail: format!("entry {i} is not finite"),
                });
            }
            xi.copy_from_slice(x0);
        }
        let x0_norm = xi.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let u_max = u
            .iter()
            .flat_map(|c| c.as_ref().iter())
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        let bound = match divergence {
            Divergence::Bound(b) => b,
            Divergence::Growth(g) => {
                let reference = x0_norm + nsamp as f64 * self.gamma_norm * u_max;
                if reference == 0.0 {
                    f64::INFINITY
                } else {
                    g * reference
                }
            }
        };
        // xi[0] = x0 - Gamma1 u[0].
        for j in 0..m {
            let uj = u[j].as_ref()[0];
            for i in 0..n {
                xi[i] -= self.gamma1[j * n + i] * uj;
            }
        }
        Ok(RunSetup {
            nsamp,
            xi0: xi,
            bound,
        })
    }

    /// The dense recursion.
    pub(crate) fn run<U: AsRef<[f64]>>(
        &self,
        u: &[U],
        setup: &RunSetup,
        kernel: Kernel,
    ) -> Result<Histories, SimError> {
        let (n, m, r) = (self.n, self.m, self.r);
        let (nsamp, bound) = (setup.nsamp, setup.bound);
        let xi = &setup.xi0;

        // The run goes in blocks of BLOCK samples through a small buffer
        // V = [v_0 v_1 ... v_len], v_c = [xi[k0 + c]; u[k0 + c]], (n + m) x (BLOCK + 1)
        // column-major: the recursion writes xi[k+1] = S_top v_k into the next column, then
        // the block's recorded signals come from one product Y' = V' S_out', and the last
        // column starts the next block. The buffers stay in cache and are allocated once.
        let nm = n + m;
        let nr = n + r;
        let step_ref = MatRef::from_column_major_slice(&self.step, nr, nm);
        let s_top = step_ref.subrows(0, n);
        let s_out = step_ref.subrows(n, r);
        let s_top_buf: Vec<f64> = (0..nm)
            .flat_map(|j| self.step[j * nr..j * nr + n].iter().copied())
            .collect();
        let mut vblk = vec![0.0; nm * (BLOCK + 1)];
        let mut yblk = vec![0.0; (BLOCK + 1) * r];
        let mut signals: Vec<Vec<f64>> = (0..r).map(|_| Vec::with_capacity(nsamp)).collect();
        vblk[..n].copy_from_slice(xi);
        for j in 0..m {
            vblk[n + j] = u[j].as_ref()[0];
        }
        let mut k0 = 0;
        loop {
            let len = (nsamp - 1 - k0).min(BLOCK);
            fill_inputs(&mut vblk, nm, n, u, k0, len);
            for c in 0..len {
                let (done, rest) = vblk.split_at_mut((c + 1) * nm);
                let v = &done[c * nm..];
                let next = &mut rest[..n];
                match kernel {
                    Kernel::Loops => crate::matvec::matvec(next, &s_top_buf, v),
                    Kernel::Faer => {
                        let dst = MatMut::from_column_major_slice_mut(next, n, 1);
                        let rhs = MatRef::from_column_major_slice(v, nm, 1);
                        matmul(dst, Accum::Replace, s_top, rhs, 1.0, Par::Seq);
                    }
                }
            }
            // Divergence, checked once per block (branch-free scan, then the first offender).
            let exceeds = |x: &f64| !(x.abs() <= bound);
            let any = (1..=len).fold(false, |acc, c| {
                acc | vblk[c * nm..c * nm + n]
                    .iter()
                    .fold(false, |a, x| a | exceeds(x))
            });
            if any {
                let c = (1..=len)
                    .find(|&c| vblk[c * nm..c * nm + n].iter().any(exceeds))
                    .unwrap_or(len);
                let norm = vblk[c * nm..c * nm + n].iter().fold(0.0_f64, |a, x| {
                    if x.is_nan() {
                        f64::INFINITY
                    } else {
                        a.max(x.abs())
                    }
                });
                return Err(SimError::Diverged {
                    time: (k0 + c) as f64 * self.dt,
                    norm,
                    bound,
                });
            }
            // Recorded samples k0 .. k0 + len - 1 (and the last one in the last block).
            let last = k0 + len == nsamp - 1;
            let cols = if last { len + 1 } else { len };
            record_block(&vblk, nm, cols, 0, s_out, &mut yblk, &mut signals, self.par);
            // the block's last column (the final state in the last block) starts the next one
            vblk.copy_within(len * nm..(len + 1) * nm, 0);
            if last {
                break;
            }
            k0 += len;
        }
        let v = &vblk[..nm];
        // x[N-1] = xi[N-1] + Gamma1 u[N-1].
        let mut final_state = v[..n].to_vec();
        for j in 0..m {
            let uj = u[j].as_ref()[nsamp - 1];
            for i in 0..n {
                final_state[i] += self.gamma1[j * n + i] * uj;
            }
        }
        Ok(self.histories(nsamp, signals, final_state))
    }

    /// The histories of a run (times from 0, no units, no report yet).
    pub(crate) fn histories(
        &self,
        nsamp: usize,
        signals: Vec<Vec<f64>>,
        final_state: Vec<f64>,
    ) -> Histories {
        Histories {
            t: (0..nsamp).map(|k| k as f64 * self.dt).collect(),
            names: self.names.clone(),
            units: vec![String::new(); self.r],
            signals,
            final_state,
            report: None,
        }
    }
}

/// Puts `u[k0 + 1 ..= k0 + len]` into the input rows (from row `n`) of columns `1..=len` of
/// the block buffer (columns of `nm` rows).
pub(crate) fn fill_inputs<U: AsRef<[f64]>>(
    vblk: &mut [f64],
    nm: usize,
    n: usize,
    u: &[U],
    k0: usize,
    len: usize,
) {
    for (j, ch) in u.iter().enumerate() {
        let uj = &ch.as_ref()[k0 + 1..=k0 + len];
        for (col, &x) in vblk[nm..].chunks_exact_mut(nm).zip(uj) {
            col[n + j] = x;
        }
    }
}

/// The recorded signals of one block: `Y' = V' S_out'` over the block's first `cols` columns
/// `v_c = [state; u]` of `vblk` (`nm` rows), appended to `signals`; the first `skip` rows
/// (state components with zero columns in `S_out`) are left out of the product.
// The block's buffers and its output map, each borrowed from the caller's step loop.
#[allow(clippy::too_many_arguments)]
pub(crate) fn record_block(
    vblk: &[f64],
    nm: usize,
    cols: usize,
    skip: usize,
    s_out: MatRef<'_, f64>,
    yblk: &mut [f64],
    signals: &mut [Vec<f64>],
    par: Par,
) {
    let r = s_out.nrows();
    if r == 0 || cols == 0 {
        return;
    }
    let vmat =
        MatRef::from_column_major_slice(&vblk[..nm * cols], nm, cols).subrows(skip, nm - skip);
    let s_out = s_out.subcols(skip, nm - skip);
    let dst = MatMut::from_column_major_slice_mut(&mut yblk[..cols * r], cols, r);
    matmul(
        dst,
        Accum::Replace,
        vmat.transpose(),
        s_out.transpose(),
        1.0,
        par,
    );
    for (sig, y) in signals.iter_mut().zip(yblk.chunks_exact(cols)) {
        sig.extend_from_slice(y);
    }
}

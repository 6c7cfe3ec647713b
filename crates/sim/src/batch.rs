//! Batched simulation: many input histories through one [`LsimPlan`] in one call (Monte Carlo
//! over noise seeds, many records, tradeoff points that share a closed loop), and intensities
//! by scaling.
//!
//! On the dense path the states of all runs form one matrix (n x runs, a column per run), so
//! that each step is one matrix product `[Phi S_u] [X; U]` and the recorded signals of the
//! step one more; on the modal path (O(n) per step, outputs a product per block of samples
//! already) the runs go one after the other. Runs are split over threads in contiguous
//! groups; every product inside a thread is sequential.
//! Runs of different lengths share the time axis from sample 0: each stops at its own last
//! sample (the shorter ones are padded with zero input, which changes nothing before their
//! end), and their results have their own lengths.
//!
//! By default only each run's peaks and RMS values are kept (1,000 runs of 50 signals over
//! 5,372 samples are 2 GB of histories); full histories on request.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use crate::dense::{Divergence, RunSetup};
use crate::lsim::{windowed_inputs, LsimOptions, LsimPlan};
use crate::modal::ModalPlan;
use crate::report::{LsimMethod, LsimPath, LsimReport};
use crate::{Histories, SimError};
use plumb_dense::Parallelism;
use plumb_lti::StateSpace;

/// [`lsim_batch_with`] with the default [`LsimOptions`] and [`BatchOptions`]: the exact FOH
/// run from rest of every output, peaks and RMS only, the runs over the available threads.
pub fn lsim_batch<R, U>(sys: &StateSpace, runs: &[R], dt: f64) -> Result<BatchLsim, SimError>
where
    R: AsRef<[U]> + Sync,
    U: AsRef<[f64]> + Sync,
{
    lsim_batch_with(
        sys,
        runs,
        dt,
        &LsimOptions::default(),
        &BatchOptions::default(),
    )
}

/// `lsim` of many runs through one system (see [`LsimPlan::run_batch`]): each run is one
/// slice per input at step `dt`; the window, refinement, hold, recorded signals, initial
/// state (the same for every run) and recursion come from `opts`.
pub fn lsim_batch_with<R, U>(
    sys: &StateSpace,
    runs: &[R],
    dt: f64,
    opts: &LsimOptions,
    batch: &BatchOptions,
) -> Result<BatchLsim, SimError>
where
    R: AsRef<[U]> + Sync,
    U: AsRef<[f64]> + Sync,
{
    let mut prepared = Vec::with_capacity(runs.len());
    let (mut dt_run, mut t0) = (dt, 0.0);
    for (i, r) in runs.iter().enumerate() {
        let (w, d, t) = windowed_inputs(sys, r.as_ref(), dt, opts).map_err(|e| SimError::Run {
            run: i,
            source: Box::new(e),
        })?;
        prepared.push(w);
        (dt_run, t0) = (d, t);
    }
    let steps = prepared.iter().map(|r| r.first().map_or(0, Vec::len)).sum();
    let plan = LsimPlan::from_options(sys, dt_run, opts, steps)?;
    let mut out = plan.run_batch(
        &prepared,
        opts.x0.as_deref(),
        &BatchOptions {
            divergence: opts.divergence,
            ..*batch
        },
    )?;
    if let Some(hs) = out.histories.as_mut() {
        for h in hs {
            for (k, t) in h.t.iter_mut().enumerate() {
                *t = t0 + k as f64 * dt_run;
            }
        }
    }
    Ok(out)
}

/// The threads a batch splits its runs over (see [`BatchOptions::parallelism`]).
fn run_threads(par: Parallelism) -> usize {
    let available = || std::thread::available_parallelism().map_or(1, |t| t.get());
    match par {
        Parallelism::Sequential => 1,
        Parallelism::Rayon { threads } if threads > 0 => threads,
        // Auto, Rayon { threads: 0 } (and any later choice)
        _ => available(),
    }
}

/// Options of [`LsimPlan::run_batch`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct BatchOptions {
    /// Keep every run's full histories (default false: peaks and RMS only).
    pub keep_histories: bool,
    /// Threads to split the runs over: `Auto` (the default) and `Rayon { threads: 0 }` use
    /// the available parallelism, `Rayon { threads: n }` n threads, `Sequential` one. Each
    /// run is the same whatever the choice (every product inside a run is sequential).
    pub parallelism: Parallelism,
    /// Divergence rule, applied to each run (default `Growth(1e6)`; [`lsim_batch_with`] takes
    /// the one of its `LsimOptions`).
    pub divergence: Divergence,
}

impl BatchOptions {
    /// Sets [`BatchOptions::parallelism`].
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

/// The results of a batch: per run, the peak and RMS value of every recorded signal, the
/// final state, and on request the full histories.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchLsim {
    /// Names of the recorded signals.
    pub names: Vec<String>,
    /// The step (s).
    pub dt: f64,
    /// Samples of each run.
    pub lengths: Vec<usize>,
    /// `peaks[run][signal]`: the largest absolute value.
    pub peaks: Vec<Vec<f64>>,
    /// `rms[run][signal]`: the root-mean-square value.
    pub rms: Vec<Vec<f64>>,
    /// The state at each run's last sample.
    pub final_states: Vec<Vec<f64>>,
    /// Each run's histories, with `keep_histories`.
    pub histories: Option<Vec<Histories>>,
    /// The recursion of the batch (the modal error bound is the largest over the runs that
    /// kept the modal result).
    pub report: LsimReport,
    /// Runs that `Auto` simulated again densely because their modal error bound exceeded the
    /// tolerance.
    pub dense_runs: Vec<usize>,
}

impl BatchLsim {
    /// Number of runs.
    pub fn len(&self) -> usize {
        self.lengths.len()
    }

    /// Whether the batch has no runs.
    pub fn is_empty(&self) -> bool {
        self.lengths.is_empty()
    }

    /// The results of the same runs with every input scaled by `s` (an intensity), from a zero
    /// initial state: exact by linearity (the response of a linear system from rest to `s u`
    /// is `s` times its response to `u`), so one simulation serves every intensity. Peaks
    /// and RMS values scale by `|s|`, histories and final states by `s`. Not valid for runs
    /// from a nonzero initial state or for nonlinear devices.
    pub fn scaled(&self, s: f64) -> BatchLsim {
        let scale = |v: &Vec<Vec<f64>>, f: f64| -> Vec<Vec<f64>> {
            v.iter()
                .map(|r| r.iter().map(|x| x * f).collect())
                .collect()
        };
        BatchLsim {
            peaks: scale(&self.peaks, s.abs()),
            rms: scale(&self.rms, s.abs()),
            final_states: scale(&self.final_states, s),
            histories: self
                .histories
                .as_ref()
                .map(|hs| hs.iter().map(|h| h.scaled(s)).collect()),
            ..self.clone()
        }
    }
}

/// One group of runs' results.
struct Group {
    peaks: Vec<Vec<f64>>,
    rms: Vec<Vec<f64>>,
    final_states: Vec<Vec<f64>>,
    histories: Option<Vec<Vec<Vec<f64>>>>,
    /// Modal error bound of each run (0 for the dense recursion).
    bounds: Vec<f64>,
}

impl LsimPlan {
    /// Simulates every run of `runs` (each one slice per input, sample k at `k dt`) from the
    /// same initial state `x0` (default zero) in one call; see the module documentation of
    /// [`crate::batch`] for how. Errors name the run at fault ([`SimError::Run`]).
    pub fn run_batch<R, U>(
        &self,
        runs: &[R],
        x0: Option<&[f64]>,
        opts: &BatchOptions,
    ) -> Result<BatchLsim, SimError>
    where
        R: AsRef<[U]> + Sync,
        U: AsRef<[f64]> + Sync,
    {
        let setups: Vec<RunSetup> = runs
            .iter()
            .enumerate()
            .map(|(i, r)| {
                self.setup(r.as_ref(), x0, opts.divergence)
                    .map_err(|e| SimError::Run {
                        run: i,
                        source: Box::new(e),
                    })
            })
            .collect::<Result<_, _>>()?;
        let choice = self.modal_choice();
        let modal = choice.modal_plan();
        let threads = run_threads(opts.parallelism);
        let mut g = self.groups(runs, &setups, opts.keep_histories, modal, threads)?;
        let mut report = choice.report();
        let mut dense_runs = Vec::new();
        if modal.is_some() {
            let worst = g.bounds.iter().fold(0.0_f64, |a, &b| a.max(b));
            if choice.requested() == LsimMethod::Auto {
                dense_runs = (0..runs.len())
                    .filter(|&i| !(g.bounds[i] <= choice.tolerance()))
                    .collect();
            }
            if !dense_runs.is_empty() {
                let sub: Vec<&R> = dense_runs.iter().map(|&i| &runs[i]).collect();
                let sub_setups: Vec<RunSetup> =
                    dense_runs.iter().map(|&i| setups[i].clone()).collect();
                let d = self.groups(&sub, &sub_setups, opts.keep_histories, None, threads)?;
                for (k, &i) in dense_runs.iter().enumerate() {
                    g.peaks[i].clone_from(&d.peaks[k]);
                    g.rms[i].clone_from(&d.rms[k]);
                    g.final_states[i].clone_from(&d.final_states[k]);
                    g.bounds[i] = 0.0;
                    if let (Some(h), Some(dh)) = (g.histories.as_mut(), d.histories.as_ref()) {
                        h[i].clone_from(&dh[k]);
                    }
                }
                report.fallback = Some(format!(
                    "{} of {} runs above the modal tolerance {:.1e} (largest bound {worst:.1e}) \
                     simulated densely",
                    dense_runs.len(),
                    runs.len(),
                    choice.tolerance()
                ));
                if dense_runs.len() == runs.len() {
                    report.path = LsimPath::Dense;
                }
            }
            let kept = g.bounds.iter().fold(0.0_f64, |a, &b| a.max(b));
            if let Some(m) = report.modal.as_mut() {
                m.error_bound = Some(kept);
            }
        }
        let lengths: Vec<usize> = setups.iter().map(|s| s.nsamp).collect();
        let histories = g.histories.map(|hs| {
            hs.into_iter()
                .zip(&lengths)
                .zip(&g.final_states)
                .map(|((signals, &len), fs)| {
                    let mut h = self.dense().histories(len, signals, fs.clone());
                    h.report = Some(report.clone());
                    h
                })
                .collect()
        });
        Ok(BatchLsim {
            names: self.names().to_vec(),
            dt: self.dt(),
            lengths,
            peaks: g.peaks,
            rms: g.rms,
            final_states: g.final_states,
            histories,
            report,
            dense_runs,
        })
    }

    /// The runs split into contiguous groups, one per thread, each simulated by `group`.
    fn groups<R, U>(
        &self,
        runs: &[R],
        setups: &[RunSetup],
        keep: bool,
        modal: Option<&ModalPlan>,
        threads: usize,
    ) -> Result<Group, SimError>
    where
        R: AsRef<[U]> + Sync,
        U: AsRef<[f64]> + Sync,
    {
        let threads = threads.clamp(1, runs.len().max(1));
        let size = runs.len().div_ceil(threads).max(1);
        let parts: Vec<Result<Group, SimError>> = if threads == 1 {
            vec![self.group(runs, setups, 0, keep, modal)]
        } else {
            std::thread::scope(|scope| {
                let handles: Vec<_> = runs
                    .chunks(size)
                    .zip(setups.chunks(size))
                    .enumerate()
                    .map(|(i, (r, s))| scope.spawn(move || self.group(r, s, i * size, keep, modal)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("a batch thread panicked"))
                    .collect()
            })
        };
        let mut out = Group {
            peaks: vec![],
            rms: vec![],
            final_states: vec![],
            histories: keep.then(Vec::new),
            bounds: vec![],
        };
        for p in parts {
            let p = p?;
            out.peaks.extend(p.peaks);
            out.rms.extend(p.rms);
            out.final_states.extend(p.final_states);
            out.bounds.extend(p.bounds);
            if let (Some(h), Some(ph)) = (out.histories.as_mut(), p.histories) {
                h.extend(ph);
            }
        }
        Ok(out)
    }

    /// One group of runs: by the modal recursion one run after the other (its step is O(n)
    /// and its outputs a product per block of samples already), by the dense one step by step
    /// with the states as the columns of one matrix. `first` is the index of the group's
    /// first run (for error messages).
    fn group<R, U>(
        &self,
        runs: &[R],
        setups: &[RunSetup],
        first: usize,
        keep: bool,
        modal: Option<&ModalPlan>,
    ) -> Result<Group, SimError>
    where
        R: AsRef<[U]>,
        U: AsRef<[f64]>,
    {
        if let Some(mp) = modal {
            return self.modal_group(runs, setups, first, keep, mp);
        }
        let (step, gamma1, n, m, r) = self.dense().parts();
        let nm = n + m;
        let cols = runs.len();
        let lens: Vec<usize> = setups.iter().map(|s| s.nsamp).collect();
        let steps = lens.iter().copied().max().unwrap_or(0);
        let dense = MatRef::from_column_major_slice(step, n + r, nm);
        let (s_top, s_out) = (dense.subrows(0, n), dense.subrows(n, r));
        let mut v = vec![0.0; nm * cols];
        let mut vn = vec![0.0; nm * cols];
        let mut y = vec![0.0; r * cols];
        let mut peaks = vec![vec![0.0_f64; r]; cols];
        let mut sumsq = vec![vec![0.0_f64; r]; cols];
        let mut finals = vec![vec![0.0; n]; cols];
        let mut hist: Option<Vec<Vec<Vec<f64>>>> = keep.then(|| {
            lens.iter()
                .map(|&l| (0..r).map(|_| Vec::with_capacity(l)).collect())
                .collect()
        });
        let input_at = |c: usize, j: usize, k: usize| -> f64 {
            if k < lens[c] {
                runs[c].as_ref()[j].as_ref()[k]
            } else {
                0.0
            }
        };
        for c in 0..cols {
            let col = &mut v[c * nm..(c + 1) * nm];
            col[..n].copy_from_slice(&setups[c].xi0);
            for j in 0..m {
                col[n + j] = input_at(c, j, 0);
            }
        }
        for k in 0..steps {
            // recorded signals of sample k
            if r > 0 {
                let dst = MatMut::from_column_major_slice_mut(&mut y, r, cols);
                let src = MatRef::from_column_major_slice(&v, nm, cols);
                matmul(dst, Accum::Replace, s_out, src, 1.0, Par::Seq);
            }
            for c in 0..cols {
                if k >= lens[c] {
                    continue;
                }
                let yc = &y[c * r..(c + 1) * r];
                for (i, &x) in yc.iter().enumerate() {
                    peaks[c][i] = peaks[c][i].max(x.abs());
                    sumsq[c][i] += x * x;
                }
                if let Some(h) = hist.as_mut() {
                    for (sig, &x) in h[c].iter_mut().zip(yc) {
                        sig.push(x);
                    }
                }
                if k + 1 == lens[c] {
                    // x = xi + Gamma1 u at the run's last sample; then the run rests
                    let col = &mut v[c * nm..(c + 1) * nm];
                    finals[c].copy_from_slice(&col[..n]);
                    for j in 0..m {
                        for i in 0..n {
                            finals[c][i] += gamma1[j * n + i] * col[n + j];
                        }
                    }
                    col.fill(0.0);
                }
            }
            if k + 1 == steps {
                break;
            }
            // next states: [Phi S_u] [X; U]
            let src = MatRef::from_column_major_slice(&v, nm, cols);
            let dst = MatMut::from_column_major_slice_with_stride_mut(&mut vn, n, cols, nm);
            matmul(dst, Accum::Replace, s_top, src, 1.0, Par::Seq);
            for c in 0..cols {
                let col = &mut vn[c * nm..(c + 1) * nm];
                for j in 0..m {
                    col[n + j] = input_at(c, j, k + 1);
                }
                if k + 1 >= lens[c] {
                    col[..n].fill(0.0);
                    continue;
                }
                let state = &col[..n];
                if state.iter().any(|x| !(x.abs() <= setups[c].bound)) {
                    let norm = state.iter().fold(0.0_f64, |a, x| {
                        if x.is_nan() {
                            f64::INFINITY
                        } else {
                            a.max(x.abs())
                        }
                    });
                    return Err(SimError::Run {
                        run: first + c,
                        source: Box::new(SimError::Diverged {
                            time: (k + 1) as f64 * self.dt(),
                            norm,
                            bound: setups[c].bound,
                        }),
                    });
                }
            }
            std::mem::swap(&mut v, &mut vn);
        }
        let rms = sumsq
            .iter()
            .zip(&lens)
            .map(|(s, &l)| s.iter().map(|x| (x / l as f64).sqrt()).collect())
            .collect();
        Ok(Group {
            peaks,
            rms,
            final_states: finals,
            histories: hist,
            bounds: vec![0.0; cols],
        })
    }
}

impl LsimPlan {
    /// A group of runs by the modal recursion, one after the other.
    fn modal_group<R, U>(
        &self,
        runs: &[R],
        setups: &[RunSetup],
        first: usize,
        keep: bool,
        mp: &ModalPlan,
    ) -> Result<Group, SimError>
    where
        R: AsRef<[U]>,
        U: AsRef<[f64]>,
    {
        let mut g = Group {
            peaks: Vec::with_capacity(runs.len()),
            rms: Vec::with_capacity(runs.len()),
            final_states: Vec::with_capacity(runs.len()),
            histories: keep.then(Vec::new),
            bounds: Vec::with_capacity(runs.len()),
        };
        for (c, (run, setup)) in runs.iter().zip(setups).enumerate() {
            let (h, bound) =
                mp.run(self.dense(), run.as_ref(), setup)
                    .map_err(|e| SimError::Run {
                        run: first + c,
                        source: Box::new(e),
                    })?;
            g.peaks.push(h.peaks());
            g.rms.push(h.rms());
            g.bounds.push(bound);
            g.final_states.push(h.final_state);
            if let Some(hs) = g.histories.as_mut() {
                hs.push(h.signals);
            }
        }
        Ok(g)
    }
}

impl Histories {
    /// The histories of the same run with its inputs scaled by `s` (an intensity), from a
    /// zero initial state: exact by linearity (the response of a linear system from rest to
    /// `s u` is `s` times its response to `u`); every signal and the final state are scaled
    /// by `s`. Not valid for runs from a nonzero initial state or with nonlinear devices.
    pub fn scaled(&self, s: f64) -> Histories {
        Histories {
            signals: self
                .signals
                .iter()
                .map(|sig| sig.iter().map(|x| x * s).collect())
                .collect(),
            final_state: self.final_state.iter().map(|x| x * s).collect(),
            ..self.clone()
        }
    }
}

impl LsimPlan {
    /// Simulates `u` once from rest and returns the histories at each intensity of `scales`
    /// (`scales[i] u`), exact by linearity (see [`Histories::scaled`]): one simulation for
    /// every intensity. An absolute divergence bound is applied to the largest intensity.
    pub fn run_intensities<U: AsRef<[f64]>>(
        &self,
        u: &[U],
        scales: &[f64],
        divergence: Divergence,
    ) -> Result<Vec<Histories>, SimError> {
        if let Some(i) = scales.iter().position(|s| !s.is_finite()) {
            return Err(SimError::InvalidOption {
                what: "intensity scales",
                detail: format!("scale {i} is not finite"),
            });
        }
        let largest = scales.iter().fold(0.0_f64, |a, s| a.max(s.abs()));
        let divergence = match divergence {
            Divergence::Bound(b) if largest > 0.0 => Divergence::Bound(b / largest),
            d => d,
        };
        let unit = self.run(u, None, divergence, Default::default())?;
        Ok(scales.iter().map(|&s| unit.scaled(s)).collect())
    }
}

//! mu-synthesis by D-K iteration (Doyle, "Structured uncertainty in control system design",
//! CDC 1985; Skogestad & Postlethwaite, *Multivariable Feedback Control*, 2nd ed., sec. 8.12;
//! MATLAB's `musyn`).
//!
//! The plant P has the uncertainty channel first and the performance channel next:
//! inputs `[w_delta; w; u]`, outputs `[z_delta; z; y]`. Robust performance is mu for the
//! structure `diag(Delta, Delta_p)` with `Delta_p` a full complex block `w <- z`; its D
//! scaling is fixed at 1. Each iteration:
//!
//! 1. **K-step**: `hinfsyn` (plumb-synthesis, with its verified gamma iteration) on the
//!    D-scaled plant `D_L P D_R^-1`, `D_L = diag(F_i on z_delta_i, I)`,
//!    `D_R^-1 = diag(1 / F_i on w_delta_i, I)`; the first iteration has D = I. From the
//!    second on, the gamma search starts from the bracket `[0.8, 1.1]` times the last
//!    analysis' complex mu peak (hinfsyn's `bracket_hint`: a starting guess, every level is
//!    still tested).
//! 2. **Verification**: the loop `F_l(P, K)` built by plumb-lti must be stable (its poles),
//!    and the D-scaled loop's H-infinity norm is computed by plumb-lti's `hinf_norm`
//!    (Bruinsma-Steinbuch) independently of the Riccati equations.
//! 3. **Analysis**: mu of `F_l(P, K)` over frequency ([`crate::mu_frequency`]), with the
//!    real blocks' D-G bound for the reported peak.
//! 4. **D-step**: the complex bound's frequency-wise D of each uncertainty block is fitted by
//!    a stable, minimum-phase filter ([`crate::dfit`]): constants in the first D-step, then
//!    up to `filter_order`, weighted by `(mu(w) / peak)^2` (where the scaling matters).
//!
//! The K-step treats real parameters as complex (the classical complex D-K iteration); the
//! analysis and the stopping rule use the mixed mu, so the iterates are judged by the real
//! structure. The iteration stops after `max_iter` K-steps, when a K-step fails, or when the
//! peak mu has not improved by `rel_tol` in two iterations; the iterate with the smallest
//! peak mu is returned. hinfsyn's controller at gamma_opt can have very fast poles; the
//! default K-step options back off to `1.05 gamma_opt`. Should the backed-off level fail
//! hinfsyn's verification (a Riccati residual, say, on a badly conditioned scaled plant), the
//! level is raised by 1.1, 1.25 and 1.5 in turn (each fully verified) before the iteration
//! stops.

use std::time::Instant;

use plumb_lti::StateSpace;
use plumb_synthesis::{hinfsyn, HinfOptions, HinfSolution, SynthesisError};

use crate::dfit::{fit_dscaling, DFilter};
use crate::{
    mu_frequency_with, Block, BlockStructure, MuAnalysis, MuOptions, Parallelism, RobustError,
};

/// Options of [`musyn_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MusynOptions {
    /// Largest number of K-steps (default 10).
    pub max_iter: usize,
    /// Largest order of each fitted D filter (default 2; 0 keeps constant scalings).
    pub filter_order: usize,
    /// Of the fits up to `filter_order`, the lowest order whose RMS log-magnitude error is
    /// within this of the best (default 0.05, i.e. about 5 %).
    pub order_tol: f64,
    /// Relative improvement of the peak mu below which an iteration counts as no progress
    /// (default 0.005).
    pub rel_tol: f64,
    /// Options of each K-step (default: gamma to 1e-3 relative, backoff 1.05).
    pub hinf: HinfOptions,
    /// Options of each mu analysis (default [`MuOptions::default`]).
    pub mu: MuOptions,
    /// How faer's kernels run (default [`Parallelism::Auto`]); passed to the analyses.
    pub parallelism: Parallelism,
}

impl Default for MusynOptions {
    fn default() -> Self {
        Self {
            max_iter: 10,
            filter_order: 2,
            order_tol: 0.05,
            rel_tol: 0.005,
            hinf: HinfOptions::default().with_rel_tol(1e-3).with_backoff(1.05),
            mu: MuOptions::default(),
            parallelism: Parallelism::Auto,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl MusynOptions {
    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

impl MusynOptions {
    fn validate(&self) -> Result<(), RobustError> {
        let bad = |what, value, why| Err(RobustError::InvalidOption { what, value, why });
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be >= 1");
        }
        if self.filter_order > 8 {
            return bad("filter_order", self.filter_order as f64, "must be <= 8");
        }
        if !(self.rel_tol.is_finite() && self.rel_tol >= 0.0) {
            return bad("rel_tol", self.rel_tol, "must be >= 0");
        }
        if !(self.order_tol.is_finite() && self.order_tol >= 0.0) {
            return bad("order_tol", self.order_tol, "must be >= 0");
        }
        self.mu.validate()
    }
}

/// One D-K iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct MusynIteration {
    /// The level hinfsyn built the controller for, and its verified optimum.
    pub gamma: f64,
    pub gamma_opt: f64,
    /// The D-scaled loop's H-infinity norm (Bruinsma-Steinbuch, independent of the Riccati
    /// equations).
    pub scaled_norm: f64,
    /// Peak of the mu upper bound (mixed where the structure has real blocks).
    pub mu_peak: f64,
    /// Peak of the complex mu upper bound (what the K-step can see).
    pub complex_mu_peak: f64,
    /// Controller order.
    pub order: usize,
    /// Order of each D filter the K-step used.
    pub filter_orders: Vec<usize>,
    /// Wall-clock seconds of the K-step and of the analysis.
    pub synthesis_seconds: f64,
    pub analysis_seconds: f64,
}

/// Why the D-K iteration stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// `max_iter` K-steps were made.
    MaxIterations,
    /// The peak mu did not improve by `rel_tol` in two iterations.
    NoProgress,
    /// A K-step found no verified controller (after the first: the first one's failure is
    /// an error of [`musyn`]).
    KStepFailed {
        iteration: usize,
        error: SynthesisError,
    },
}

/// Result of [`musyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct MusynSolution {
    /// The best controller (u = K y, positive feedback).
    pub controller: StateSpace,
    /// Its peak mu (robust performance structure).
    pub mu_peak: f64,
    /// Its loop `F_l(P, K)`: inputs `[w_delta; w]`, outputs `[z_delta; z]`.
    pub closed_loop: StateSpace,
    /// The mu analysis of that loop.
    pub analysis: MuAnalysis,
    /// The D filters it was designed with (one per uncertainty block).
    pub scalings: Vec<DFilter>,
    /// Which iteration it is (0-based).
    pub best: usize,
    /// Every iteration.
    pub history: Vec<MusynIteration>,
    /// Why the iteration stopped.
    pub stop: StopReason,
    /// The structure analysed: the uncertainty blocks and, when P has a performance channel,
    /// the full performance block last.
    pub structure: BlockStructure,
}

/// [`musyn_with`] with the default [`MusynOptions`]: at most 10 D-K iterations, D filters up
/// to order 2, each K-step's gamma to 1e-3 relative with backoff 1.05.
pub fn musyn(
    p: &StateSpace,
    uncertainty: &BlockStructure,
    nmeas: usize,
    ncon: usize,
) -> Result<MusynSolution, RobustError> {
    musyn_with(p, uncertainty, nmeas, ncon, &MusynOptions::default())
}

/// mu-synthesis by D-K iteration (see the module docs): P has inputs `[w_delta; w; u]` and
/// outputs `[z_delta; z; y]`, the uncertainty channel sized by `uncertainty`, the last `nmeas`
/// outputs measured, the last `ncon` inputs controlled.
pub fn musyn_with(
    p: &StateSpace,
    uncertainty: &BlockStructure,
    nmeas: usize,
    ncon: usize,
    opts: &MusynOptions,
) -> Result<MusynSolution, RobustError> {
    opts.validate()?;
    let (nzd, nwd) = (uncertainty.nz(), uncertainty.nw());
    if p.ninputs() < nwd + ncon || p.noutputs() < nzd + nmeas {
        return Err(RobustError::Dimension {
            what: "plant for the uncertainty channel, measurements and controls",
            expected: format!("at least {} outputs and {} inputs", nzd + nmeas, nwd + ncon),
            found: format!("{} outputs, {} inputs", p.noutputs(), p.ninputs()),
        });
    }
    p.partition(nmeas, ncon)?;
    let nw = p.ninputs() - nwd - ncon;
    let nz = p.noutputs() - nzd - nmeas;
    let structure = if nw > 0 && nz > 0 {
        uncertainty.with(Block::Full { rows: nw, cols: nz })?
    } else {
        uncertainty.clone()
    };
    let mu_opts = MuOptions {
        parallelism: opts.parallelism,
        ..opts.mu.clone()
    };
    let nblocks = uncertainty.len();
    let mut filters: Vec<DFilter> = vec![DFilter::constant(1.0); nblocks];
    let mut history: Vec<MusynIteration> = Vec::new();
    let mut best: Option<(usize, StateSpace, StateSpace, MuAnalysis, Vec<DFilter>)> = None;
    let mut stalled = 0;
    let mut stop = StopReason::MaxIterations;
    for it in 0..opts.max_iter {
        let t0 = Instant::now();
        let scaled = scale_plant(p, uncertainty, &filters)?;
        // The last analysis' complex peak is what the new scalings were fitted to: the old
        // controller nearly achieves it on the new scaled plant, so gamma_opt is near below.
        let hinf = match (history.last(), opts.hinf.bracket_hint) {
            (Some(h), None) if opts.hinf.gamma.is_none() => opts
                .hinf
                .clone()
                .with_bracket_hint((0.8 * h.complex_mu_peak, 1.1 * h.complex_mu_peak)),
            _ => opts.hinf.clone(),
        };
        let (sol, gamma_opt) = match k_step(&scaled, nmeas, ncon, &hinf) {
            Ok(s) => s,
            Err(e) if it == 0 => {
                return Err(RobustError::Synthesis {
                    what: "K-step with D = I".into(),
                    source: e,
                })
            }
            Err(error) => {
                stop = StopReason::KStepFailed {
                    iteration: it,
                    error,
                };
                break;
            }
        };
        let k = sol.controller;
        let cl = p.lft_lower(&k, nmeas, ncon)?;
        let abscissa = cl.spectral_abscissa()?;
        if !(abscissa < 0.0) {
            // hinfsyn verified the scaled loop; the unscaled one has the same poles plus the
            // filters' (stable) ones, so this is a failure of the verification itself.
            return Err(RobustError::Unstable {
                what: "the D-K iterate's closed loop",
                abscissa,
            });
        }
        let scaled_cl = scaled.lft_lower(&k, nmeas, ncon)?;
        let scaled_norm = scaled_cl.hinf_norm()?.norm;
        let synthesis_seconds = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let analysis = mu_frequency_with(&cl, &structure, &mu_opts)?;
        let analysis_seconds = t1.elapsed().as_secs_f64();
        history.push(MusynIteration {
            gamma: sol.gamma,
            gamma_opt,
            scaled_norm,
            mu_peak: analysis.peak_upper,
            complex_mu_peak: analysis.peak_complex_upper,
            order: k.nstates(),
            filter_orders: filters.iter().map(DFilter::order).collect(),
            synthesis_seconds,
            analysis_seconds,
        });
        let peak = analysis.peak_upper;
        let improved = best
            .as_ref()
            .is_none_or(|b| peak < b.3.peak_upper * (1.0 - opts.rel_tol));
        // The next D-step's filters, fitted to this loop's complex-bound scalings.
        let order = if it == 0 { 0 } else { opts.filter_order };
        let next = fit_filters(&analysis, nblocks, order, opts.order_tol)?;
        if best.as_ref().is_none_or(|b| peak < b.3.peak_upper) {
            best = Some((it, k, cl, analysis, filters.clone()));
        }
        stalled = if improved { 0 } else { stalled + 1 };
        if stalled >= 2 {
            stop = StopReason::NoProgress;
            break;
        }
        filters = next;
    }
    let (best_it, controller, closed_loop, analysis, scalings) =
        best.expect("the first iteration either succeeds or returns an error");
    Ok(MusynSolution {
        controller,
        mu_peak: analysis.peak_upper,
        closed_loop,
        analysis,
        scalings,
        best: best_it,
        history,
        stop,
        structure,
    })
}

/// hinfsyn with the options; when the backed-off level fails verification, fixed levels
/// 1.1, 1.25 and 1.5 times higher. Returns the solution and gamma_opt.
fn k_step(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    hinf: &HinfOptions,
) -> Result<(HinfSolution, f64), SynthesisError> {
    match hinfsyn(p, nmeas, ncon, hinf) {
        Ok(s) => {
            let g = s.gamma_opt;
            Ok((s, g))
        }
        Err(SynthesisError::Infeasible { gamma, diagnostics })
            if hinf.gamma.is_none() && hinf.backoff > 1.0 =>
        {
            let gamma_opt = gamma / hinf.backoff;
            let mut last = SynthesisError::Infeasible { gamma, diagnostics };
            for f in [1.1, 1.25, 1.5] {
                let fixed = hinf.clone().with_gamma(gamma * f);
                match hinfsyn(p, nmeas, ncon, &fixed) {
                    Ok(s) => return Ok((s, gamma_opt)),
                    Err(e) => last = e,
                }
            }
            Err(last)
        }
        Err(e) => Err(e),
    }
}

/// One filter per uncertainty block fitted to the analysis' complex-bound D scalings.
fn fit_filters(
    analysis: &MuAnalysis,
    nblocks: usize,
    order: usize,
    order_tol: f64,
) -> Result<Vec<DFilter>, RobustError> {
    let peak = analysis.peak_complex_upper.max(1e-300);
    let w = &analysis.frequencies;
    // Weight (mu / peak)^2 times the local log spacing of the grid (refined clusters do not
    // dominate); frequency 0 gets the spacing of its neighbour.
    let spacing: Vec<f64> = (0..w.len())
        .map(|i| {
            let lw = |j: usize| w[j].max(w.get(1).copied().unwrap_or(1.0) * 1e-3).ln();
            let l = if i > 0 { lw(i) - lw(i - 1) } else { 0.0 };
            let r = if i + 1 < w.len() {
                lw(i + 1) - lw(i)
            } else {
                0.0
            };
            0.5 * (l + r)
        })
        .collect();
    let weights: Vec<f64> = (0..w.len())
        .map(|i| (analysis.complex_upper[i] / peak).powi(2) * spacing[i].max(1e-6))
        .collect();
    (0..nblocks)
        .map(|b| {
            let d: Vec<f64> = analysis.scalings.iter().map(|s| s[b]).collect();
            fit_dscaling(w, &d, &weights, order, order_tol)
        })
        .collect()
}

/// `D_L P D_R^-1`: the filters on the uncertainty channel's outputs and the inverse filters
/// on its inputs (one filter per block, on all of the block's signals).
fn scale_plant(
    p: &StateSpace,
    uncertainty: &BlockStructure,
    filters: &[DFilter],
) -> Result<StateSpace, RobustError> {
    if filters.iter().all(|f| f.order() == 0 && f.gain == 1.0) {
        return Ok(p.clone());
    }
    let side = |inverse: bool, nrest: usize| -> Result<StateSpace, RobustError> {
        let mut sys: Option<StateSpace> = None;
        for (b, f) in filters.iter().enumerate() {
            let n = if inverse {
                uncertainty.w_range(b).len()
            } else {
                uncertainty.z_range(b).len()
            };
            let one = f.state_space(inverse)?;
            for _ in 0..n {
                sys = Some(match sys {
                    None => one.clone(),
                    Some(s) => s.append(&one)?,
                });
            }
        }
        let rest = StateSpace::gain(faer::Mat::identity(nrest, nrest))?;
        Ok(match sys {
            None => rest,
            Some(s) => s.append(&rest)?,
        })
    };
    let right = side(true, p.ninputs() - uncertainty.nw())?;
    let left = side(false, p.noutputs() - uncertainty.nz())?;
    let scaled = right.series(p)?.series(&left)?;
    Ok(scaled
        .with_input_names(p.input_names.clone())?
        .with_output_names(p.output_names.clone())?)
}

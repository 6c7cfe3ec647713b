//! The level of the returned H-infinity controller: a controller that can be built.
//!
//! The central controller at gamma_opt is optimal on paper but, near the optimum,
//! `Z = (I - gamma^-2 Y X)^-1` is ill-conditioned and some loops are close to cheap sensing:
//! the controller gets poles far above the plant's dynamics (on the seed plant 4e4 to 1e8
//! rad/s at the default `rel_tol`, up to 3e9 rad/s closer to the optimum, the plain design's
//! unstable) and a closed loop that loses stability when the plant is a few per cent off. MATLAB's hinfsyn returns a level slightly above the optimum and limits the
//! controller's gain for the same reason. After the gamma iteration has found gamma_opt (which
//! stays the verified optimum), this step picks the level of the returned controller:
//!
//! - the smallest level `gamma` in `[backoff gamma_opt, level_cap gamma_opt]` (found by
//!   bisection in log scale to `level_tol` relative, from the range's geometric midpoint; the
//!   cap is examined only when the midpoint fails) whose central controller
//!   1. has its fastest pole, `max |pole(K)|`, at most the pole limit: by default
//!      `pole_factor` (100) times the largest modulus of the open-loop plant's poles, which for
//!      a building's generalised plant is its highest natural frequency
//!      (`HinfOptions::max_controller_pole` sets it in rad/s instead; a plant whose poles are
//!      all at the origin has no default limit);
//!   2. keeps the closed loop stable under every multiplicative perturbation `(I + Delta)`
//!      of the measured outputs with `||Delta||_inf <= output_margin`, i.e.
//!      `||T_o||_inf < 1 / output_margin` with `T_o = P22 K (I - P22 K)^-1` the output
//!      complementary sensitivity of the loop `u = K y` (small-gain theorem; Zhou, Doyle and
//!      Glover, *Robust and Optimal Control*, 1996, sec. 9.3, Table 9.1). The default 0.03 is
//!      set by measurement: on the seed plant the stability rate over buildings with story
//!      stiffness +-10 % and floor mass +-5 % follows `||T_o||_inf` (mass errors act on the
//!      acceleration sensors' direct feed of the forces); with `||T_o||_inf <= 33` the four
//!      seed designs keep 98 % to 100 % of 200 such buildings stable, while the pole limit
//!      alone stops the plain design at 1.007 gamma_opt with 94.5 %
//!      (`crates/synthesis/tests/conditioning.rs`);
//!   3. is itself stable, where that is possible under the cap (criteria 1 and 2 come first);
//! - where no level under the cap meets criterion 1, the controller's modes faster than the
//!   limit are residualised (plumb-lti `residualise_fast`: the slow part of the modal split
//!   plus the DC gain of the fast part, which keeps the controller's DC gain exactly), and the
//!   reduced controller is accepted only when the closed loop with it is stable and its
//!   H-infinity norm's certified upper bound is at most `gamma (1 + norm_slack)`; the smallest level whose reduced
//!   controller meets the criteria is taken;
//! - where nothing under the cap meets the criteria, the controller that fails fewest of them
//!   is returned (the lower level on a tie) and [`ConditioningReport::reason`] says why.
//!
//! During the search a level's criteria are checked cheapest first and only as far as
//! needed: the controller's poles, then its stability (where the pass asks for it), then
//! `T_o` below `1 / output_margin` by the single-level Hamiltonian test of
//! [`crate::levelset`]. The closed loop of an examined level is only checked for stability
//! (the Riccati conditions bound its norm by the level); the returned controller's
//! closed-loop norm is computed in full as a certified interval, independently of the Riccati
//! conditions, and a controller whose certified bound is above `gamma (1 + norm_slack)` is
//! dropped and the search resumed. The output margin reported is the returned controller's, to
//! 1e-3 relative and from below (`1 / ` the norm's certified upper bound). The margin test and
//! the reported margin use the same structure-preserving level test as the norm (a level whose
//! test is unresolved does not meet the margin).
//!
//! Each criterion can be switched off ([`ConditioningOptions`]); [`Conditioning::Off`] gives
//! the central controller at `backoff * gamma_opt`. A fixed level (`HinfOptions::gamma`) is
//! never changed.

use faer::{c64, Mat, Par};
use plumb_lti::StateSpace;

use crate::levelset::{below_level, LevelTest};
use crate::verified::{certify_at, full_norm, no_norm, Accepted, LevelDiagnostics};
use crate::SynthesisError;

/// Relative slack on the pole limit: a pole computed at the limit after residualisation at the
/// limit still counts as below it.
const POLE_SLACK: f64 = 1e-9;

/// Relative tolerance of the reported output margin `1 / ||T_o||_inf` (the criterion itself
/// is decided by the single-level test, exactly).
const MARGIN_REPORT_TOL: f64 = 1e-3;

/// Criteria of the conditioning step (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ConditioningOptions {
    /// Highest level tried, as a multiple of gamma_opt (default 1.25).
    pub level_cap: f64,
    /// Pole limit as a multiple of the largest modulus of the plant's poles (default 100);
    /// `HinfOptions::max_controller_pole` overrides it.
    pub pole_factor: f64,
    /// Required output multiplicative stability margin `1 / ||T_o||_inf` (default 0.03;
    /// `None`: not required).
    pub output_margin: Option<f64>,
    /// Prefer a stable controller where one exists under the cap (default true).
    pub stable_controller: bool,
    /// Residualise the modes above the pole limit when no level under the cap meets it
    /// (default true).
    pub remove_fast_modes: bool,
    /// Relative resolution of the level bisection (default 0.01).
    pub level_tol: f64,
}

impl Default for ConditioningOptions {
    fn default() -> Self {
        Self {
            level_cap: 1.25,
            pole_factor: 100.0,
            output_margin: Some(0.03),
            stable_controller: true,
            remove_fast_modes: true,
            level_tol: 0.01,
        }
    }
}

/// Whether and how [`crate::hinfsyn`] picks a well-conditioned level.
#[derive(Debug, Clone, PartialEq)]
pub enum Conditioning {
    /// The central controller at `backoff * gamma_opt`.
    Off,
    /// The smallest level meeting the criteria (the default, with default criteria).
    On(ConditioningOptions),
}

impl Default for Conditioning {
    fn default() -> Self {
        Self::On(ConditioningOptions::default())
    }
}

impl ConditioningOptions {
    pub(crate) fn validate(&self) -> Result<(), SynthesisError> {
        let bad = |what, value, why| Err(SynthesisError::InvalidOption { what, value, why });
        if !(self.level_cap.is_finite() && self.level_cap >= 1.0) {
            return bad("conditioning.level_cap", self.level_cap, "must be >= 1");
        }
        if !(self.pole_factor.is_finite() && self.pole_factor > 0.0) {
            return bad("conditioning.pole_factor", self.pole_factor, "must be > 0");
        }
        if let Some(m) = self.output_margin {
            if !(m.is_finite() && m > 0.0) {
                return bad("conditioning.output_margin", m, "must be > 0");
            }
        }
        if !(self.level_tol.is_finite() && self.level_tol > 0.0) {
            return bad("conditioning.level_tol", self.level_tol, "must be > 0");
        }
        Ok(())
    }
}

/// One level examined by the conditioning step.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelCheck {
    /// The level.
    pub level: f64,
    /// The central controller at that level; `None` when the level was rejected (then `note`
    /// says why).
    pub central: Option<ControllerCheck>,
    /// The same controller with its fast modes residualised, when that was tried and
    /// accepted.
    pub reduced: Option<ControllerCheck>,
    /// Why the level or its reduction was rejected.
    pub note: Option<String>,
}

/// The numbers of one controller examined by the conditioning step.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerCheck {
    /// Largest pole modulus (rad/s); 0 for a static controller.
    pub fastest_pole: f64,
    /// All poles in the open left half-plane.
    pub stable: bool,
    /// Whether `||T_o||_inf < 1 / output_margin` (single-level Hamiltonian test); `None` when
    /// no margin is required or the test was not needed (the controller failed the pole
    /// limit or, where asked for, stability first).
    pub margin_met: Option<bool>,
    /// Number of states.
    pub order: usize,
}

/// What the conditioning step did, in [`crate::HinfSolution::conditioning`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConditioningReport {
    /// False for [`Conditioning::Off`] and for a fixed level.
    pub enabled: bool,
    /// The pole limit applied (rad/s; infinite when none).
    pub pole_limit: f64,
    /// The output margin required, if any.
    pub output_margin_required: Option<f64>,
    /// The output margin of the returned controller, when computed.
    pub output_margin: Option<f64>,
    /// The level was raised above `backoff * gamma_opt`.
    pub level_raised: bool,
    /// Number of controller modes removed by residualisation (0: none).
    pub removed_modes: usize,
    /// The poles removed.
    pub removed_poles: Vec<c64>,
    /// Why the returned controller does not meet every criterion (`None`: it does).
    pub reason: Option<String>,
    /// The levels examined, in order.
    pub levels: Vec<LevelCheck>,
}

/// The fastest pole and stability of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerPoles {
    /// Largest pole modulus (rad/s); 0 for a static controller.
    pub fastest_pole: f64,
    /// Largest real part of the poles (`-inf` for a static controller).
    pub max_real_part: f64,
    /// Stable by plumb's stability rule (`plumb_lti::stable_abscissa`; a static controller is
    /// stable).
    pub stable: bool,
}

/// The fastest pole (largest modulus) of a controller and whether it is stable: what
/// summary.json reports for every controller (H-infinity, H2/LQG, reduced, ...).
pub fn controller_poles(k: &StateSpace) -> Result<ControllerPoles, SynthesisError> {
    let poles = k.poles()?;
    let fastest_pole = poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let max_real_part = poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    Ok(ControllerPoles {
        fastest_pole,
        max_real_part,
        stable: plumb_lti::stable_abscissa(max_real_part, k.a.as_ref()),
    })
}

/// The default pole limit: `factor` times the largest modulus of the plant's poles
/// (infinite when they are all at the origin).
pub(crate) fn pole_limit(plant_poles: &[c64], factor: f64, absolute: Option<f64>) -> f64 {
    if let Some(l) = absolute {
        return l;
    }
    let w = plant_poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if w > 0.0 {
        factor * w
    } else {
        f64::INFINITY
    }
}

/// A controller with its numbers.
#[derive(Debug, Clone)]
struct Variant {
    /// `achieved` is NaN until the full verification ([`Conditioner::finish`]).
    acc: Accepted,
    check: ControllerCheck,
    removed_poles: Vec<c64>,
    /// `T_o` and its poles, once the margin test has built them.
    t_o: Option<(StateSpace, Vec<c64>)>,
}

/// One examined level.
#[derive(Debug, Clone)]
struct Candidate {
    level: f64,
    central: Option<Variant>,
    reduced: Option<Variant>,
    /// The reduction was tried (accepted or not).
    reduction_tried: bool,
    note: Option<String>,
    /// The diagnostics of a rejected level.
    rejected: Option<LevelDiagnostics>,
}

impl Candidate {
    /// The controller a pass looks at: the reduced one when reduction is allowed and was
    /// accepted, else the central one.
    fn variant(&self, reduce: bool) -> Option<&Variant> {
        if reduce {
            self.reduced.as_ref().or(self.central.as_ref())
        } else {
            self.central.as_ref()
        }
    }

    fn to_check(&self) -> LevelCheck {
        LevelCheck {
            level: self.level,
            central: self.central.as_ref().map(|v| v.check.clone()),
            reduced: self.reduced.as_ref().map(|v| v.check.clone()),
            note: self.note.clone(),
        }
    }
}

/// The conditioning step of one synthesis.
pub(crate) struct Conditioner<'a, F> {
    pub plant: &'a StateSpace,
    pub nmeas: usize,
    pub ncon: usize,
    /// P22 = (A, B2, C2, D22): controls to measurements.
    pub p22: StateSpace,
    pub opts: &'a ConditioningOptions,
    pub backoff: f64,
    pub norm_slack: f64,
    pub limit: f64,
    /// Parallelism of the single-level tests (`HinfOptions::parallelism`).
    pub par: Par,
    /// The central controller at a level: `level(gamma, full)` as `try_level` (with `full`,
    /// the closed-loop norm is computed; without, only the closed loop's stability is
    /// checked and the norm is left to [`Conditioner::finish`]).
    pub level: F,
}

/// Which controllers a pass of the search accepts.
#[derive(Debug, Clone, Copy)]
struct Pass {
    reduce: bool,
    stable: bool,
}

/// Rounds of selection and full verification before the fallback (a level accepted by the
/// single-level test and refused by the full norm is dropped and the search resumed).
const MAX_ROUNDS: usize = 4;

impl<F> Conditioner<'_, F>
where
    F: Fn(f64, bool) -> (LevelDiagnostics, Option<Accepted>),
{
    /// The output complementary sensitivity `T_o = P22 K (I - P22 K)^-1` of the loop with `k`.
    fn t_o(&self, k: &StateSpace) -> Result<StateSpace, String> {
        let ny = self.p22.noutputs();
        let lo = k.series(&self.p22).map_err(|e| e.to_string())?;
        let eye = StateSpace::gain(Mat::identity(ny, ny)).map_err(|e| e.to_string())?;
        lo.feedback(&eye, 1.0).map_err(|e| e.to_string())
    }

    /// `T_o` of a variant's controller with its poles, built once (the margin test and the
    /// reported margin of the returned controller share them).
    fn t_o_of<'v>(&self, v: &'v mut Variant) -> Result<&'v (StateSpace, Vec<c64>), String> {
        if v.t_o.is_none() {
            let t = self.t_o(&v.acc.controller)?;
            let poles = t.poles().map_err(|e| e.to_string())?;
            v.t_o = Some((t, poles));
        }
        Ok(v.t_o.as_ref().expect("just built"))
    }

    /// `||T_o||_inf < 1 / output_margin`, by the single-level test (`None`: not required;
    /// a failed computation counts as not met).
    fn margin_met(&self, v: &mut Variant) -> Option<bool> {
        let m = self.opts.output_margin?;
        let par = self.par;
        let met = self
            .t_o_of(v)
            .and_then(|(t, poles)| below_level(t, poles, 1.0 / m, par))
            .is_ok_and(|v| matches!(v, LevelTest::Below));
        Some(met)
    }

    fn variant(&self, acc: Accepted, removed_poles: Vec<c64>) -> Result<Variant, String> {
        let poles = controller_poles(&acc.controller).map_err(|e| e.to_string())?;
        let check = ControllerCheck {
            fastest_pole: poles.fastest_pole,
            stable: poles.stable,
            margin_met: None,
            order: acc.controller.nstates(),
        };
        Ok(Variant {
            acc,
            check,
            removed_poles,
            t_o: None,
        })
    }

    /// The central controller at `gamma` with its fast modes residualised: kept when the
    /// closed loop is stable (its norm against `gamma (1 + norm_slack)` is checked in full
    /// by [`Conditioner::finish`] if it is chosen).
    fn reduce(&self, central: &Variant) -> Result<Variant, String> {
        let r = central
            .acc
            .controller
            .residualise_fast(self.limit)
            .map_err(|e| format!("residualisation of the fast modes: {e}"))?;
        let cl = self
            .plant
            .lft_lower(&r.system, self.nmeas, self.ncon)
            .map_err(|e| format!("closed loop with the reduced controller: {e}"))?;
        let poles = cl.poles().map_err(|e| e.to_string())?;
        let abscissa = poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        if !plumb_lti::stable_abscissa(abscissa, cl.a.as_ref()) {
            return Err(format!(
                "removing {} fast mode(s) destabilises the closed loop (largest real part {abscissa:.3e})",
                r.removed
            ));
        }
        let acc = Accepted {
            controller: r.system,
            closed_loop: cl,
            achieved: no_norm(),
            certified_below: None,
            poles,
            x: central.acc.x.clone(),
            y: central.acc.y.clone(),
        };
        self.variant(acc, r.removed_poles)
    }

    fn examine(&self, gamma: f64, given: Option<Accepted>, full: bool) -> Candidate {
        let mut cand = Candidate {
            level: gamma,
            central: None,
            reduced: None,
            reduction_tried: false,
            note: None,
            rejected: None,
        };
        let acc = match given {
            Some(acc) => acc,
            None => match (self.level)(gamma, full) {
                (d, Some(acc)) if d.feasible() => acc,
                (d, _) => {
                    cand.note = Some(format!("level rejected: {}", d.failure_text()));
                    cand.rejected = Some(d);
                    return cand;
                }
            },
        };
        match self.variant(acc, Vec::new()) {
            Ok(v) => cand.central = Some(v),
            Err(e) => cand.note = Some(e),
        }
        cand
    }

    /// Residualises the fast modes of a candidate's central controller, once.
    fn ensure_reduced(&self, cand: &mut Candidate) {
        if cand.reduction_tried {
            return;
        }
        cand.reduction_tried = true;
        let Some(central) = cand.central.as_ref() else {
            return;
        };
        if self.pole_ok(&central.check) {
            return;
        }
        match self.reduce(central) {
            Ok(v) => cand.reduced = Some(v),
            Err(e) => cand.note = Some(e),
        }
    }

    fn pole_ok(&self, c: &ControllerCheck) -> bool {
        c.fastest_pole <= self.limit * (1.0 + POLE_SLACK)
    }

    /// The criteria a controller fails, in words (empty: none).
    fn failures(&self, c: &ControllerCheck, stable: bool) -> Vec<String> {
        let mut out = Vec::new();
        if !self.pole_ok(c) {
            out.push(format!(
                "fastest pole {:.3e} rad/s above the limit {:.3e} rad/s",
                c.fastest_pole, self.limit
            ));
        }
        if c.margin_met == Some(false) {
            out.push(format!(
                "output margin below {} (||T_o||_inf >= {:.3e})",
                self.opts.output_margin.unwrap_or(0.0),
                1.0 / self.opts.output_margin.unwrap_or(1.0)
            ));
        }
        if stable && !c.stable {
            out.push("controller unstable".into());
        }
        out
    }

    /// Runs the output-margin test of a candidate's controller for a pass, once.
    fn ensure_margin(&self, cand: &mut Candidate, reduce: bool) {
        if self.opts.output_margin.is_none() {
            return;
        }
        let slot = if reduce && cand.reduced.is_some() {
            cand.reduced.as_mut()
        } else {
            cand.central.as_mut()
        };
        if let Some(v) = slot.filter(|v| v.check.margin_met.is_none()) {
            v.check.margin_met = self.margin_met(v);
        }
    }

    /// Whether candidate `i` meets a pass's criteria (residualising its fast modes first when
    /// the pass allows it), cheapest criterion first: the output-margin test runs only for a
    /// controller that meets the pole limit and, where asked for, is stable.
    fn meets(&self, seen: &mut [Candidate], i: usize, pass: Pass) -> bool {
        if pass.reduce {
            self.ensure_reduced(&mut seen[i]);
        }
        let Some(v) = seen[i].variant(pass.reduce) else {
            return false;
        };
        if !self.pole_ok(&v.check) || (pass.stable && !v.check.stable) {
            return false;
        }
        self.ensure_margin(&mut seen[i], pass.reduce);
        seen[i]
            .variant(pass.reduce)
            .is_some_and(|v| self.failures(&v.check, pass.stable).is_empty())
    }

    fn passes(&self) -> Vec<Pass> {
        let mut out = Vec::new();
        for reduce in [false, true] {
            if reduce && !self.opts.remove_fast_modes {
                continue;
            }
            for stable in [true, false] {
                if stable && !self.opts.stable_controller {
                    continue;
                }
                out.push(Pass { reduce, stable });
            }
        }
        out
    }

    fn find_or_examine(&self, seen: &mut Vec<Candidate>, level: f64) -> usize {
        if let Some(i) = seen.iter().position(|c| c.level == level) {
            return i;
        }
        seen.push(self.examine(level, None, false));
        seen.len() - 1
    }

    /// The first pass (in order of preference) that some level under the cap meets, with the
    /// smallest such level: bisection in log scale between the lowest level and the cap,
    /// starting at their geometric midpoint; the cap is examined only when the midpoint fails
    /// (a pass that the cap fails is given up). The levels examined are the same as with the
    /// cap examined first, less the cap where the midpoint meets.
    fn select(
        &self,
        seen: &mut Vec<Candidate>,
        lo_level: f64,
        cap_level: f64,
    ) -> Option<(usize, Pass)> {
        for pass in self.passes() {
            if self.meets(seen, 0, pass) {
                return Some((0, pass));
            }
            if cap_level <= lo_level {
                continue;
            }
            // `hi`: the lowest level known to meet the pass (None: only the cap may)
            let (mut lo, mut top, mut hi) = (lo_level, cap_level, None);
            let mut cap_checked = false;
            while top / lo > 1.0 + self.opts.level_tol {
                let mid = (lo * top).sqrt();
                if !(mid > lo && mid < top) {
                    break;
                }
                let m = self.find_or_examine(seen, mid);
                if self.meets(seen, m, pass) {
                    hi = Some(m);
                    top = mid;
                    continue;
                }
                lo = mid;
                if hi.is_none() && !cap_checked {
                    cap_checked = true;
                    let cap = self.find_or_examine(seen, cap_level);
                    if !self.meets(seen, cap, pass) {
                        break;
                    }
                    hi = Some(cap);
                }
            }
            if hi.is_none() && !cap_checked {
                let cap = self.find_or_examine(seen, cap_level);
                if self.meets(seen, cap, pass) {
                    hi = Some(cap);
                }
            }
            if let Some(hi) = hi {
                return Some((hi, pass));
            }
        }
        None
    }

    /// The full verification of a chosen controller: the certified upper bound of its
    /// closed-loop norm (plumb-lti's interval, or a level test at the level itself) at most
    /// `gamma (1 + norm_slack)`. On failure the variant is dropped from the candidate.
    fn finish(&self, cand: &mut Candidate, reduce: bool) -> Option<Variant> {
        let use_reduced = reduce && cand.reduced.is_some();
        let mut v = cand.variant(reduce)?.clone();
        if v.acc.achieved.norm.is_nan() {
            let level = cand.level * (1.0 + self.norm_slack);
            let verdict = full_norm(&v.acc.closed_loop, &v.acc.poles).and_then(|hn| {
                let hn = certify_at(&v.acc.closed_loop, &v.acc.poles, hn, level);
                if hn.upper_bound <= level {
                    Ok(hn)
                } else {
                    Err(format!(
                        "certified closed-loop norm bound {:.12e} exceeds the level {:.12e}",
                        hn.upper_bound, cand.level
                    ))
                }
            });
            match verdict {
                Ok(hn) => v.acc.achieved = hn,
                Err(e) => {
                    cand.note = Some(e);
                    if use_reduced {
                        cand.reduced = None;
                    } else {
                        cand.central = None;
                    }
                    return None;
                }
            }
        }
        Some(v)
    }

    /// The conditioning step: returns the level, the controller and the report. `at_opt` is
    /// the iteration's fully verified controller at `gamma_opt`. Errors only when the lowest
    /// level (`backoff * gamma_opt`) is rejected, as without conditioning.
    pub fn run(
        &self,
        gamma_opt: f64,
        at_opt: Accepted,
    ) -> Result<(f64, Accepted, ConditioningReport), SynthesisError> {
        let lo_level = self.backoff * gamma_opt;
        let cap_level = self.opts.level_cap.max(self.backoff) * gamma_opt;
        let given = (self.backoff == 1.0).then_some(at_opt);
        let lo = self.examine(lo_level, given, true);
        if lo.central.is_none() {
            return Err(match lo.rejected {
                Some(d) => SynthesisError::Infeasible {
                    gamma: lo_level,
                    diagnostics: Box::new(d),
                },
                None => SynthesisError::Numerical {
                    what: "poles of the controller",
                },
            });
        }
        let mut seen = vec![lo];
        let mut chosen = None;
        for _ in 0..MAX_ROUNDS {
            let Some((i, pass)) = self.select(&mut seen, lo_level, cap_level) else {
                break;
            };
            if let Some(v) = self.finish(&mut seen[i], pass.reduce) {
                chosen = Some((i, v, None));
                break;
            }
        }
        let (index, mut variant, mut reason) = match chosen {
            Some(c) => c,
            None => self.fallback(&mut seen),
        };
        if reason.is_none() && self.opts.stable_controller && !variant.check.stable {
            reason = Some(format!(
                "no level up to {} gamma_opt gives a stable controller that meets the other criteria",
                self.opts.level_cap.max(self.backoff)
            ));
        }
        let output_margin = self.opts.output_margin.map(|_| {
            self.t_o_of(&mut variant)
                .and_then(|(t, poles)| {
                    t.hinf_norm_with_poles(poles, MARGIN_REPORT_TOL)
                        .map_err(|e| e.to_string())
                })
                // the norm's upper bound: the margin reported is never above the true one
                .map_or(0.0, |h| {
                    if h.upper_bound > 0.0 {
                        1.0 / h.upper_bound
                    } else {
                        f64::INFINITY
                    }
                })
        });
        let report = ConditioningReport {
            enabled: true,
            pole_limit: self.limit,
            output_margin_required: self.opts.output_margin,
            output_margin,
            level_raised: seen[index].level > lo_level,
            removed_modes: variant.removed_poles.len(),
            removed_poles: variant.removed_poles.clone(),
            reason,
            levels: seen.iter().map(Candidate::to_check).collect(),
        };
        Ok((seen[index].level, variant.acc, report))
    }

    /// No level meets the criteria: the fully verified controller failing fewest of them
    /// (lowest level on a tie; the lowest level's central controller is always verified) and
    /// the reason, in words.
    fn fallback(&self, seen: &mut [Candidate]) -> (usize, Variant, Option<String>) {
        // every controller examined, (index, reduced), in the order examined
        let mut order: Vec<(usize, bool)> = Vec::new();
        for (i, cand) in seen.iter().enumerate() {
            for reduce in [false, true] {
                if reduce && cand.reduced.is_none() {
                    continue;
                }
                if cand.variant(reduce).is_some() {
                    order.push((i, reduce));
                }
            }
        }
        // an output margin not yet tested counts as met, so a count is a lower bound: the
        // first entry by (failures, level) is tested where it is untested, until the first
        // is exact (the same choice as with every margin tested, fewer tests)
        let chosen = loop {
            let key = |&(i, reduce): &(usize, bool)| {
                let fails = seen[i].variant(reduce).map_or(usize::MAX, |v| {
                    self.failures(&v.check, self.opts.stable_controller).len()
                });
                (fails, seen[i].level)
            };
            let Some(k) = (0..order.len()).min_by(|&a, &b| {
                let (ka, kb) = (key(&order[a]), key(&order[b]));
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            }) else {
                break None;
            };
            let (i, reduce) = order[k];
            let untested = self.opts.output_margin.is_some()
                && seen[i]
                    .variant(reduce)
                    .is_some_and(|v| v.check.margin_met.is_none());
            if untested {
                self.ensure_margin(&mut seen[i], reduce);
                continue;
            }
            match self.finish(&mut seen[i], reduce) {
                Some(v) => break Some((i, v)),
                None => {
                    order.remove(k);
                }
            }
        };
        let (i, v) = chosen.unwrap_or_else(|| {
            let v = seen[0]
                .central
                .clone()
                .expect("the lowest level is verified");
            (0, v)
        });
        let cap = self.opts.level_cap.max(self.backoff);
        let mut why = format!(
            "no level up to {cap} gamma_opt meets every criterion; returned the controller at {:.6e}",
            seen[i].level
        );
        if !v.removed_poles.is_empty() {
            why.push_str(&format!(
                " with {} fast mode(s) removed",
                v.removed_poles.len()
            ));
        }
        let fails = self.failures(&v.check, self.opts.stable_controller);
        why.push_str(&format!(": {}", fails.join("; ")));
        if let Some(note) = seen.iter().rev().find_map(|c| c.note.as_ref()) {
            why.push_str(&format!(" (also: {note})"));
        }
        (i, v, Some(why))
    }
}

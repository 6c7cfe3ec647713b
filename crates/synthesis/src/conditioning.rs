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
//!   bisection in log scale to `level_tol` relative) whose central controller
//!   1. has its fastest pole, `max |pole(K)|`, at most the pole limit: by default
//!      `pole_factor` (100) times the largest modulus of the open-loop plant's poles, which for
//!      a building's generalised plant is its highest natural frequency
//!      (`HinfOptions::max_controller_pole` sets it in rad/s instead; a plant whose poles are
//!      all at the origin has no default limit);
//!   2. keeps the closed loop stable under every multiplicative perturbation `(I + Delta)`
//!      of the measured outputs with `||Delta||_inf < output_margin`, i.e.
//!      `||T_o||_inf <= 1 / output_margin` with `T_o = P22 K (I - P22 K)^-1` the output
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
//!   H-infinity norm, computed independently (Bruinsma-Steinbuch), is at most
//!   `gamma (1 + norm_slack)`; the smallest level whose reduced controller meets the criteria
//!   is taken;
//! - where nothing under the cap meets the criteria, the controller that fails fewest of them
//!   is returned (the lower level on a tie) and [`ConditioningReport::reason`] says why.
//!
//! Each criterion can be switched off ([`ConditioningOptions`]); [`Conditioning::Off`] gives
//! the central controller at `backoff * gamma_opt`. A fixed level (`HinfOptions::gamma`) is
//! never changed.

use faer::{c64, Mat};
use plumb_lti::StateSpace;

use crate::hinf::{full_norm, Accepted, LevelDiagnostics};
use crate::SynthesisError;

/// Relative slack on the pole limit: a pole computed at the limit after residualisation at the
/// limit still counts as below it.
const POLE_SLACK: f64 = 1e-9;

/// Criteria of the conditioning step (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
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
    /// The same controller with its fast modes residualised, when that was tried.
    pub reduced: Option<ControllerCheck>,
    /// Why the level or its reduction was rejected.
    pub note: Option<String>,
}

/// The numbers of one controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerCheck {
    /// Largest pole modulus (rad/s); 0 for a static controller.
    pub fastest_pole: f64,
    /// All poles in the open left half-plane.
    pub stable: bool,
    /// `1 / ||T_o||_inf`, when required (`None`: not computed).
    pub output_margin: Option<f64>,
    /// Verified closed-loop H-infinity norm.
    pub achieved_norm: f64,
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
    /// All poles in the open left half-plane (a static controller is stable).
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
        stable: max_real_part < 0.0,
    })
}

/// The default pole limit: `factor` times the largest modulus of the plant's poles
/// (infinite when they are all at the origin).
pub(crate) fn pole_limit(
    plant: &StateSpace,
    factor: f64,
    absolute: Option<f64>,
) -> Result<f64, SynthesisError> {
    if let Some(l) = absolute {
        return Ok(l);
    }
    let w = plant.poles()?.iter().map(|z| z.norm()).fold(0.0, f64::max);
    Ok(if w > 0.0 { factor * w } else { f64::INFINITY })
}

/// A controller with its numbers.
#[derive(Debug, Clone)]
struct Variant {
    acc: Accepted,
    check: ControllerCheck,
    removed_poles: Vec<c64>,
}

/// One examined level.
#[derive(Debug, Clone)]
struct Candidate {
    level: f64,
    central: Option<Variant>,
    reduced: Option<Variant>,
    note: Option<String>,
    /// The diagnostics of a rejected level.
    rejected: Option<LevelDiagnostics>,
}

impl Candidate {
    /// The controller a phase looks at: the reduced one when reduction is allowed and was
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
    /// The central controller at a level, fully verified.
    pub level: F,
}

/// Which controllers a pass of the search accepts.
#[derive(Debug, Clone, Copy)]
struct Pass {
    reduce: bool,
    stable: bool,
}

impl<F> Conditioner<'_, F>
where
    F: Fn(f64) -> (LevelDiagnostics, Option<Accepted>),
{
    /// `1 / ||T_o||_inf` of the loop with `k`, `Some(0)` when it cannot be computed.
    fn output_margin(&self, k: &StateSpace) -> Option<f64> {
        self.opts.output_margin?;
        let ny = self.p22.noutputs();
        let margin = (|| {
            let lo = k.series(&self.p22).ok()?;
            let eye = StateSpace::gain(Mat::identity(ny, ny)).ok()?;
            let to = lo.feedback(&eye, 1.0).ok()?;
            let peak = to.hinf_norm().ok()?.norm;
            Some(if peak > 0.0 {
                1.0 / peak
            } else {
                f64::INFINITY
            })
        })();
        Some(margin.unwrap_or(0.0))
    }

    fn variant(&self, acc: Accepted, removed_poles: Vec<c64>) -> Result<Variant, String> {
        let poles = controller_poles(&acc.controller).map_err(|e| e.to_string())?;
        let check = ControllerCheck {
            fastest_pole: poles.fastest_pole,
            stable: poles.stable,
            output_margin: self.output_margin(&acc.controller),
            achieved_norm: acc.achieved_norm,
            order: acc.controller.nstates(),
        };
        Ok(Variant {
            acc,
            check,
            removed_poles,
        })
    }

    /// The central controller at `gamma` with its fast modes residualised, verified.
    fn reduce(&self, central: &Variant, gamma: f64) -> Result<Variant, String> {
        let r = central
            .acc
            .controller
            .residualise_fast(self.limit)
            .map_err(|e| format!("residualisation of the fast modes: {e}"))?;
        let cl = self
            .plant
            .lft_lower(&r.system, self.nmeas, self.ncon)
            .map_err(|e| format!("closed loop with the reduced controller: {e}"))?;
        let abscissa = cl.spectral_abscissa().map_err(|e| e.to_string())?;
        if !(abscissa < 0.0) {
            return Err(format!(
                "removing {} fast mode(s) destabilises the closed loop (largest real part {abscissa:.3e})",
                r.removed
            ));
        }
        let (norm, peak) = full_norm(&cl)?;
        if !(norm <= gamma * (1.0 + self.norm_slack)) {
            return Err(format!(
                "removing {} fast mode(s) raises the closed-loop norm to {norm:.6e}, above the level",
                r.removed
            ));
        }
        let acc = Accepted {
            controller: r.system,
            closed_loop: cl,
            achieved_norm: norm,
            peak_frequency: peak,
            x: central.acc.x.clone(),
            y: central.acc.y.clone(),
        };
        self.variant(acc, r.removed_poles)
    }

    fn examine(&self, gamma: f64, given: Option<Accepted>) -> Candidate {
        let mut cand = Candidate {
            level: gamma,
            central: None,
            reduced: None,
            note: None,
            rejected: None,
        };
        let acc = match given {
            Some(acc) => acc,
            None => match (self.level)(gamma) {
                (d, Some(acc)) if d.feasible() => acc,
                (d, _) => {
                    cand.note = Some(format!("level rejected: {}", d.failure_text()));
                    cand.rejected = Some(d);
                    return cand;
                }
            },
        };
        let central = match self.variant(acc, Vec::new()) {
            Ok(v) => v,
            Err(e) => {
                cand.note = Some(e);
                return cand;
            }
        };
        cand.central = Some(central);
        cand
    }

    /// Residualises the fast modes of a candidate's central controller, once.
    fn ensure_reduced(&self, cand: &mut Candidate) {
        if cand.reduced.is_some() || cand.note.is_some() {
            return;
        }
        let Some(central) = cand.central.as_ref() else {
            return;
        };
        if self.pole_ok(&central.check) {
            return;
        }
        match self.reduce(central, cand.level) {
            Ok(v) => cand.reduced = Some(v),
            Err(e) => cand.note = Some(e),
        }
    }

    fn pole_ok(&self, c: &ControllerCheck) -> bool {
        c.fastest_pole <= self.limit * (1.0 + POLE_SLACK)
    }

    fn margin_ok(&self, c: &ControllerCheck) -> bool {
        match (self.opts.output_margin, c.output_margin) {
            (Some(req), Some(m)) => m >= req,
            (Some(_), None) => false,
            (None, _) => true,
        }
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
        if !self.margin_ok(c) {
            out.push(format!(
                "output margin {:.3e} below {:.3e}",
                c.output_margin.unwrap_or(0.0),
                self.opts.output_margin.unwrap_or(0.0)
            ));
        }
        if stable && !c.stable {
            out.push("controller unstable".into());
        }
        out
    }

    /// Whether candidate `i` meets a pass's criteria (residualising its fast modes first when
    /// the pass allows it).
    fn meets(&self, seen: &mut [Candidate], i: usize, pass: Pass) -> bool {
        if pass.reduce {
            self.ensure_reduced(&mut seen[i]);
        }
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

    /// The conditioning step: returns the level, the controller and the report. `at_opt` is
    /// the iteration's controller at `gamma_opt`. Errors only when the lowest level
    /// (`backoff * gamma_opt`) is rejected, as without conditioning.
    pub fn run(
        &self,
        gamma_opt: f64,
        at_opt: Accepted,
    ) -> Result<(f64, Accepted, ConditioningReport), SynthesisError> {
        let lo_level = self.backoff * gamma_opt;
        let cap_level = self.opts.level_cap.max(self.backoff) * gamma_opt;
        let mut seen: Vec<Candidate> = Vec::new();
        let given = (self.backoff == 1.0).then_some(at_opt);
        let lo = self.examine(lo_level, given);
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
        seen.push(lo);
        let mut found: Option<(usize, Pass)> = None;
        for pass in self.passes() {
            if self.meets(&mut seen, 0, pass) {
                found = Some((0, pass));
                break;
            }
            if cap_level <= lo_level {
                continue;
            }
            let cap = self.find_or_examine(&mut seen, cap_level);
            if !self.meets(&mut seen, cap, pass) {
                continue;
            }
            let (mut lo_g, mut hi) = (lo_level, cap);
            while seen[hi].level / lo_g > 1.0 + self.opts.level_tol {
                let mid = (lo_g * seen[hi].level).sqrt();
                if !(mid > lo_g && mid < seen[hi].level) {
                    break;
                }
                let m = self.find_or_examine(&mut seen, mid);
                if self.meets(&mut seen, m, pass) {
                    hi = m;
                } else {
                    lo_g = mid;
                }
            }
            found = Some((hi, pass));
            break;
        }
        let levels: Vec<LevelCheck> = seen.iter().map(Candidate::to_check).collect();
        let (index, reduce, mut reason) = match found {
            Some((i, pass)) => (i, pass.reduce, None),
            None => self.fallback(&seen),
        };
        let cand = &seen[index];
        let variant = cand
            .variant(reduce)
            .expect("a chosen candidate has a controller")
            .clone();
        if reason.is_none() && self.opts.stable_controller && !variant.check.stable {
            reason = Some(format!(
                "no level up to {} gamma_opt gives a stable controller that meets the other criteria",
                self.opts.level_cap.max(self.backoff)
            ));
        }
        let report = ConditioningReport {
            enabled: true,
            pole_limit: self.limit,
            output_margin_required: self.opts.output_margin,
            output_margin: variant.check.output_margin,
            level_raised: cand.level > lo_level,
            removed_modes: variant.removed_poles.len(),
            removed_poles: variant.removed_poles.clone(),
            reason,
            levels,
        };
        Ok((cand.level, variant.acc, report))
    }

    fn find_or_examine(&self, seen: &mut Vec<Candidate>, level: f64) -> usize {
        if let Some(i) = seen.iter().position(|c| c.level == level) {
            return i;
        }
        seen.push(self.examine(level, None));
        seen.len() - 1
    }

    /// No level meets the criteria: the controller failing fewest of them (lowest level on a
    /// tie) and the reason, in words.
    fn fallback(&self, seen: &[Candidate]) -> (usize, bool, Option<String>) {
        let mut best: Option<(usize, bool, usize)> = None;
        for (i, cand) in seen.iter().enumerate() {
            for reduce in [false, true] {
                if reduce && cand.reduced.is_none() {
                    continue;
                }
                let Some(v) = cand.variant(reduce) else {
                    continue;
                };
                let fails = self.failures(&v.check, self.opts.stable_controller).len();
                let better = match best {
                    None => true,
                    Some((bi, _, bf)) => fails < bf || (fails == bf && cand.level < seen[bi].level),
                };
                if better {
                    best = Some((i, reduce, fails));
                }
            }
        }
        let (i, reduce, _) = best.expect("the lowest level has a controller");
        let v = seen[i].variant(reduce).expect("checked above");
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
        (i, reduce, Some(why))
    }
}

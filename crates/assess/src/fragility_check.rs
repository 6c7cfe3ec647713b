//! The controller fragility check: how a controller designed on the nominal building fares on
//! buildings whose story stiffnesses and floor masses differ from the model's.
//!
//! The perturbations live in a box: stiffness factors `1 + s k e_i` and mass factors
//! `1 + s m e_(n+i)` for a direction `e` in the unit box `[-1, 1]^(2n)`, half-widths `k` and
//! `m`, and a box scale `s` (1 = the full box). [`check_all`] computes, per controller:
//!
//! - the stability rate: the fraction of `buildings` seeded buildings (drawn by a
//!   [`ParameterSampler`], indices `0..buildings`) whose closed loop is stable, and the
//!   percentiles of the largest peak story drift over the stable ones;
//! - the smallest destabilising perturbation found: candidates are every vertex of the box
//!   (or `max_vertices` seeded ones when there are more; the signs of the sampler's draws at
//!   indices `buildings + random_points + v`), `random_points` seeded points (indices
//!   `buildings + r`) and the directions of the unstable sampled buildings. The candidates
//!   unstable at the full box are kept, then `s` is bisected `bisection_steps` times: at each
//!   midpoint the candidates still unstable there are kept when there are any (the upper end
//!   moves down), else the lower end moves up. The perturbation reported is the first kept
//!   candidate at the final upper end: unstable there, and no candidate was found unstable at
//!   the final lower end.
//!
//! What "a building", "stable" and "peak drift" mean is the caller's: closures build a model
//! from the factors, and close a controller's loop on it. The search is deterministic: the
//! results do not depend on [`Parallelism`].
//!
//! A one-story "controller" whose loop is unstable once the stiffness drops by more than 5 %:
//!
//! ```
//! use plumb_assess::fragility_check::{check, FragilityCheck, Outcome};
//! use plumb_excitation::uncertainty::{
//!     Distribution, ParameterSampler, ParameterSpec, Perturbation, Scope,
//! };
//!
//! let spec = ParameterSpec {
//!     stiffness: Perturbation::new(Distribution::uniform(0.10), Scope::PerStory),
//!     ..Default::default()
//! };
//! let sampler = ParameterSampler::new(spec, 7).unwrap();
//! let c = FragilityCheck::new(1, 0.10, 0.0, &sampler, 200);
//! let stable = |k: &[f64], _m: &[f64]| Ok::<_, ()>(k[0] > 0.95);
//! let outcome = |k: &[f64], m: &[f64]| {
//!     Ok(if stable(k, m)? { Outcome::Stable(0.01 / k[0]) } else { Outcome::Unstable })
//! };
//! let r = check(&c, outcome, stable).unwrap();
//! assert!((r.stability_rate - 0.75).abs() < 0.1); // P(k > 0.95) for k ~ U(0.9, 1.1)
//! let d = r.destabilising.unwrap();
//! assert!((d.max_relative_change - 0.05).abs() < 1e-5); // 20 bisection steps
//! ```

use plumb_dense::Parallelism;
use plumb_excitation::uncertainty::{ParameterSample, ParameterSampler};
use rayon::prelude::*;

use crate::stats::{percentiles, Percentiles};

/// The check's settings. Build with [`FragilityCheck::new`] and adjust the fields.
#[derive(Debug, Clone, Copy)]
pub struct FragilityCheck<'a> {
    /// Stories of the building (`n`: `n` stiffness and `n` mass factors).
    pub stories: usize,
    /// Relative half-width of the box on the story stiffnesses (0.10 = +-10 %).
    pub stiffness: f64,
    /// Relative half-width of the box on the floor masses.
    pub mass: f64,
    /// The seeded sampler of the buildings (and of the random points and seeded vertices).
    pub sampler: &'a ParameterSampler,
    /// Sampled buildings of the stability rate.
    pub buildings: usize,
    /// Random points of the box tried by the search (default 32).
    pub random_points: usize,
    /// At most this many vertices: all of them when there are fewer, else seeded ones
    /// (default 1024).
    pub max_vertices: usize,
    /// Bisection steps on the box scale (default 20: the scale to about 1e-6).
    pub bisection_steps: usize,
    /// The threads of the loops over buildings and candidates (default `Auto`: rayon's global
    /// pool; `Sequential`: the calling thread; `Rayon { threads }`: a pool of that many).
    pub parallelism: Parallelism,
}

impl<'a> FragilityCheck<'a> {
    /// The check of `buildings` sampled buildings in the box `+-stiffness`, `+-mass`, with
    /// the defaults documented on the fields.
    pub fn new(
        stories: usize,
        stiffness: f64,
        mass: f64,
        sampler: &'a ParameterSampler,
        buildings: usize,
    ) -> Self {
        FragilityCheck {
            stories,
            stiffness,
            mass,
            sampler,
            buildings,
            random_points: 32,
            max_vertices: 1024,
            bisection_steps: 20,
            parallelism: Parallelism::Auto,
        }
    }

    /// The stiffness and mass factors of unit-box direction `e` at box scale `s`.
    pub fn factors(&self, e: &[f64], s: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.stories;
        let k = (0..n).map(|i| 1.0 + s * self.stiffness * e[i]).collect();
        let m = (0..n).map(|i| 1.0 + s * self.mass * e[n + i]).collect();
        (k, m)
    }

    /// The unit-box direction of a sampled building (clamped to the box; 0 on a side of
    /// half-width 0).
    pub fn direction(&self, s: &ParameterSample) -> Vec<f64> {
        let unit = |f: f64, w: f64| {
            if w > 0.0 {
                ((f - 1.0) / w).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        let k = s.stiffness_factors.iter().map(|f| unit(*f, self.stiffness));
        k.chain(s.mass_factors.iter().map(|f| unit(*f, self.mass)))
            .collect()
    }

    /// The sampled building `i`: (stiffness factors, mass factors).
    pub fn building(&self, i: usize) -> (Vec<f64>, Vec<f64>) {
        let s = self.sampler.sample_at(self.stories, i as u64);
        (s.stiffness_factors, s.mass_factors)
    }

    /// The buildings at the box's vertices and random points (the search's candidates at the
    /// full box): (stiffness factors, mass factors). What a confirmation of a robust design
    /// checks besides the sampled buildings, so that it and this check cannot disagree.
    pub fn box_points(&self) -> Vec<(Vec<f64>, Vec<f64>)> {
        candidates(self)
            .0
            .iter()
            .map(|c| self.factors(&c.e, 1.0))
            .collect()
    }

    /// Every building the check closes its loops on before the bisection, in the order
    /// [`check_all_on`] takes their models: the sampled buildings, then [`Self::box_points`].
    pub fn points(&self) -> Vec<(Vec<f64>, Vec<f64>)> {
        (0..self.buildings)
            .map(|i| self.building(i))
            .chain(self.box_points())
            .collect()
    }
}

/// One controller on one building.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The closed loop is unstable.
    Unstable,
    /// The loop is stable but its run diverged (a sampled-data loop): counted apart.
    Diverged,
    /// Stable, with this largest peak story drift (m).
    Stable(f64),
}

/// Where a destabilising direction came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FoundAt {
    Vertex,
    RandomPoint,
    Sample,
}

impl FoundAt {
    /// `vertex`, `random_point` or `sample`.
    pub fn as_str(self) -> &'static str {
        match self {
            FoundAt::Vertex => "vertex",
            FoundAt::RandomPoint => "random_point",
            FoundAt::Sample => "sample",
        }
    }
}

/// The smallest destabilising perturbation found.
#[derive(Debug, Clone, PartialEq)]
pub struct DestabilisingPerturbation {
    /// The size as a fraction of the box (1 = the full box).
    pub box_scale: f64,
    /// The size as the largest relative change of any factor, `max |factor - 1|`.
    pub max_relative_change: f64,
    /// Per story (story 1 first): the factor on its stiffness.
    pub stiffness_factors: Vec<f64>,
    /// Per floor (floor 1 first): the factor on its mass.
    pub mass_factors: Vec<f64>,
    pub found_at: FoundAt,
}

/// One controller's results.
#[derive(Debug, Clone, PartialEq)]
pub struct FragilityResult {
    pub buildings: usize,
    /// Sampled buildings whose loop is stable and whose run did not diverge.
    pub stable: usize,
    /// `stable / buildings`.
    pub stability_rate: f64,
    /// Percentiles of the largest peak story drift over the stable buildings (m).
    pub max_peak_drift: Option<Percentiles>,
    /// Buildings whose loop is stable but whose run diverged.
    pub sampled_diverged: usize,
    pub vertices_checked: usize,
    pub random_points_checked: usize,
    /// None when no candidate is unstable at the full box.
    pub destabilising: Option<DestabilisingPerturbation>,
}

#[derive(Debug, Clone)]
struct Candidate {
    e: Vec<f64>,
    found_at: FoundAt,
}

/// Maps `f` over `0..n` with the chosen threads, in order.
fn map<T: Send, E: Send>(
    par: Parallelism,
    n: usize,
    f: impl Fn(usize) -> Result<T, E> + Sync + Send,
) -> Result<Vec<T>, E> {
    let v: Vec<Result<T, E>> = match par {
        Parallelism::Sequential => (0..n).map(f).collect(),
        Parallelism::Rayon { threads } if threads > 0 => {
            match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(pool) => pool.install(|| (0..n).into_par_iter().map(&f).collect()),
                // no pool (the system refused threads): the global one
                Err(_) => (0..n).into_par_iter().map(f).collect(),
            }
        }
        _ => (0..n).into_par_iter().map(f).collect(),
    };
    v.into_iter().collect()
}

/// The box directions tried: vertices, then random points; and their counts.
fn candidates(c: &FragilityCheck) -> (Vec<Candidate>, usize, usize) {
    let n = c.stories;
    let active: Vec<usize> = (0..2 * n)
        .filter(|&j| {
            if j < n {
                c.stiffness > 0.0
            } else {
                c.mass > 0.0
            }
        })
        .collect();
    let mut out = Vec::new();
    let m = active.len();
    let all = m < usize::BITS as usize && (1usize << m) <= c.max_vertices;
    let nvert = if all { 1usize << m } else { c.max_vertices };
    for v in 0..nvert {
        let mut e = vec![0.0; 2 * n];
        if all {
            for (b, &j) in active.iter().enumerate() {
                e[j] = if v >> b & 1 == 1 { 1.0 } else { -1.0 };
            }
        } else {
            let idx = (c.buildings + c.random_points + v) as u64;
            let dir = c.direction(&c.sampler.sample_at(n, idx));
            for &j in &active {
                e[j] = if dir[j] >= 0.0 { 1.0 } else { -1.0 };
            }
        }
        out.push(Candidate {
            e,
            found_at: FoundAt::Vertex,
        });
    }
    for r in 0..c.random_points {
        let s = c.sampler.sample_at(n, (c.buildings + r) as u64);
        out.push(Candidate {
            e: c.direction(&s),
            found_at: FoundAt::RandomPoint,
        });
    }
    (out, nvert, c.random_points)
}

/// Bisection on the box scale over the candidates unstable at the full box.
fn bisect<M, E>(
    c: &FragilityCheck,
    model: &impl Fn(&[f64], &[f64]) -> Result<M, E>,
    stable: &impl Fn(&M) -> Result<bool, E>,
    mut unstable: Vec<Candidate>,
) -> Result<Option<DestabilisingPerturbation>, E> {
    if unstable.is_empty() {
        return Ok(None);
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..c.bisection_steps {
        let mid = 0.5 * (lo + hi);
        let mut still = Vec::new();
        for cand in &unstable {
            let (k, m) = c.factors(&cand.e, mid);
            if !stable(&model(&k, &m)?)? {
                still.push(cand.clone());
            }
        }
        if still.is_empty() {
            lo = mid;
        } else {
            hi = mid;
            unstable = still;
        }
    }
    let cand = &unstable[0];
    let (k, m) = c.factors(&cand.e, hi);
    let change = k
        .iter()
        .chain(&m)
        .map(|f| (f - 1.0).abs())
        .fold(0.0, f64::max);
    Ok(Some(DestabilisingPerturbation {
        box_scale: hi,
        max_relative_change: change,
        stiffness_factors: k,
        mass_factors: m,
        found_at: cand.found_at,
    }))
}

/// The check of `controllers` controllers sharing one model per building.
///
/// - `model(k, m)`: the building with stiffness factors `k` and mass factors `m`;
/// - `outcome(j, model)`: controller `j` on it (stability and the peak drift of its run);
/// - `stable(j, model)`: whether controller `j`'s loop is stable on it (the bisection's
///   test; no run).
///
/// The first error in the order buildings, candidates, controllers is returned.
pub fn check_all<M, E>(
    c: &FragilityCheck,
    controllers: usize,
    model: impl Fn(&[f64], &[f64]) -> Result<M, E> + Sync + Send,
    outcome: impl Fn(usize, &M) -> Result<Outcome, E> + Sync + Send,
    stable: impl Fn(usize, &M) -> Result<bool, E> + Sync + Send,
) -> Result<Vec<FragilityResult>, E>
where
    E: Send,
{
    let (cands, _, _) = candidates(c);
    let point = |i: usize| {
        let (k, m) = match i.checked_sub(c.buildings) {
            None => c.building(i),
            Some(v) => c.factors(&cands[v].e, 1.0),
        };
        model(&k, &m).map(Held::Own)
    };
    check_points(c, controllers, point, &model, outcome, stable)
}

/// [`check_all`] on `models`, the models of [`FragilityCheck::points`] in order, built once by
/// the caller and shared with other work on the same buildings (a robust design's
/// confirmation checks them too); `model` builds only the bisection's buildings.
///
/// # Panics
///
/// When `models` does not hold one model per point.
pub fn check_all_on<M: Sync, E: Send>(
    c: &FragilityCheck,
    controllers: usize,
    models: &[M],
    model: impl Fn(&[f64], &[f64]) -> Result<M, E> + Sync + Send,
    outcome: impl Fn(usize, &M) -> Result<Outcome, E> + Sync + Send,
    stable: impl Fn(usize, &M) -> Result<bool, E> + Sync + Send,
) -> Result<Vec<FragilityResult>, E> {
    let (cands, _, _) = candidates(c);
    assert_eq!(
        models.len(),
        c.buildings + cands.len(),
        "one model per point of the check"
    );
    let point = |i: usize| Ok(Held::Shared(&models[i]));
    check_points(c, controllers, point, &model, outcome, stable)
}

/// A point's model: built for the check, or the caller's.
enum Held<'m, M> {
    Own(M),
    Shared(&'m M),
}

impl<M> std::ops::Deref for Held<'_, M> {
    type Target = M;
    fn deref(&self) -> &M {
        match self {
            Held::Own(m) => m,
            Held::Shared(m) => m,
        }
    }
}

/// The check with the model of point `i` (the sampled buildings, then the candidates at the
/// full box) from `point(i)`.
fn check_points<'m, M: 'm, E: Send>(
    c: &FragilityCheck,
    controllers: usize,
    point: impl Fn(usize) -> Result<Held<'m, M>, E> + Sync + Send,
    model: &(impl Fn(&[f64], &[f64]) -> Result<M, E> + Sync + Send),
    outcome: impl Fn(usize, &M) -> Result<Outcome, E> + Sync + Send,
    stable: impl Fn(usize, &M) -> Result<bool, E> + Sync + Send,
) -> Result<Vec<FragilityResult>, E> {
    let par = c.parallelism;
    // row i = sampled building i, one outcome per controller
    let rows: Vec<Vec<Outcome>> = map(par, c.buildings, |i| {
        let b = point(i)?;
        (0..controllers).map(|j| outcome(j, &b)).collect()
    })?;
    // the box directions at the full box, every controller on one model each
    let (cands, nvert, nrand) = candidates(c);
    let full: Vec<Vec<bool>> = map(par, cands.len(), |i| {
        let b = point(c.buildings + i)?;
        (0..controllers)
            .map(|j| stable(j, &b).map(|s| !s))
            .collect()
    })?;
    let found = map(par, controllers, |j| {
        let mut u: Vec<Candidate> = cands
            .iter()
            .zip(&full)
            .filter(|(_, f)| f[j])
            .map(|(cand, _)| cand.clone())
            .collect();
        for (i, r) in rows.iter().enumerate() {
            if r[j] == Outcome::Unstable {
                let e = c.direction(&c.sampler.sample_at(c.stories, i as u64));
                u.push(Candidate {
                    e,
                    found_at: FoundAt::Sample,
                });
            }
        }
        bisect(c, model, &|b: &M| stable(j, b), u)
    })?;
    Ok(found
        .into_iter()
        .enumerate()
        .map(|(j, destabilising)| {
            let drifts: Vec<f64> = rows
                .iter()
                .filter_map(|r| match r[j] {
                    Outcome::Stable(x) => Some(x),
                    _ => None,
                })
                .collect();
            let stable = drifts.len();
            FragilityResult {
                buildings: c.buildings,
                stable,
                stability_rate: stable as f64 / c.buildings as f64,
                max_peak_drift: percentiles(drifts),
                sampled_diverged: rows.iter().filter(|r| r[j] == Outcome::Diverged).count(),
                vertices_checked: nvert,
                random_points_checked: nrand,
                destabilising,
            }
        })
        .collect())
}

/// The check of one controller: `outcome(k, m)` and `stable(k, m)` on the building with
/// stiffness factors `k` and mass factors `m` (see [`check_all`]).
pub fn check<E: Send>(
    c: &FragilityCheck,
    outcome: impl Fn(&[f64], &[f64]) -> Result<Outcome, E> + Sync + Send,
    stable: impl Fn(&[f64], &[f64]) -> Result<bool, E> + Sync + Send,
) -> Result<FragilityResult, E> {
    let model = |k: &[f64], m: &[f64]| Ok((k.to_vec(), m.to_vec()));
    let mut r = check_all(
        c,
        1,
        model,
        |_, (k, m): &(Vec<f64>, Vec<f64>)| outcome(k, m),
        |_, (k, m): &(Vec<f64>, Vec<f64>)| stable(k, m),
    )?;
    Ok(r.remove(0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use plumb_excitation::uncertainty::{Distribution, ParameterSpec, Perturbation, Scope};

    fn sampler(k: f64, m: f64) -> ParameterSampler {
        let spec = ParameterSpec {
            stiffness: Perturbation::new(Distribution::uniform(k), Scope::PerStory),
            mass: Perturbation::new(Distribution::uniform(m), Scope::PerStory),
            ..Default::default()
        };
        ParameterSampler::new(spec, 11).unwrap()
    }

    /// Stable iff story 1 keeps more than 93 % of its stiffness and floor 2 carries less than
    /// 104 % of its mass: the box scale of the stiffness threshold is 0.07 / 0.10 = 0.7, of
    /// the mass's 0.04 / 0.05 = 0.8, so the smallest is 0.7 (a 7 % change); the
    /// stability rate P(k1 > 0.93) P(m2 < 1.04) = 0.85 * 0.9 for k ~ U(0.9, 1.1),
    /// m ~ U(0.95, 1.05).
    #[test]
    fn threshold_building_matches_closed_form() {
        let s = sampler(0.10, 0.05);
        let mut c = FragilityCheck::new(2, 0.10, 0.05, &s, 4000);
        c.bisection_steps = 30;
        let stable = |k: &[f64], m: &[f64]| Ok::<_, ()>(k[0] > 0.93 && m[1] < 1.04);
        let drift = |k: &[f64], _: &[f64]| 0.01 / k[0];
        let outcome = |k: &[f64], m: &[f64]| {
            Ok(if stable(k, m)? {
                Outcome::Stable(drift(k, m))
            } else {
                Outcome::Unstable
            })
        };
        let r = check(&c, outcome, stable).unwrap();
        // binomial standard deviation sqrt(p (1 - p) / 4000) = 0.0068: 4 of them
        assert!((r.stability_rate - 0.85 * 0.9).abs() < 0.028, "{r:?}");
        assert_eq!(r.vertices_checked, 16); // 2^(2 stories x 2 kinds)
        assert_eq!(r.random_points_checked, 32);
        assert_eq!(r.sampled_diverged, 0);
        let d = r.destabilising.unwrap();
        // bisection of [0, 1] in 30 steps: 1e-9; the upper end stays above the threshold
        assert!(d.box_scale >= 0.7 && d.box_scale - 0.7 < 1e-8, "{d:?}");
        assert!((d.max_relative_change - 0.07).abs() < 1e-9);
        assert!(d.stiffness_factors[0] <= 0.93);
        assert!(!stable(&d.stiffness_factors, &d.mass_factors).unwrap());
        // drifts 0.01 / k over stable k in (0.93, 1.1]: within [0.01 / 1.1, 0.01 / 0.93]
        let p = r.max_peak_drift.unwrap();
        assert!(p.p5 >= 0.01 / 1.1 && p.max <= 0.01 / 0.93);
    }

    #[test]
    fn robust_controller_has_no_destabilising_perturbation() {
        let s = sampler(0.2, 0.1);
        let c = FragilityCheck::new(3, 0.2, 0.1, &s, 100);
        let r = check(
            &c,
            |_: &[f64], _: &[f64]| Ok::<_, ()>(Outcome::Stable(1.0)),
            |_: &[f64], _: &[f64]| Ok(true),
        )
        .unwrap();
        assert_eq!((r.stable, r.stability_rate), (100, 1.0));
        assert_eq!(r.destabilising, None);
        assert_eq!(r.vertices_checked, 64);
        assert_eq!(r.max_peak_drift.unwrap().p50, 1.0);
    }

    #[test]
    fn seeded_vertices_when_there_are_too_many() {
        let s = sampler(0.1, 0.1);
        let mut c = FragilityCheck::new(6, 0.1, 0.1, &s, 10);
        c.max_vertices = 100; // < 2^12
        let r = check(
            &c,
            |_: &[f64], _: &[f64]| Ok::<_, ()>(Outcome::Diverged),
            |_: &[f64], _: &[f64]| Ok(true),
        )
        .unwrap();
        assert_eq!(r.vertices_checked, 100);
        assert_eq!((r.stable, r.sampled_diverged), (0, 10));
        assert_eq!(r.max_peak_drift, None);
    }

    #[test]
    fn results_do_not_depend_on_threads() {
        let s = sampler(0.1, 0.1);
        let stable = |k: &[f64], m: &[f64]| Ok::<_, ()>(k[1] + 0.5 * (m[0] - 1.0) > 0.95);
        let outcome = |k: &[f64], m: &[f64]| {
            Ok(if stable(k, m)? {
                Outcome::Stable(k[0] * m[1])
            } else {
                Outcome::Unstable
            })
        };
        let run = |parallelism| {
            let mut c = FragilityCheck::new(2, 0.1, 0.1, &s, 300);
            c.parallelism = parallelism;
            check(&c, outcome, stable).unwrap()
        };
        let seq = run(Parallelism::Sequential);
        assert_eq!(seq, run(Parallelism::Auto));
        assert_eq!(seq, run(Parallelism::Rayon { threads: 2 }));
        assert!(seq.destabilising.is_some());
    }

    /// The check on the caller's models of its points gives the same results as the check
    /// that builds them, and builds only the bisection's buildings itself (2 controllers, 16
    /// vertices of the 2-story box, 32 random points).
    #[test]
    fn shared_models_give_the_same_check() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let s = sampler(0.1, 0.05);
        let mut c = FragilityCheck::new(2, 0.1, 0.05, &s, 50);
        c.bisection_steps = 8;
        let built = AtomicUsize::new(0);
        let model = |k: &[f64], m: &[f64]| {
            built.fetch_add(1, Ordering::Relaxed);
            Ok::<_, ()>((k.to_vec(), m.to_vec()))
        };
        let stable = |j: usize, (k, m): &(Vec<f64>, Vec<f64>)| Ok(k[j] > 0.93 && m[1] < 1.04);
        let outcome = |j: usize, b: &(Vec<f64>, Vec<f64>)| {
            Ok(if stable(j, b)? {
                Outcome::Stable(0.01 / b.0[j])
            } else {
                Outcome::Unstable
            })
        };
        let own = check_all(&c, 2, model, outcome, stable).unwrap();
        let points = c.points();
        assert_eq!(points.len(), 50 + 16 + 32);
        let by_own = built.swap(0, Ordering::Relaxed);
        let models: Vec<_> = points.iter().map(|(k, m)| (k.clone(), m.clone())).collect();
        let shared = check_all_on(&c, 2, &models, model, outcome, stable).unwrap();
        assert_eq!(own, shared);
        // the bisection's buildings only: the points' are the caller's
        let by_shared = built.load(Ordering::Relaxed);
        assert!(
            by_shared > 0 && by_own - by_shared == points.len(),
            "{by_own} {by_shared}"
        );
        assert!(shared.iter().all(|r| r.destabilising.is_some()));
    }

    #[test]
    #[should_panic(expected = "one model per point")]
    fn shared_models_must_match_the_points() {
        let s = sampler(0.1, 0.0);
        let c = FragilityCheck::new(1, 0.1, 0.0, &s, 5);
        let models = vec![(vec![1.0], vec![1.0]); 3];
        let _ = check_all_on(
            &c,
            1,
            &models,
            |k: &[f64], m: &[f64]| Ok::<_, ()>((k.to_vec(), m.to_vec())),
            |_, _| Ok(Outcome::Stable(1.0)),
            |_, _| Ok(true),
        );
    }

    #[test]
    fn the_first_error_is_returned() {
        let s = sampler(0.1, 0.0);
        let c = FragilityCheck::new(1, 0.1, 0.0, &s, 5);
        let r = check(
            &c,
            |k: &[f64], _: &[f64]| Err::<Outcome, _>(k[0]),
            |_: &[f64], _: &[f64]| Ok(true),
        );
        assert_eq!(r, Err(c.building(0).0[0]));
    }
}

//! A pass/fail robust stability test: is the loop `M(s)` closed by the structured
//! uncertainty stable for every Delta of the box scaled by `scale`?
//!
//! [`crate::robstab`] computes the margin itself (the peak of the mu upper bound, tightened
//! wherever it could be the peak, and the smallest destabilising perturbation); a design
//! step that only has to know whether a controller is robustly stable on a given box can stop
//! much earlier. By the small-mu theorem (see [`crate::analysis`]) the loop is stable for
//! every structured Delta with `max_i sigma_max(Delta_i) <= scale` when
//! `mu(M(jw)) < 1 / scale` at every frequency. [`robustly_stable`] decides that:
//!
//! 1. for an all-real structure, a state-space screen first: the loop `F_u(M, scale q)` at the
//!    two uniform vertices `q = +-1` and [`SCREEN_VERTICES`] seeded random vertices; one with a
//!    pole in the closed right half-plane settles the answer (destabilised inside the box;
//!    the critical size along that vertex is then found by bisection);
//! 2. on the automatic frequency grid of [`crate::analysis`] (or the given frequencies), the
//!    cheapest bound first at each frequency: `sigma_max(D M D^-1)` at Osborne's D (Osborne
//!    1960) or at the previous frequency's scalings, then the quick complex search, then the
//!    precise complex and D-G searches, each stopped as soon as it is below `1 / scale`
//!    (every scaling is a valid bound: Fan, Tits & Doyle 1991). The first frequency where no
//!    bound is below ends the test: destabilised when the exact lower bound there reaches
//!    `1 / scale` (its structured Delta, of size `1 / lower <= scale`, makes `I - M(jw) Delta`
//!    singular), else not guaranteed;
//! 3. when every grid frequency passes, `refine` rounds of six points between the neighbours
//!    of the `refine_peaks` largest local maxima of the bounds used, as the margin's own sweep
//!    refines its peaks.
//!
//! A guaranteed verdict is as strong as [`crate::robstab`]'s margin on the same grid: the
//! largest bound used, `bound`, satisfies `mu <= bound < 1 / scale` at every frequency
//! examined, so `1 / bound` is a guaranteed margin (at least `scale`; it is not the margin
//! itself, which is larger wherever a search stopped early).

use faer::{c64, Mat};
use plumb_lti::StateSpace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::analysis::{abscissa, auto_grid, check_system, critical_scale, FreqResp};
use crate::bounds::{upper_below, Stage, Threshold, Warm};
use crate::{BlockStructure, Destabilising, MuOptions, RobustError};

/// Seeded random vertices of the state-space screen (besides the two uniform ones).
pub const SCREEN_VERTICES: usize = 16;

/// The answer of [`robustly_stable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// `mu < 1 / scale` at every frequency examined: the loop is stable for every Delta of
    /// the scaled box.
    Guaranteed,
    /// A structured Delta inside the scaled box destabilises the loop
    /// ([`RobustStabilityTest::destabilising`]).
    Destabilised,
    /// At some frequency no upper bound below `1 / scale` was found, and no destabilising
    /// Delta inside the box either: robust stability of the box is not guaranteed.
    NotGuaranteed,
}

/// The result of [`robustly_stable`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustStabilityTest {
    /// The box scale tested (1 = the uncertainty as modelled).
    pub scale: f64,
    pub verdict: Verdict,
    /// Guaranteed: the largest upper bound used (`mu <= bound < 1 / scale` everywhere
    /// examined, so `1 / bound` is a guaranteed margin); otherwise the precise upper bound
    /// where the test stopped (0 when the state-space screen stopped it).
    pub bound: f64,
    /// The frequency (rad/s) of `bound`, or where the test stopped.
    pub frequency: f64,
    /// The destabilising perturbation found, of size at most `scale`.
    pub destabilising: Option<Destabilising>,
    /// Frequencies examined, and how many needed the quick and the precise searches.
    pub frequencies: usize,
    pub quick_points: usize,
    pub precise_points: usize,
}

impl RobustStabilityTest {
    /// Whether robust stability of the scaled box is guaranteed.
    pub fn passed(&self) -> bool {
        self.verdict == Verdict::Guaranteed
    }

    /// A guaranteed stability margin (in multiples of the box): `1 / bound` when the test
    /// passed (at least `scale`), else None.
    pub fn guaranteed_margin(&self) -> Option<f64> {
        self.passed().then(|| {
            if self.bound > 0.0 {
                1.0 / self.bound
            } else {
                f64::INFINITY
            }
        })
    }
}

/// One frequency examined.
struct Point {
    w: f64,
    bound: f64,
    warm: Warm,
}

/// The state of one test.
struct Test<'a> {
    sys: &'a StateSpace,
    fr: FreqResp,
    structure: &'a BlockStructure,
    opts: &'a MuOptions,
    threshold: f64,
    scale: f64,
    pts: Vec<Point>,
    quick: usize,
    precise: usize,
}

impl Test<'_> {
    /// Examines frequency `w` (warm-started from the nearest point examined); `Some` ends
    /// the test.
    fn examine(&mut self, w: f64) -> Result<Option<RobustStabilityTest>, RobustError> {
        let m = self.fr.at(w)?;
        let near = self
            .pts
            .iter()
            .min_by(|a, b| (a.w - w).abs().total_cmp(&(b.w - w).abs()))
            .map(|p| &p.warm);
        let (t, warm) = upper_below(m.as_ref(), self.structure, self.opts, near, self.threshold)?;
        match t {
            Threshold::Below { bound, stage } => {
                match stage {
                    Stage::Osborne => {}
                    Stage::Quick => self.quick += 1,
                    Stage::Precise => {
                        self.quick += 1;
                        self.precise += 1;
                    }
                }
                self.pts.push(Point { w, bound, warm });
                Ok(None)
            }
            Threshold::NotBelow {
                upper,
                lower,
                perturbation,
            } => {
                self.quick += 1;
                self.precise += 1;
                let destabilising = perturbation
                    .filter(|_| lower >= self.threshold)
                    .map(|delta| Destabilising {
                        delta,
                        size: 1.0 / lower,
                        frequency: w,
                    });
                let verdict = if destabilising.is_some() {
                    Verdict::Destabilised
                } else {
                    Verdict::NotGuaranteed
                };
                Ok(Some(self.result(verdict, upper, w, destabilising)))
            }
        }
    }

    fn result(
        &self,
        verdict: Verdict,
        bound: f64,
        frequency: f64,
        destabilising: Option<Destabilising>,
    ) -> RobustStabilityTest {
        RobustStabilityTest {
            scale: self.scale,
            verdict,
            bound,
            frequency,
            destabilising,
            frequencies: self.pts.len() + usize::from(verdict != Verdict::Guaranteed),
            quick_points: self.quick,
            precise_points: self.precise,
        }
    }

    /// New points between the neighbours of the largest local maxima of the bounds used.
    fn refinement(&self) -> Vec<f64> {
        let mut pts: Vec<(f64, f64)> = self.pts.iter().map(|p| (p.w, p.bound)).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = pts.len();
        let mut peaks: Vec<usize> = (0..n)
            .filter(|&i| {
                let u = pts[i].1;
                (i == 0 || u >= pts[i - 1].1) && (i + 1 == n || u >= pts[i + 1].1)
            })
            .collect();
        peaks.sort_by(|&a, &b| pts[b].1.total_cmp(&pts[a].1));
        peaks.truncate(self.opts.refine_peaks);
        let mut new = Vec::new();
        for i in peaks {
            let left = if i > 0 { pts[i - 1].0 } else { pts[i].0 };
            let right = pts.get(i + 1).map_or(pts[i].0, |p| p.0);
            for k in 1..=6 {
                let t = k as f64 / 7.0;
                let w = if left > 0.0 {
                    left * (right / left).powf(t)
                } else {
                    right * t
                };
                if !pts.iter().any(|p| (p.0 - w).abs() <= 1e-12 * w.max(1e-300)) {
                    new.push(w);
                }
            }
        }
        new
    }

    /// The state-space screen of an all-real structure (see the module documentation).
    fn screen(&self) -> Option<RobustStabilityTest> {
        let nb = self.structure.len();
        let mut rng = ChaCha8Rng::seed_from_u64(0x7273);
        let mut vertices = vec![vec![1.0; nb], vec![-1.0; nb]];
        for _ in 0..SCREEN_VERTICES {
            vertices.push(
                (0..nb)
                    .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
                    .collect(),
            );
        }
        for q in vertices {
            let d: Vec<f64> = q.iter().map(|v| v * self.scale).collect();
            if abscissa(self.sys, &d).0 < 0.0 {
                continue;
            }
            let (size, w) = critical_scale(self.sys, &q, 0.5 * self.scale, self.scale)
                .unwrap_or((self.scale, abscissa(self.sys, &d).1));
            let s = self.structure;
            let mut delta = Mat::<c64>::zeros(s.nw(), s.nz());
            for k in 0..nb {
                delta[(s.w_range(k).start, s.z_range(k).start)] = c64::new(q[k] * size, 0.0);
            }
            let found = Destabilising {
                delta,
                size,
                frequency: w,
            };
            return Some(self.result(Verdict::Destabilised, 0.0, w, Some(found)));
        }
        None
    }
}

/// [`robustly_stable_with`] with the default [`MuOptions`]: the D-G bound for real blocks on
/// the automatic grid.
pub fn robustly_stable(
    sys: &StateSpace,
    structure: &BlockStructure,
    scale: f64,
) -> Result<RobustStabilityTest, RobustError> {
    robustly_stable_with(sys, structure, scale, &MuOptions::default())
}

/// Whether the stable loop `sys` (the system seen by the uncertainty: inputs
/// `structure.nw()`, outputs `structure.nz()`) stays stable for every structured Delta with
/// block norms at most `scale`; see the module documentation. The frequency grid, the
/// refinement and the searches follow `opts` as in [`crate::robstab`] (`tighten_all` is not
/// used: the test stops at the first bound below `1 / scale`).
///
/// ```
/// use faer::mat;
/// use plumb_lti::StateSpace;
/// use plumb_robust::{robustly_stable, BlockStructure, Verdict};
///
/// // s^3 + 2 s^2 + 3 s + 4 (1 + delta) is stable for -1 < delta < 0.5 (Routh-Hurwitz)
/// let m = StateSpace::new(
///     mat![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-4.0, -3.0, -2.0]],
///     mat![[0.0], [0.0], [1.0]],
///     mat![[-4.0, 0.0, 0.0]],
///     mat![[0.0]],
/// )?;
/// let s = BlockStructure::real(1)?;
/// assert_eq!(robustly_stable(&m, &s, 0.45)?.verdict, Verdict::Guaranteed);
/// let t = robustly_stable(&m, &s, 0.55)?;
/// assert_eq!(t.verdict, Verdict::Destabilised);
/// assert!((t.destabilising.unwrap().size - 0.5).abs() < 1e-6);
/// # Ok::<(), plumb_robust::RobustError>(())
/// ```
pub fn robustly_stable_with(
    sys: &StateSpace,
    structure: &BlockStructure,
    scale: f64,
    opts: &MuOptions,
) -> Result<RobustStabilityTest, RobustError> {
    opts.validate()?;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(RobustError::InvalidOption {
            what: "scale",
            value: scale,
            why: "must be positive and finite",
        });
    }
    check_system(sys, structure)?;
    let mut t = Test {
        sys,
        fr: FreqResp::new(sys, opts.parallelism)?,
        structure,
        opts,
        threshold: 1.0 / scale,
        scale,
        pts: Vec::new(),
        quick: 0,
        precise: 0,
    };
    if structure.all_real() {
        if let Some(r) = t.screen() {
            return Ok(r);
        }
    }
    let grid = match &opts.frequencies {
        Some(f) => {
            let mut f = f.clone();
            f.sort_by(f64::total_cmp);
            f.dedup();
            f
        }
        None => auto_grid(&sys.poles()?, opts.points_per_decade),
    };
    for w in grid {
        if let Some(r) = t.examine(w)? {
            return Ok(r);
        }
    }
    if opts.frequencies.is_none() {
        for _ in 0..opts.refine {
            for w in t.refinement() {
                if let Some(r) = t.examine(w)? {
                    return Ok(r);
                }
            }
        }
    }
    let (bound, frequency) = t
        .pts
        .iter()
        .map(|p| (p.bound, p.w))
        .fold((0.0f64, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    Ok(t.result(Verdict::Guaranteed, bound, frequency, None))
}

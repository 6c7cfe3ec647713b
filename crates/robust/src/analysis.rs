//! mu over frequency and the robust stability margin of a loop `M(s)` closed by a structured
//! uncertainty (MATLAB's `mussv` on a frequency response and `robstab`).
//!
//! By the small-mu theorem (Doyle 1982; Zhou, Doyle & Glover, *Robust and Optimal Control*,
//! 1996, ch. 11, for complex, Fan, Tits & Doyle 1991 for mixed structures) the loop of a
//! stable M with every structured, stable Delta with `||Delta||_inf < 1 / beta` is stable iff
//! `sup_w mu(M(jw)) <= beta`; for real parameters (constant real Delta) the same holds with
//! the mixed mu. So `1 / peak upper bound` is a guaranteed stability margin and a structured
//! Delta making `I - M(jw) Delta` singular at some w gives the other side.
//!
//! # Frequency grid
//! The automatic grid is logarithmic (`points_per_decade`) from a tenth of the slowest to ten
//! times the fastest pole of M, plus w = 0 and seven points across the half-power band of
//! every pole with damping below 0.7, `|p| (1 + zeta t)` for t in {0, +-0.25, +-0.75, +-1.5}
//! (where a lightly damped peak is); the largest local peaks of the upper bound are then
//! refined (`refine` rounds, six new points between the peak's neighbours each round). The
//! margin is guaranteed on the grid; between grid points it rests on the refinement, as in
//! every frequency-gridded mu tool.
//!
//! # Destabilising perturbation (real parameters)
//! For an all-real structure the lower bound at a grid frequency is usually 0 (real mu is
//! discontinuous in w; a real Delta makes `I - M(jw) Delta` singular only at the frequency
//! where a pole crosses the axis). The margin's upper side is found in the state space
//! instead: for directions q (the power iteration's real parts at the largest peaks of the
//! upper bound, their sign vertices, and 64 vertices drawn with a fixed seed), the smallest s
//! with the loop `F_u(M, s diag(q))` not stable is found by a geometric scan and bisection on
//! its spectral abscissa (to 1e-9 relative). The best direction is then improved by a local
//! search over the neighbouring vertices (one sign flipped, and the vertex the rightmost
//! pole's parameter sensitivities point to) and by projected gradient steps that raise that
//! pole, each kept only when the critical size along it is smaller. The smallest size found
//! is that of the destabilising perturbation, and the frequency of the pole on the axis there
//! is reported.

use faer::{c64, Mat, Par};
use plumb_dense::Parallelism;
use plumb_lti::StateSpace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::blocks::BlockStructure;
use crate::bounds::{mu_bounds_warm, Warm};
use crate::cla;
use crate::{MuOptions, RobustError};

/// mu bounds over frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct MuAnalysis {
    /// Frequencies (rad/s), ascending.
    pub frequencies: Vec<f64>,
    /// Upper bound at each frequency.
    pub upper: Vec<f64>,
    /// Lower bound at each frequency.
    pub lower: Vec<f64>,
    /// Complex upper bound at each frequency (the D-K iteration's quantity; from the quick
    /// search where the precise bound was not needed, see [`MuOptions::tighten_all`]).
    pub complex_upper: Vec<f64>,
    /// The complex bound's D scalings at each frequency, one per block (the last block's 1).
    pub scalings: Vec<Vec<f64>>,
    /// Largest upper bound, and where.
    pub peak_upper: f64,
    pub peak_frequency: f64,
    /// Largest lower bound, and where.
    pub peak_lower: f64,
    pub peak_lower_frequency: f64,
    /// Largest complex upper bound.
    pub peak_complex_upper: f64,
    /// The structured Delta (m x p) of the largest lower bound: `det(I - M(j w) Delta) = 0` at
    /// `peak_lower_frequency`, `sigma_max(Delta) = 1 / peak_lower`.
    pub perturbation: Option<Mat<c64>>,
    /// The power iteration's structured directions at each frequency (internal).
    pub(crate) directions: Vec<Option<Mat<c64>>>,
}

impl MuAnalysis {
    /// Number of frequencies analysed.
    pub fn grid_size(&self) -> usize {
        self.frequencies.len()
    }
}

/// The frequency response of a real state-space system at many frequencies: plumb-lti's
/// Hessenberg-form evaluation, with the robust crate's error.
pub(crate) struct FreqResp(plumb_lti::FrequencyResponse);

impl FreqResp {
    pub(crate) fn new(sys: &StateSpace, parallelism: Parallelism) -> Result<Self, RobustError> {
        Ok(Self(plumb_lti::FrequencyResponse::with_parallelism(
            sys,
            parallelism,
        )?))
    }

    pub(crate) fn at(&self, w: f64) -> Result<Mat<c64>, RobustError> {
        self.0.at(w).map_err(|e| RobustError::Numerical {
            what: "frequency response",
            detail: format!("at w = {w} rad/s: {e} (a pole on the axis)"),
        })
    }
}

pub(crate) fn check_system(sys: &StateSpace, s: &BlockStructure) -> Result<(), RobustError> {
    if sys.noutputs() != s.nz() || sys.ninputs() != s.nw() {
        return Err(RobustError::Dimension {
            what: "system seen by the uncertainty (outputs x inputs)",
            expected: format!("{}x{}", s.nz(), s.nw()),
            found: format!("{}x{}", sys.noutputs(), sys.ninputs()),
        });
    }
    let abscissa = sys.spectral_abscissa()?;
    if !(abscissa < 0.0) {
        return Err(RobustError::Unstable {
            what: "the nominal loop M",
            abscissa,
        });
    }
    Ok(())
}

/// The automatic frequency grid of a system with poles `poles` (see the module docs).
pub(crate) fn auto_grid(poles: &[c64], points_per_decade: usize) -> Vec<f64> {
    let mags: Vec<f64> = poles
        .iter()
        .map(|p| p.norm())
        .filter(|m| *m > 0.0)
        .collect();
    let (lo, hi) = if mags.is_empty() {
        (0.1, 10.0)
    } else {
        let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = mags.iter().copied().fold(0.0, f64::max);
        (0.1 * lo, 10.0 * hi)
    };
    let decades = (hi / lo).log10().max(1.0);
    let npts = (decades * points_per_decade as f64).ceil() as usize + 1;
    let mut w: Vec<f64> = (0..npts)
        .map(|k| lo * (hi / lo).powf(k as f64 / (npts - 1) as f64))
        .collect();
    w.push(0.0);
    for p in poles {
        let wn = p.norm();
        if wn == 0.0 {
            continue;
        }
        let zeta = -p.re / wn;
        if zeta < 0.7 {
            for t in [-1.5, -0.75, -0.25, 0.0, 0.25, 0.75, 1.5] {
                let v = wn * (1.0 + zeta * t);
                if v > 0.0 {
                    w.push(v);
                }
            }
        }
    }
    sort_dedup(w)
}

fn sort_dedup(mut w: Vec<f64>) -> Vec<f64> {
    w.sort_by(f64::total_cmp);
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1e-300));
    w
}

struct Point {
    w: f64,
    upper: f64,
    lower: f64,
    complex_upper: f64,
    /// Whether `upper` is the precise bound (the D-G bound for real blocks), else the quick
    /// complex one.
    tightened: bool,
    d: Vec<f64>,
    perturbation: Option<Mat<c64>>,
    warm: Warm,
}

/// The points of a frequency sweep, to which frequencies can be added.
struct Sweep<'a> {
    fr: FreqResp,
    structure: &'a BlockStructure,
    opts: &'a MuOptions,
    pts: Vec<Point>,
}

impl<'a> Sweep<'a> {
    fn new(
        sys: &StateSpace,
        structure: &'a BlockStructure,
        opts: &'a MuOptions,
    ) -> Result<Self, RobustError> {
        Ok(Self {
            fr: FreqResp::new(sys, opts.parallelism)?,
            structure,
            opts,
            pts: Vec::new(),
        })
    }

    fn eval(&self, w: f64, warm: Option<&Warm>, precise: bool) -> Result<Point, RobustError> {
        let m = self.fr.at(w)?;
        let (b, warm) = mu_bounds_warm(m.as_ref(), self.structure, self.opts, warm, precise)?;
        Ok(Point {
            w,
            upper: b.upper,
            lower: b.lower,
            complex_upper: b.complex_upper,
            tightened: precise,
            d: b.complex_d,
            perturbation: b.perturbation,
            warm,
        })
    }

    /// The precise bound where it can matter: at the points in decreasing order of the quick
    /// bound, until the quick bound falls below the largest precise bound found (below it, no
    /// point can be the peak). With `all`, at every point.
    fn tighten(&mut self, all: bool) -> Result<(), RobustError> {
        let mut order: Vec<usize> = (0..self.pts.len()).collect();
        order.sort_by(|&a, &b| {
            self.pts[b]
                .complex_upper
                .total_cmp(&self.pts[a].complex_upper)
        });
        let mut best = self
            .pts
            .iter()
            .filter(|p| p.tightened)
            .map(|p| p.upper)
            .fold(0.0f64, f64::max);
        for i in order {
            if !all && self.pts[i].complex_upper <= best {
                break;
            }
            if !self.pts[i].tightened {
                let warm = self.pts[i].warm.clone();
                let p = self.eval(self.pts[i].w, Some(&warm), true)?;
                self.pts[i] = p;
            }
            best = best.max(self.pts[i].upper);
        }
        Ok(())
    }

    /// Evaluates the (sorted) frequencies in turn, each warm-started from the previous one.
    fn sweep(&mut self, grid: &[f64]) -> Result<(), RobustError> {
        for &w in grid {
            let p = self.eval(w, self.pts.last().map(|p| &p.warm), false)?;
            self.pts.push(p);
        }
        Ok(())
    }

    /// Adds frequencies, each warm-started from the nearest point already there.
    fn add(&mut self, freqs: &[f64]) -> Result<(), RobustError> {
        let mut new = Vec::with_capacity(freqs.len());
        for &w in freqs {
            let near = self
                .pts
                .iter()
                .min_by(|a, b| (a.w - w).abs().total_cmp(&(b.w - w).abs()))
                .map(|p| &p.warm);
            new.push(self.eval(w, near, false)?);
        }
        self.pts.extend(new);
        self.pts.sort_by(|a, b| a.w.total_cmp(&b.w));
        self.pts
            .dedup_by(|a, b| (a.w - b.w).abs() <= 1e-12 * b.w.max(1e-300));
        Ok(())
    }

    /// `rounds` rounds of six new points between the neighbours of the largest local peaks
    /// of the (tightened) upper bound.
    fn refine(&mut self, rounds: usize, peaks: usize) -> Result<(), RobustError> {
        self.tighten(self.opts.tighten_all)?;
        for _ in 0..rounds {
            let mut new = Vec::new();
            for i in local_peaks(&self.pts, peaks) {
                let left = if i > 0 {
                    self.pts[i - 1].w
                } else {
                    self.pts[i].w
                };
                let right = self.pts.get(i + 1).map_or(self.pts[i].w, |p| p.w);
                for k in 1..=6 {
                    let t = k as f64 / 7.0;
                    new.push(if left > 0.0 {
                        left * (right / left).powf(t)
                    } else {
                        right * t
                    });
                }
            }
            self.add(&new)?;
            self.tighten(self.opts.tighten_all)?;
        }
        Ok(())
    }
}

/// [`mu_frequency_with`] with the default [`MuOptions`]: the D-G bound for real blocks on the
/// automatic grid (12 points a decade, 3 rounds of refinement around 3 peaks).
pub fn mu_frequency(
    sys: &StateSpace,
    structure: &BlockStructure,
) -> Result<MuAnalysis, RobustError> {
    mu_frequency_with(sys, structure, &MuOptions::default())
}

/// mu bounds of the stable system `sys` (inputs `structure.nw()`, outputs `structure.nz()`:
/// the loop seen by the uncertainty) over frequency; see the module documentation.
pub fn mu_frequency_with(
    sys: &StateSpace,
    structure: &BlockStructure,
    opts: &MuOptions,
) -> Result<MuAnalysis, RobustError> {
    Ok(summarise(&run_sweep(sys, structure, opts)?))
}

fn run_sweep<'a>(
    sys: &StateSpace,
    structure: &'a BlockStructure,
    opts: &'a MuOptions,
) -> Result<Sweep<'a>, RobustError> {
    opts.validate()?;
    check_system(sys, structure)?;
    let mut sw = Sweep::new(sys, structure, opts)?;
    match &opts.frequencies {
        Some(f) => {
            sw.sweep(&sort_dedup(f.clone()))?;
            sw.tighten(opts.tighten_all)?;
        }
        None => {
            sw.sweep(&auto_grid(&sys.poles()?, opts.points_per_decade))?;
            sw.refine(opts.refine, opts.refine_peaks)?;
        }
    }
    Ok(sw)
}

/// Indices of the `k` largest local maxima of the upper bound.
fn local_peaks(pts: &[Point], k: usize) -> Vec<usize> {
    let n = pts.len();
    let mut peaks: Vec<usize> = (0..n)
        .filter(|&i| {
            let u = pts[i].upper;
            (i == 0 || u >= pts[i - 1].upper) && (i + 1 == n || u >= pts[i + 1].upper)
        })
        .collect();
    peaks.sort_by(|&a, &b| pts[b].upper.total_cmp(&pts[a].upper));
    peaks.truncate(k);
    peaks
}

fn summarise(sw: &Sweep<'_>) -> MuAnalysis {
    let pts = &sw.pts;
    let argmax = |v: &dyn Fn(&Point) -> f64| -> usize {
        (0..pts.len())
            .max_by(|&a, &b| v(&pts[a]).total_cmp(&v(&pts[b])))
            .unwrap_or(0)
    };
    let iu = argmax(&|p| p.upper);
    let il = argmax(&|p| p.lower);
    let ic = argmax(&|p| p.complex_upper);
    MuAnalysis {
        frequencies: pts.iter().map(|p| p.w).collect(),
        upper: pts.iter().map(|p| p.upper).collect(),
        lower: pts.iter().map(|p| p.lower).collect(),
        complex_upper: pts.iter().map(|p| p.complex_upper).collect(),
        scalings: pts.iter().map(|p| p.d.clone()).collect(),
        peak_upper: pts[iu].upper,
        peak_frequency: pts[iu].w,
        peak_lower: pts[il].lower,
        peak_lower_frequency: pts[il].w,
        peak_complex_upper: pts[ic].complex_upper,
        perturbation: pts[il].perturbation.clone(),
        directions: pts.iter().map(|p| p.warm.direction.clone()).collect(),
    }
}

/// A perturbation that destabilises the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Destabilising {
    /// The structured Delta (m x p). For an all-real structure it is real and diagonal:
    /// the parameter values are [`Destabilising::parameters`].
    pub delta: Mat<c64>,
    /// Its size, `max_i sigma_max(Delta_i)`.
    pub size: f64,
    /// The frequency (rad/s) of the loop's pole on the imaginary axis (or where
    /// `I - M(jw) Delta` is singular).
    pub frequency: f64,
}

impl Destabilising {
    /// The real parts of the diagonal of Delta: for an all-real structure, the parameter
    /// values (relative to the uncertainty radii) that make the loop marginally stable.
    pub fn parameters(&self) -> Vec<f64> {
        (0..self.delta.nrows().min(self.delta.ncols()))
            .map(|i| self.delta[(i, i)].re)
            .collect()
    }
}

/// Robust stability of a loop (MATLAB's `robstab`).
#[derive(Debug, Clone, PartialEq)]
pub struct RobustStability {
    /// The mu analysis over frequency.
    pub analysis: MuAnalysis,
    /// Guaranteed margin `1 / peak upper bound`: every structured Delta smaller than this
    /// keeps the loop stable (infinite when mu is 0 everywhere).
    pub margin_lower: f64,
    /// Size of the smallest destabilising perturbation found (infinite when none was).
    pub margin_upper: f64,
    /// Frequency (rad/s) of the upper bound's peak.
    pub critical_frequency: f64,
    /// The destabilising perturbation of size `margin_upper`.
    pub destabilising: Option<Destabilising>,
}

impl RobustStability {
    /// Upper bound of the peak mu (`1 / margin_lower`).
    pub fn mu_peak(&self) -> f64 {
        self.analysis.peak_upper
    }
}

/// [`robstab_with`] with the default [`MuOptions`]: the D-G bound for real blocks on the
/// automatic grid (12 points a decade, 3 rounds of refinement around 3 peaks).
pub fn robstab(
    sys: &StateSpace,
    structure: &BlockStructure,
) -> Result<RobustStability, RobustError> {
    robstab_with(sys, structure, &MuOptions::default())
}

/// Robust stability of the stable loop `sys` (the system seen by the uncertainty) for the
/// block structure; see the module documentation.
pub fn robstab_with(
    sys: &StateSpace,
    structure: &BlockStructure,
    opts: &MuOptions,
) -> Result<RobustStability, RobustError> {
    let mut sw = run_sweep(sys, structure, opts)?;
    let mut analysis = summarise(&sw);
    let mut destabilising = analysis.perturbation.as_ref().map(|d| Destabilising {
        delta: d.clone(),
        size: 1.0 / analysis.peak_lower,
        frequency: analysis.peak_lower_frequency,
    });
    if structure.all_real() {
        // The search starts around the guaranteed margin (capped where mu is ~0 everywhere).
        let margin = (1.0 / analysis.peak_upper.max(1e-300)).min(1e6);
        if let Some(found) = real_destabilising(sys, structure, &analysis, margin) {
            // A destabilising size below the guaranteed margin means the grid missed the
            // crossing: analyse around its frequency (mu there is at least 1 / size).
            if found.size < margin * (1.0 - 1e-6) && opts.frequencies.is_none() {
                let w = found.frequency;
                let near: Vec<f64> = [0.0, 0.98, 0.99, 0.995, 1.0, 1.005, 1.01, 1.02]
                    .iter()
                    .map(|t| if *t == 0.0 { 0.0 } else { w * t })
                    .filter(|v| w > 0.0 || *v == 0.0)
                    .collect();
                sw.add(&near)?;
                sw.refine(opts.refine, opts.refine_peaks)?;
                analysis = summarise(&sw);
            }
            if destabilising.as_ref().is_none_or(|d| found.size < d.size) {
                destabilising = Some(found);
            }
        }
    }
    let margin_lower = if analysis.peak_upper > 0.0 {
        1.0 / analysis.peak_upper
    } else {
        f64::INFINITY
    };
    let margin_upper = destabilising.as_ref().map_or(f64::INFINITY, |d| d.size);
    Ok(RobustStability {
        critical_frequency: analysis.peak_frequency,
        analysis,
        margin_lower,
        margin_upper,
        destabilising,
    })
}

/// Spectral abscissa of the loop `F_u(M, diag(delta))` (+infinity when `I - D diag(delta)`
/// is singular, an ill-posed loop) and the frequency of its rightmost pole.
pub(crate) fn abscissa(sys: &StateSpace, delta: &[f64]) -> (f64, f64) {
    let n = delta.len();
    let rightmost = StateSpace::gain(Mat::from_fn(
        n,
        n,
        |i, j| if i == j { delta[i] } else { 0.0 },
    ))
    .and_then(|gain| sys.lft_upper(&gain, n, n))
    .and_then(|cl| cl.poles())
    .ok()
    .and_then(|p| p.into_iter().max_by(|a, b| a.re.total_cmp(&b.re)));
    match rightmost {
        Some(p) => (p.re, p.im.abs()),
        None => (f64::INFINITY, 0.0),
    }
}

/// The smallest s in (0, s_max] with the loop at `s q` not stable (bisected to 1e-9
/// relative), with the frequency of the rightmost pole there.
pub(crate) fn critical_scale(
    sys: &StateSpace,
    q: &[f64],
    s_start: f64,
    s_max: f64,
) -> Option<(f64, f64)> {
    let at = |s: f64| -> (f64, f64) {
        let d: Vec<f64> = q.iter().map(|v| v * s).collect();
        abscissa(sys, &d)
    };
    let mut lo = 0.0;
    let mut s = s_start.min(s_max);
    let mut hi = None;
    loop {
        if at(s).0 >= 0.0 {
            hi = Some(s);
            break;
        }
        lo = s;
        if s >= s_max {
            break;
        }
        s = (s * 1.15).min(s_max);
    }
    let mut hi = hi?;
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if at(mid).0 >= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some((hi, at(hi).1))
}

fn real_destabilising(
    sys: &StateSpace,
    s: &BlockStructure,
    analysis: &MuAnalysis,
    margin_lower: f64,
) -> Option<Destabilising> {
    let nb = s.len();
    // Candidate directions from the largest peaks of the upper bound.
    let mut order: Vec<usize> = (0..analysis.frequencies.len()).collect();
    order.sort_by(|&a, &b| analysis.upper[b].total_cmp(&analysis.upper[a]));
    let mut cands: Vec<Vec<f64>> = Vec::new();
    for &i in order.iter().take(6) {
        if let Some(q) = &analysis.directions[i] {
            let v: Vec<f64> = (0..nb)
                .map(|k| q[(s.w_range(k).start, s.z_range(k).start)].re)
                .collect();
            let top = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            if top > 0.0 {
                let v: Vec<f64> = v.iter().map(|x| x / top).collect();
                let vertex: Vec<f64> = v
                    .iter()
                    .map(|x| if *x < 0.0 { -1.0 } else { 1.0 })
                    .collect();
                let opposite: Vec<f64> = vertex.iter().map(|x| -x).collect();
                cands.push(v);
                cands.push(vertex);
                cands.push(opposite);
            }
        }
    }
    cands.dedup();
    let mut best: Option<(f64, f64, Vec<f64>)> = None;
    for q in cands {
        best = better_direction(sys, q, best, margin_lower);
    }
    // Vertices drawn at random (with a fixed seed) as more candidates: the worst case of real
    // parameters is often at a vertex of the box.
    let mut rng = ChaCha8Rng::seed_from_u64(0x6d75);
    for _ in 0..RANDOM_VERTICES {
        let v: Vec<f64> = (0..nb)
            .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
            .collect();
        best = better_direction(sys, v, best, margin_lower);
    }
    let (sc, w, q) = best?;
    let (sc, w, q) = vertex_search(sys, q, sc, w);
    let (sc, w, q) = refine_direction(sys, q, sc, w);
    Some({
        let mut delta = Mat::<c64>::zeros(s.nw(), s.nz());
        for k in 0..nb {
            delta[(s.w_range(k).start, s.z_range(k).start)] = c64::new(q[k] * sc, 0.0);
        }
        Destabilising {
            delta,
            size: sc,
            frequency: w,
        }
    })
}

/// Random vertices tried by the destabilising search.
const RANDOM_VERTICES: usize = 64;

/// `best`, or direction `q` (largest entry 1) with its critical size and pole frequency when
/// that is smaller. Without a best yet, sizes up to 50 times the guaranteed margin are scanned.
fn better_direction(
    sys: &StateSpace,
    q: Vec<f64>,
    best: Option<(f64, f64, Vec<f64>)>,
    margin_lower: f64,
) -> Option<(f64, f64, Vec<f64>)> {
    let s_max = best.as_ref().map_or(50.0 * margin_lower, |b| b.0);
    if best.is_some() {
        // One evaluation rejects a direction that is still stable at the best size.
        let probe: Vec<f64> = q.iter().map(|v| v * s_max * (1.0 - 1e-6)).collect();
        if abscissa(sys, &probe).0 < 0.0 {
            return best;
        }
    }
    match critical_scale(sys, &q, 0.5 * margin_lower.min(s_max), s_max) {
        Some((sc, w)) if best.as_ref().is_none_or(|b| sc < b.0) => Some((sc, w, q)),
        _ => best,
    }
}

/// Local search over the vertices next to the best one (one sign flipped) and the vertex the
/// rightmost pole's sensitivities point to, while one of them is critical at a smaller size.
fn vertex_search(sys: &StateSpace, q: Vec<f64>, size: f64, w: f64) -> (f64, f64, Vec<f64>) {
    let mut best = Some((size, w, q));
    for _ in 0..20 {
        let (size, _, q) = best.clone().expect("set above");
        let vertex: Vec<f64> = q
            .iter()
            .map(|v| if *v < 0.0 { -1.0 } else { 1.0 })
            .collect();
        let mut cands: Vec<Vec<f64>> = (0..q.len())
            .map(|i| {
                let mut v = vertex.clone();
                v[i] = -v[i];
                v
            })
            .collect();
        let inside: Vec<f64> = q.iter().map(|v| v * size * (1.0 - 1e-3)).collect();
        if let Some((_, grad)) = sensitivity(sys, &inside) {
            cands.push(
                grad.iter()
                    .map(|g| if *g < 0.0 { -1.0 } else { 1.0 })
                    .collect(),
            );
        }
        cands.push(vertex);
        let before = size;
        for c in cands {
            best = better_direction(sys, c, best, size);
        }
        if best.as_ref().is_none_or(|b| b.0 >= before) {
            break;
        }
    }
    best.expect("set above")
}

/// The loop's rightmost pole at `delta` and its sensitivities `d Re(lambda) / d delta_i`:
/// with `A(Delta) = A + B Delta (I - D Delta)^-1 C`,
/// `dA / d delta_i = B (I - Delta D)^-1 e_i e_i' (I - D Delta)^-1 C`, and for a simple
/// eigenvalue with right and left eigenvectors x, y, `d lambda = y' dA x / (y' x)`
/// (Wilkinson, *The Algebraic Eigenvalue Problem*, 1965, ch. 2). The eigenvectors come from
/// two steps of inverse iteration.
fn sensitivity(sys: &StateSpace, delta: &[f64]) -> Option<(c64, Vec<f64>)> {
    let n = delta.len();
    let nx = sys.nstates();
    let par = Par::Seq;
    let id = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
    let c = |m: &Mat<f64>| cla::complexify(m.as_ref());
    // L = (I - D Delta)^-1, R = (I - Delta D)^-1
    let i_dd = Mat::from_fn(n, n, |i, j| id(i, j) - sys.d[(i, j)] * delta[j]);
    let i_dd2 = Mat::from_fn(n, n, |i, j| id(i, j) - delta[i] * sys.d[(i, j)]);
    let eye = Mat::<c64>::identity(n, n);
    let l = cla::solve(c(&i_dd).as_ref(), eye.as_ref(), par)?;
    let r = cla::solve(c(&i_dd2).as_ref(), eye.as_ref(), par)?;
    let (bc, cc) = (c(&sys.b), c(&sys.c));
    let dl = Mat::from_fn(n, n, |i, j| l[(i, j)] * delta[i]);
    let a = &c(&sys.a)
        + &cla::mul(
            bc.as_ref(),
            cla::mul(dl.as_ref(), cc.as_ref(), par).as_ref(),
            par,
        );
    let lam = cla::eigvals(a.as_ref(), par)?
        .into_iter()
        .max_by(|p, q| p.re.total_cmp(&q.re))?;
    let shift = lam + c64::new(1e-10 * (1.0 + lam.norm()), 0.0);
    let shifted = Mat::from_fn(nx, nx, |i, j| {
        a[(i, j)] - if i == j { shift } else { cla::ZERO }
    });
    let shifted_adj = shifted.adjoint().to_owned();
    let iterate = |m: &Mat<c64>| -> Option<Mat<c64>> {
        let mut v = Mat::from_fn(nx, 1, |i, _| c64::new(1.0 + 0.1 * i as f64, 0.3));
        for _ in 0..2 {
            v = cla::solve(m.as_ref(), v.as_ref(), par)?;
            let nv = (0..nx).map(|i| v[(i, 0)].norm_sqr()).sum::<f64>().sqrt();
            if !(nv > 0.0 && nv.is_finite()) {
                return None;
            }
            v = Mat::from_fn(nx, 1, |i, _| v[(i, 0)] / nv);
        }
        Some(v)
    };
    let x = iterate(&shifted)?;
    let y = iterate(&shifted_adj)?;
    let yx: c64 = (0..nx).map(|i| y[(i, 0)].conj() * x[(i, 0)]).sum();
    if !(yx.norm() > 1e-300) {
        return None;
    }
    let yb = cla::mul(y.adjoint(), bc.as_ref(), par); // 1 x n
    let u = cla::mul(yb.as_ref(), r.as_ref(), par);
    let v = cla::mul(
        l.as_ref(),
        cla::mul(cc.as_ref(), x.as_ref(), par).as_ref(),
        par,
    );
    let grad = (0..n).map(|i| (u[(0, i)] * v[(i, 0)] / yx).re).collect();
    Some((lam, grad))
}

/// Shrinks a destabilising perturbation: projected gradient steps on the direction q (in the
/// box, largest entry 1) that raise the rightmost pole just inside the current critical
/// size, each accepted only when the critical size along the new direction is smaller.
fn refine_direction(sys: &StateSpace, q: Vec<f64>, size: f64, w: f64) -> (f64, f64, Vec<f64>) {
    let (mut q, mut size, mut w) = (q, size, w);
    let mut step = 0.5;
    for _ in 0..30 {
        let inside: Vec<f64> = q.iter().map(|v| v * size * (1.0 - 1e-3)).collect();
        let Some((_, grad)) = sensitivity(sys, &inside) else {
            break;
        };
        let gmax = grad.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if !(gmax > 0.0) {
            break;
        }
        let mut qn: Vec<f64> = q
            .iter()
            .zip(&grad)
            .map(|(a, g)| (a + step * g / gmax).clamp(-1.0, 1.0))
            .collect();
        let top = qn.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        qn.iter_mut().for_each(|v| *v /= top);
        let probe: Vec<f64> = qn.iter().map(|v| v * size * (1.0 - 1e-4)).collect();
        let better = abscissa(sys, &probe).0 >= 0.0;
        match better
            .then(|| critical_scale(sys, &qn, 0.5 * size, size))
            .flatten()
        {
            Some((sn, wn)) if sn < size => {
                (q, size, w) = (qn, sn, wn);
                step = (step * 1.5).min(1.0);
            }
            _ => {
                step *= 0.5;
                if step < 1e-3 {
                    break;
                }
            }
        }
    }
    (size, w, q)
}

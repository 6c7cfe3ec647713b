//! Stable, minimum-phase filters fitted to frequency-wise D scalings (the D-step of D-K
//! iteration).
//!
//! A scaling `d(w) > 0` known at frequencies `w_k` is fitted by
//! `F(s) = c prod_i N_i(s) / D_i(s)` with first-order sections `(s + z) / (s + p)` and
//! second-order sections `(s^2 + a1 s + a0) / (s^2 + b1 s + b0)`, every coefficient positive
//! (so every section is stable and minimum phase: a quadratic is Hurwitz iff its coefficients
//! are positive), in weighted log-magnitude least squares:
//!
//! ```text
//!   min  sum_k  w_k ( ln |F(j w_k)| - ln d(w_k) )^2
//! ```
//!
//! over the logarithms of c and of the coefficients, by Levenberg-Marquardt (Nocedal & Wright,
//! *Numerical Optimization*, 2nd ed., sec. 10.3) from the best of a grid of starts spread over
//! the data's frequency range (the magnitude-only fit of Skogestad & Postlethwaite,
//! *Multivariable Feedback Control*, 2nd ed., sec. 8.12, and MATLAB's `fitmagfrd`; the
//! positive parametrisation makes the spectral factorisation step unnecessary). Orders above
//! 2 add sections one at a time. Since F is minimum phase, `1 / F` is stable too, and the
//! D-scaled plant `D_L P D_R^-1` has only stable filter states.

use faer::Mat;
use plumb_lti::StateSpace;

use crate::RobustError;

/// One section of a [`DFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Section {
    /// `(s + zero) / (s + pole)`, both positive.
    First { zero: f64, pole: f64 },
    /// `(s^2 + a1 s + a0) / (s^2 + b1 s + b0)`, all positive.
    Second { a1: f64, a0: f64, b1: f64, b0: f64 },
}

impl Section {
    fn order(&self) -> usize {
        match self {
            Section::First { .. } => 1,
            Section::Second { .. } => 2,
        }
    }

    fn ln_mag(&self, w: f64) -> f64 {
        let w2 = w * w;
        match *self {
            Section::First { zero, pole } => 0.5 * ((w2 + zero * zero) / (w2 + pole * pole)).ln(),
            Section::Second { a1, a0, b1, b0 } => {
                let qa = (a0 - w2).powi(2) + a1 * a1 * w2;
                let qb = (b0 - w2).powi(2) + b1 * b1 * w2;
                0.5 * (qa / qb).ln()
            }
        }
    }

    fn params(&self) -> Vec<f64> {
        match *self {
            Section::First { zero, pole } => vec![zero.ln(), pole.ln()],
            Section::Second { a1, a0, b1, b0 } => vec![a1.ln(), a0.ln(), b1.ln(), b0.ln()],
        }
    }

    fn from_params(order: usize, p: &[f64]) -> Self {
        if order == 1 {
            Section::First {
                zero: p[0].exp(),
                pole: p[1].exp(),
            }
        } else {
            Section::Second {
                a1: p[0].exp(),
                a0: p[1].exp(),
                b1: p[2].exp(),
                b0: p[3].exp(),
            }
        }
    }

    /// Derivatives of ln|section(jw)| with respect to the log parameters.
    fn ln_mag_grad(&self, w: f64) -> Vec<f64> {
        let w2 = w * w;
        match *self {
            Section::First { zero, pole } => {
                let (z2, p2) = (zero * zero, pole * pole);
                vec![z2 / (w2 + z2), -p2 / (w2 + p2)]
            }
            Section::Second { a1, a0, b1, b0 } => {
                let qa = (a0 - w2).powi(2) + a1 * a1 * w2;
                let qb = (b0 - w2).powi(2) + b1 * b1 * w2;
                vec![
                    a1 * a1 * w2 / qa,
                    (a0 - w2) * a0 / qa,
                    -b1 * b1 * w2 / qb,
                    -(b0 - w2) * b0 / qb,
                ]
            }
        }
    }

    /// A realisation with D = 1: `(s + z)/(s + p) = 1 + (z - p)/(s + p)`; the second-order
    /// section in the form `[0 wp; -wp -b1]`, `wp = sqrt(b0)`, which keeps the states scaled.
    fn realise(&self, inverse: bool) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        match *self {
            Section::First { zero, pole } => {
                let (z, p) = if inverse { (pole, zero) } else { (zero, pole) };
                (
                    Mat::from_fn(1, 1, |_, _| -p),
                    Mat::from_fn(1, 1, |_, _| 1.0),
                    Mat::from_fn(1, 1, |_, _| z - p),
                )
            }
            Section::Second { a1, a0, b1, b0 } => {
                let (a1, a0, b1, b0) = if inverse {
                    (b1, b0, a1, a0)
                } else {
                    (a1, a0, b1, b0)
                };
                let wp = b0.sqrt();
                let a = faer::mat![[0.0, wp], [-wp, -b1]];
                let b = faer::mat![[0.0], [1.0]];
                let c = faer::mat![[(a0 - b0) / wp, a1 - b1]];
                (a, b, c)
            }
        }
    }
}

/// A stable, minimum-phase scalar filter `gain * prod sections`.
#[derive(Debug, Clone, PartialEq)]
pub struct DFilter {
    pub gain: f64,
    pub sections: Vec<Section>,
}

impl DFilter {
    /// A constant scaling.
    pub fn constant(gain: f64) -> Self {
        Self {
            gain,
            sections: Vec::new(),
        }
    }

    /// The number of states.
    pub fn order(&self) -> usize {
        self.sections.iter().map(Section::order).sum()
    }

    /// `|F(jw)|`.
    pub fn magnitude(&self, w: f64) -> f64 {
        (self.gain.ln() + self.sections.iter().map(|s| s.ln_mag(w)).sum::<f64>()).exp()
    }

    /// A state-space realisation of F (or of 1 / F with `inverse`), one input, one output.
    pub fn state_space(&self, inverse: bool) -> Result<StateSpace, RobustError> {
        let n = self.order();
        let mut a = Mat::zeros(n, n);
        let mut b = Mat::zeros(n, 1);
        let mut c = Mat::zeros(1, n);
        // Series: x_i' = A_i x_i + B_i y_{i-1}, y_i = C_i x_i + y_{i-1}, y_0 = u.
        let mut off = 0;
        for sec in &self.sections {
            let (ai, bi, ci) = sec.realise(inverse);
            let k = ai.nrows();
            for r in 0..k {
                for q in 0..k {
                    a[(off + r, off + q)] = ai[(r, q)];
                }
                // y_{i-1} = u + sum of the earlier sections' C x.
                b[(off + r, 0)] = bi[(r, 0)];
                for q in 0..off {
                    a[(off + r, q)] = bi[(r, 0)] * c[(0, q)];
                }
            }
            for q in 0..k {
                c[(0, off + q)] = ci[(0, q)];
            }
            off += k;
        }
        let g = if inverse { 1.0 / self.gain } else { self.gain };
        let c = Mat::from_fn(1, n, |_, j| g * c[(0, j)]);
        Ok(StateSpace::new(a, b, c, Mat::from_fn(1, 1, |_, _| g))?)
    }
}

struct Data<'a> {
    w: &'a [f64],
    ln_d: Vec<f64>,
    wt: Vec<f64>,
}

impl Data<'_> {
    /// The weighted mean residual: the optimal ln c for fixed sections.
    fn best_gain(&self, sections: &[Section]) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..self.w.len() {
            let m: f64 = sections.iter().map(|s| s.ln_mag(self.w[k])).sum();
            num += self.wt[k] * (self.ln_d[k] - m);
            den += self.wt[k];
        }
        num / den
    }

    fn cost(&self, ln_c: f64, sections: &[Section]) -> f64 {
        (0..self.w.len())
            .map(|k| {
                let m: f64 = ln_c + sections.iter().map(|s| s.ln_mag(self.w[k])).sum::<f64>();
                self.wt[k] * (m - self.ln_d[k]).powi(2)
            })
            .sum()
    }
}

fn solve_small(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[piv][col].abs() > 1e-300) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..n {
            let f = a[r][col] / a[col][col];
            for q in col..n {
                a[r][q] -= f * a[col][q];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|q| a[r][q] * x[q]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Levenberg-Marquardt on (ln c, section log-parameters); corner frequencies are kept within
/// `[e^lo, e^hi]` (a decade beyond the weighted data's range) and second-order damping ratios
/// within [0.05, 5].
fn levenberg_marquardt(
    data: &Data,
    sections: Vec<Section>,
    lo: f64,
    hi: f64,
) -> (f64, Vec<Section>, f64) {
    let orders: Vec<usize> = sections.iter().map(Section::order).collect();
    let mut theta: Vec<f64> = std::iter::once(data.best_gain(&sections))
        .chain(sections.iter().flat_map(Section::params))
        .collect();
    let unpack = |t: &[f64]| -> Vec<Section> {
        let mut off = 1;
        orders
            .iter()
            .map(|&o| {
                let np = 2 * o;
                let s = Section::from_params(o, &t[off..off + np]);
                off += np;
                s
            })
            .collect()
    };
    // Bounds per log-parameter: a corner frequency w in [e^lo, e^hi]; for a second-order
    // section a0 = w^2 and a1 = 2 zeta w with zeta in [0.05, 5].
    let bounds: Vec<(f64, f64)> = std::iter::once((f64::NEG_INFINITY, f64::INFINITY))
        .chain(orders.iter().flat_map(|&o| {
            if o == 1 {
                vec![(lo, hi), (lo, hi)]
            } else {
                let damp = (lo + 0.1f64.ln(), hi + 10f64.ln());
                vec![damp, (2.0 * lo, 2.0 * hi), damp, (2.0 * lo, 2.0 * hi)]
            }
        }))
        .collect();
    let clamp = |t: &mut Vec<f64>| {
        for (v, &(l, h)) in t.iter_mut().zip(&bounds) {
            *v = v.clamp(l, h);
        }
    };
    let mut secs = unpack(&theta);
    let mut cost = data.cost(theta[0], &secs);
    let np = theta.len();
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let mut jtj = vec![vec![0.0; np]; np];
        let mut jtr = vec![0.0; np];
        for k in 0..data.w.len() {
            let w = data.w[k];
            let m: f64 = theta[0] + secs.iter().map(|s| s.ln_mag(w)).sum::<f64>();
            let r = m - data.ln_d[k];
            let mut row = vec![1.0];
            for s in &secs {
                row.extend(s.ln_mag_grad(w));
            }
            for i in 0..np {
                jtr[i] += data.wt[k] * row[i] * r;
                for j in 0..np {
                    jtj[i][j] += data.wt[k] * row[i] * row[j];
                }
            }
        }
        let mut improved = false;
        while lambda < 1e10 {
            let mut a = jtj.clone();
            for (i, row) in a.iter_mut().enumerate() {
                row[i] += lambda * (jtj[i][i] + 1e-12);
            }
            let Some(step) = solve_small(a, jtr.iter().map(|v| -v).collect()) else {
                lambda *= 4.0;
                continue;
            };
            let mut trial: Vec<f64> = theta.iter().zip(&step).map(|(a, b)| a + b).collect();
            clamp(&mut trial);
            let ts = unpack(&trial);
            let tc = data.cost(trial[0], &ts);
            if tc < cost {
                let rel = (cost - tc) / cost.max(1e-300);
                theta = trial;
                secs = ts;
                cost = tc;
                lambda = (lambda / 3.0).max(1e-12);
                improved = rel > 1e-10;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (theta[0], secs, cost)
}

/// The best fit of `base` with one more section of order `add` (1 or 2): a grid of starts at
/// the corner frequencies, the four best refined by Levenberg-Marquardt.
fn add_section(
    data: &Data,
    base: &[Section],
    add: usize,
    corners: &[f64],
    lo: f64,
    hi: f64,
) -> (f64, Vec<Section>, f64) {
    let mut starts: Vec<Section> = Vec::new();
    for &z in corners {
        for &p in corners {
            if add == 1 {
                starts.push(Section::First { zero: z, pole: p });
            } else {
                for (zz, zp) in [(0.4, 0.4), (1.2, 1.2), (0.4, 1.2), (1.2, 0.4)] {
                    starts.push(Section::Second {
                        a1: 2.0 * zz * z,
                        a0: z * z,
                        b1: 2.0 * zp * p,
                        b0: p * p,
                    });
                }
            }
        }
    }
    let with = |sec: Section| -> Vec<Section> {
        let mut secs = base.to_vec();
        secs.push(sec);
        secs
    };
    let mut scored: Vec<(f64, Section)> = starts
        .into_iter()
        .map(|sec| {
            let secs = with(sec);
            (data.cost(data.best_gain(&secs), &secs), sec)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored
        .into_iter()
        .take(4)
        .map(|(_, sec)| levenberg_marquardt(data, with(sec), lo, hi))
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .expect("the grid has starts")
}

/// Fits a stable, minimum-phase filter of order at most `max_order` to the positive scalings
/// `d` at frequencies `w` (rad/s) with weights `weights` (see the module docs). Of the fits of
/// each order up to `max_order`, the lowest order whose weighted RMS log error is within
/// `order_tol` of the best is returned.
pub fn fit_dscaling(
    w: &[f64],
    d: &[f64],
    weights: &[f64],
    max_order: usize,
    order_tol: f64,
) -> Result<DFilter, RobustError> {
    if w.len() != d.len() || w.len() != weights.len() || w.is_empty() {
        return Err(RobustError::Dimension {
            what: "D-scaling data (frequencies, scalings, weights)",
            expected: format!("{} each", w.len()),
            found: format!("{}, {}, {}", w.len(), d.len(), weights.len()),
        });
    }
    if w.iter().chain(d).chain(weights).any(|v| !v.is_finite())
        || d.iter().any(|v| *v <= 0.0)
        || weights.iter().any(|v| *v < 0.0)
    {
        return Err(RobustError::NonFinite {
            what: "D-scaling data (scalings must be positive, weights non-negative)",
        });
    }
    let data = Data {
        w,
        ln_d: d.iter().map(|v| v.ln()).collect(),
        wt: weights.to_vec(),
    };
    let total: f64 = data.wt.iter().sum();
    if !(total > 0.0) {
        return Ok(DFilter::constant(
            d.iter().map(|v| v.ln()).sum::<f64>().exp(),
        ));
    }
    // The frequency range that matters: where the weight is at least 1e-3 of its largest
    // (corners are kept within a decade of it, so none drifts where the data do not count).
    let wmax_weight = data.wt.iter().copied().fold(0.0, f64::max);
    let pos: Vec<f64> = w
        .iter()
        .zip(&data.wt)
        .filter(|&(&v, &wt)| v > 0.0 && wt >= 1e-3 * wmax_weight)
        .map(|(&v, _)| v)
        .collect();
    let (wmin, wmax) = if pos.is_empty() {
        (0.1, 10.0)
    } else {
        (
            pos.iter().copied().fold(f64::INFINITY, f64::min),
            pos.iter().copied().fold(0.0, f64::max),
        )
    };
    let (lo, hi) = ((wmin / 10.0).ln(), (wmax * 10.0).ln());
    let corners: Vec<f64> = (0..8)
        .map(|k| (wmin.ln() + (wmax / wmin).ln() * k as f64 / 7.0).exp())
        .collect();
    let rms = |cost: f64| (cost / total).sqrt();

    // Fits of every order: a second-order section added to the fit two orders lower, or a
    // first-order section to the fit one lower, whichever fits better; each new section
    // starts from the best of a grid of starts, then all are refined together.
    let mut fits: Vec<(usize, f64, Vec<Section>, f64)> = Vec::new();
    let g0 = data.best_gain(&[]);
    fits.push((0, g0, Vec::new(), data.cost(g0, &[])));
    for order in 1..=max_order {
        let mut best: Option<(f64, Vec<Section>, f64)> = None;
        for add in [1, 2].into_iter().filter(|&a| a <= order) {
            let base = fits[order - add].2.clone();
            let fit = add_section(&data, &base, add, &corners, lo, hi);
            if best.as_ref().is_none_or(|b| fit.2 < b.2) {
                best = Some(fit);
            }
        }
        let (g, secs, cost) = best.expect("order >= 1 tries a first-order section");
        fits.push((order, g, secs, cost));
    }
    let best_rms = fits.iter().map(|f| rms(f.3)).fold(f64::INFINITY, f64::min);
    let chosen = fits
        .into_iter()
        .find(|f| rms(f.3) <= best_rms + order_tol)
        .expect("the fits include the best one");
    Ok(DFilter {
        gain: chosen.1.exp(),
        sections: chosen.2,
    })
}

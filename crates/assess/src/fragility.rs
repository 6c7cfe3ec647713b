//! Lognormal fragility functions by maximum likelihood on exceedance counts (Baker 2015,
//! "Efficient analytical fragility function fitting using dynamic structural analysis
//! results", *Earthquake Spectra* 31(1), 579-599, eq. 11):
//!
//! ```text
//!   P(exceed | IM = x) = Phi(ln(x / theta) / beta),
//!   theta, beta = argmax sum_j [ z_j ln p_j + (n_j - z_j) ln(1 - p_j) ],   p_j = Phi(ln(x_j / theta) / beta)
//! ```
//!
//! for z_j of n_j analyses exceeding the limit at intensity x_j. In the probit parameters
//! eta_j = a + b ln x_j (b = 1 / beta, a = -ln theta / beta) the log-likelihood is concave, so
//! Newton's method with a backtracking line search finds its maximum from any start when one
//! exists; it exists (with b > 0) exactly when the counts overlap: some analysis does not
//! exceed at an intensity above one where an analysis does. Otherwise the stripes separate and
//! the dispersion is not identifiable ([`Fit::None`] says why).

/// The analyses at one intensity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stripe {
    /// Intensity (any positive unit; the median comes out in it).
    pub intensity: f64,
    /// Number of analyses.
    pub analyses: usize,
    /// Number of them exceeding the limit state.
    pub exceedances: usize,
}

/// A fitted fragility function, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum Fit {
    Lognormal {
        /// theta: the intensity of 50 % exceedance.
        median: f64,
        /// beta: the standard deviation of ln IM.
        beta: f64,
        log_likelihood: f64,
    },
    None(String),
}

const SQRT_2PI_LN: f64 = 0.918_938_533_204_672_8; // ln sqrt(2 pi)

/// The standard normal CDF Phi(x).
pub fn norm_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// Below this x, ln Phi(x) and phi(x) / Phi(x) use Laplace's asymptotic series
/// Phi(x) = phi(x) / |x| (1 - 1/x^2 + 3/x^4 - 15/x^6 + ...), accurate to 1e-22 there, before
/// erfc underflows (near x = -37).
const TAIL: f64 = -30.0;

fn tail_series(x: f64) -> f64 {
    let r = 1.0 / (x * x);
    1.0 - r * (1.0 - r * (3.0 - 15.0 * r))
}

/// ln Phi(x), accurate in both tails.
pub fn ln_norm_cdf(x: f64) -> f64 {
    if x < TAIL {
        -0.5 * x * x - SQRT_2PI_LN - (-x).ln() + tail_series(x).ln()
    } else if x > 0.0 {
        (-0.5 * libm::erfc(x / std::f64::consts::SQRT_2)).ln_1p()
    } else {
        norm_cdf(x).ln()
    }
}

/// The inverse Mills ratio phi(x) / Phi(x).
fn mills(x: f64) -> f64 {
    if x < TAIL {
        -x / tail_series(x)
    } else {
        (-0.5 * x * x - SQRT_2PI_LN).exp() / norm_cdf(x)
    }
}

/// The log-likelihood of (median, beta) (without the binomial coefficients).
pub fn log_likelihood(stripes: &[Stripe], median: f64, beta: f64) -> f64 {
    stripes
        .iter()
        .map(|s| {
            let eta = (s.intensity / median).ln() / beta;
            let (z, n) = (s.exceedances as f64, s.analyses as f64);
            let mut l = 0.0;
            if z > 0.0 {
                l += z * ln_norm_cdf(eta);
            }
            if n > z {
                l += (n - z) * ln_norm_cdf(-eta);
            }
            l
        })
        .sum()
}

/// Why the counts have no finite maximum-likelihood fit, if they have none.
fn separation(stripes: &[Stripe], unit: &str) -> Option<String> {
    let exceed = stripes.iter().filter(|s| s.exceedances > 0);
    let stay = stripes.iter().filter(|s| s.exceedances < s.analyses);
    let lowest_exceed = exceed.map(|s| s.intensity).fold(f64::INFINITY, f64::min);
    let highest_stay = stay.map(|s| s.intensity).fold(f64::NEG_INFINITY, f64::max);
    let top = stripes.iter().map(|s| s.intensity).fold(0.0, f64::max);
    let bottom = stripes
        .iter()
        .map(|s| s.intensity)
        .fold(f64::INFINITY, f64::min);
    if lowest_exceed.is_infinite() {
        Some(format!("no analysis exceeds the limit up to {top} {unit}"))
    } else if highest_stay.is_infinite() {
        Some(format!(
            "every analysis exceeds the limit from {bottom} {unit} on"
        ))
    } else if highest_stay < lowest_exceed {
        Some(format!(
            "the stripes separate (no exceedance up to {highest_stay} {unit}, every analysis exceeding from {lowest_exceed} {unit} on): the dispersion is not identifiable; add intensities between"
        ))
    } else if highest_stay == lowest_exceed {
        Some(format!(
            "the stripes separate (no exceedance below {highest_stay} {unit}, every analysis exceeding above it): the dispersion is not identifiable; add intensities around it"
        ))
    } else {
        None
    }
}

/// The maximum-likelihood lognormal fragility of `stripes` (Baker 2015); `unit` is the
/// intensities' unit, for the reason of a missing fit.
pub fn fit(stripes: &[Stripe], unit: &str) -> Fit {
    let stripes: Vec<Stripe> = stripes.iter().copied().filter(|s| s.analyses > 0).collect();
    if stripes
        .iter()
        .any(|s| !(s.intensity.is_finite() && s.intensity > 0.0) || s.exceedances > s.analyses)
    {
        return Fit::None("invalid stripes".into());
    }
    if let Some(why) = separation(&stripes, unit) {
        return Fit::None(why);
    }
    let l: Vec<f64> = stripes.iter().map(|s| s.intensity.ln()).collect();
    // ell(a, b) with its gradient and Hessian in (a, b).
    let eval = |a: f64, b: f64| -> (f64, [f64; 2], [f64; 3]) {
        let (mut f, mut g, mut h) = (0.0, [0.0; 2], [0.0; 3]);
        for (s, &lj) in stripes.iter().zip(&l) {
            let eta = a + b * lj;
            let (z, n) = (s.exceedances as f64, s.analyses as f64);
            let (mut d1, mut d2) = (0.0, 0.0);
            if z > 0.0 {
                let m = mills(eta);
                f += z * ln_norm_cdf(eta);
                d1 += z * m;
                d2 -= z * m * (eta + m);
            }
            if n > z {
                let m = mills(-eta);
                f += (n - z) * ln_norm_cdf(-eta);
                d1 -= (n - z) * m;
                d2 -= (n - z) * m * (m - eta);
            }
            g[0] += d1;
            g[1] += d1 * lj;
            h[0] += d2;
            h[1] += d2 * lj;
            h[2] += d2 * lj * lj;
        }
        (f, g, h)
    };
    // Start: median at the count-weighted mean of ln x, beta = 0.5.
    let total: f64 = stripes.iter().map(|s| s.analyses as f64).sum();
    let mu0 = stripes
        .iter()
        .zip(&l)
        .map(|(s, lj)| s.analyses as f64 * lj)
        .sum::<f64>()
        / total;
    let (mut a, mut b) = (-mu0 / 0.5, 1.0 / 0.5);
    let (mut f, mut g, mut h) = eval(a, b);
    for _ in 0..200 {
        let [h00, h01, h11] = h;
        let det = h00 * h11 - h01 * h01;
        // Newton step -H^-1 g; H is negative definite (the log-likelihood is strictly concave
        // with two distinct intensities of analyses).
        let (da, db) = if det > 0.0 && h00 < 0.0 {
            (
                -(h11 * g[0] - h01 * g[1]) / det,
                -(-h01 * g[0] + h00 * g[1]) / det,
            )
        } else {
            (g[0], g[1])
        };
        let mut t = 1.0;
        let mut moved = false;
        for _ in 0..60 {
            let (na, nb) = (a + t * da, b + t * db);
            let (nf, ng, nh) = eval(na, nb);
            if nf.is_finite() && nf >= f {
                let small = (t * da).abs() <= 1e-13 * (1.0 + a.abs())
                    && (t * db).abs() <= 1e-13 * (1.0 + b.abs());
                (a, b, f, g, h) = (na, nb, nf, ng, nh);
                moved = !small;
                break;
            }
            t *= 0.5;
        }
        if !moved {
            break;
        }
    }
    if !(b > 0.0 && a.is_finite() && b.is_finite()) {
        return Fit::None("the exceedances do not increase with intensity".into());
    }
    let (median, beta) = ((-a / b).exp(), 1.0 / b);
    if !(median.is_finite() && beta.is_finite() && median > 0.0) {
        return Fit::None("the fit did not converge to finite parameters".into());
    }
    Fit::Lognormal {
        median,
        beta,
        log_likelihood: log_likelihood(&stripes, median, beta),
    }
}

/// The maximum-likelihood lognormal of known capacities `c_i` (each analysis's intensity at
/// which it reaches the limit, as a linear IDA gives exactly): ln C ~ N(ln theta, beta^2), so
/// theta = exp(mean ln c_i) and beta^2 = mean (ln c_i - ln theta)^2 (the MLE: divisor n).
/// [`Fit::None`] for fewer than two capacities, a capacity that is not positive and finite, or
/// capacities all equal.
///
/// ```
/// use plumb_assess::fragility::{fit_capacities, Fit};
/// let Fit::Lognormal { median, beta, .. } = fit_capacities(&[0.5, 2.0]) else { panic!() };
/// assert!((median - 1.0).abs() < 1e-15 && (beta - 2f64.ln()).abs() < 1e-15);
/// ```
pub fn fit_capacities(capacities: &[f64]) -> Fit {
    if capacities.len() < 2 {
        return Fit::None("fewer than two capacities".into());
    }
    if capacities.iter().any(|c| !(c.is_finite() && *c > 0.0)) {
        return Fit::None("a capacity is not positive and finite".into());
    }
    let n = capacities.len() as f64;
    let mu = capacities.iter().map(|c| c.ln()).sum::<f64>() / n;
    let var = capacities
        .iter()
        .map(|c| (c.ln() - mu).powi(2))
        .sum::<f64>()
        / n;
    if var.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Fit::None("the capacities are all equal: the dispersion is 0".into());
    }
    let beta = var.sqrt();
    // ln L = sum ln phi(z_i) - ln(beta c_i), z_i = (ln c_i - mu) / beta; sum z_i^2 = n
    let log_likelihood = -n * (SQRT_2PI_LN + beta.ln() + 0.5 + mu);
    Fit::Lognormal {
        median: mu.exp(),
        beta,
        log_likelihood,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn normal_cdf_and_its_log_match_reference_values() {
        // mpmath at 30 digits.
        let cases = [
            (1.0, -0.172_753_779_023_449_89),
            (-2.0, -3.783_184_333_682_032),
            (-10.0, -53.231_285_150_512_47),
            (-30.0, -454.321_243_956_343_2),
            (-40.0, -804.608_442_013_753_8),
            (5.0, -2.866_516_129_637_636e-7),
            (8.0, -6.220_960_574_271_786e-16),
        ];
        for (x, want) in cases {
            let got = ln_norm_cdf(x);
            assert!(
                (got - want).abs() <= 1e-13 * want.abs(),
                "ln Phi({x}) = {got}, want {want}"
            );
        }
        assert!((norm_cdf(1.0) - 0.841_344_746_068_542_9).abs() < 1e-15);
        // The Mills ratio is continuous across the switch to the series.
        let (a, b) = (mills(TAIL - 1e-9), mills(TAIL + 1e-9));
        assert!((a - b).abs() < 1e-9 * a);
    }

    fn stripes_from(capacities: &[f64], intensities: &[f64]) -> Vec<Stripe> {
        intensities
            .iter()
            .map(|&x| Stripe {
                intensity: x,
                analyses: capacities.len(),
                exceedances: capacities.iter().filter(|c| **c < x).count(),
            })
            .collect()
    }

    #[test]
    fn recovers_a_known_lognormal() {
        let (theta, beta) = (0.6, 0.4);
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(7);
        // Capacities by Box-Muller from the seeded stream.
        let caps: Vec<f64> = (0..4000)
            .map(|_| {
                let (u1, u2): (f64, f64) = (rng.random(), rng.random());
                let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                theta * (beta * z).exp()
            })
            .collect();
        let xs: Vec<f64> = (1..=20).map(|k| 0.1 * k as f64).collect();
        let Fit::Lognormal {
            median, beta: b, ..
        } = fit(&stripes_from(&caps, &xs), "g")
        else {
            panic!("no fit")
        };
        assert!((median / theta - 1.0).abs() < 0.03, "median {median}");
        assert!((b / beta - 1.0).abs() < 0.05, "beta {b}");
    }

    #[test]
    fn agrees_with_a_brute_force_likelihood_grid() {
        let stripes = [
            (0.1, 40, 0),
            (0.2, 40, 2),
            (0.3, 40, 7),
            (0.45, 40, 15),
            (0.6, 40, 24),
            (0.8, 40, 33),
            (1.0, 40, 37),
            (1.5, 40, 40),
        ]
        .map(|(x, n, z)| Stripe {
            intensity: x,
            analyses: n,
            exceedances: z,
        });
        let Fit::Lognormal {
            median,
            beta,
            log_likelihood: best,
        } = fit(&stripes, "g")
        else {
            panic!("no fit")
        };
        let (mut gl, mut gm, mut gb) = (f64::NEG_INFINITY, 0.0, 0.0);
        for i in 0..=800 {
            let m = 0.3 + 0.5 * i as f64 / 800.0;
            for j in 0..=800 {
                let b = 0.1 + 0.9 * j as f64 / 800.0;
                let ll = log_likelihood(&stripes, m, b);
                if ll > gl {
                    (gl, gm, gb) = (ll, m, b);
                }
            }
        }
        assert!(best >= gl - 1e-12, "Newton {best} below the grid's {gl}");
        assert!(
            (median - gm).abs() <= 0.5 / 800.0 * 2.0,
            "median {median} vs grid {gm}"
        );
        assert!(
            (beta - gb).abs() <= 0.9 / 800.0 * 2.0,
            "beta {beta} vs grid {gb}"
        );
    }

    #[test]
    fn two_stripes_fit_their_fractions_exactly() {
        // Two stripes, two parameters: the MLE reproduces both observed fractions, so
        // Phi^-1(f_j) = (ln x_j - ln theta) / beta has a closed-form solution.
        let stripes = [(0.2, 50, 10), (0.6, 50, 35)].map(|(x, n, z)| Stripe {
            intensity: x,
            analyses: n,
            exceedances: z,
        });
        let Fit::Lognormal { median, beta, .. } = fit(&stripes, "g") else {
            panic!("no fit")
        };
        // Phi^-1(0.2), Phi^-1(0.7) (mpmath).
        let (q1, q2) = (-0.841_621_233_572_914_2, 0.524_400_512_708_041_2);
        let beta_exact = (0.6f64.ln() - 0.2f64.ln()) / (q2 - q1);
        let median_exact = (0.2f64.ln() - beta_exact * q1).exp();
        assert!(
            (beta - beta_exact).abs() < 1e-9 * beta_exact,
            "{beta} vs {beta_exact}"
        );
        assert!((median - median_exact).abs() < 1e-9 * median_exact);
    }

    #[test]
    fn separated_or_empty_counts_have_no_fit() {
        let mk = |v: &[(f64, usize, usize)]| -> Vec<Stripe> {
            v.iter()
                .map(|&(x, n, z)| Stripe {
                    intensity: x,
                    analyses: n,
                    exceedances: z,
                })
                .collect()
        };
        for (data, what) in [
            (mk(&[(0.1, 10, 0), (0.2, 10, 0)]), "no analysis exceeds"),
            (mk(&[(0.1, 10, 10), (0.2, 10, 10)]), "every analysis"),
            (mk(&[(0.1, 10, 0), (0.2, 10, 3), (0.3, 10, 10)]), "separate"),
            (mk(&[(0.1, 10, 0), (0.2, 10, 10)]), "separate"),
        ] {
            match fit(&data, "g") {
                Fit::None(why) => assert!(why.contains(what), "{why}"),
                f => panic!("{f:?} for {data:?}"),
            }
        }
    }

    #[test]
    fn counts_on_dense_stripes_approach_the_capacities_closed_form() {
        use rand_distr::{Distribution, LogNormal};
        let (theta, beta) = (0.8f64, 0.5);
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(11);
        let d = LogNormal::new(theta.ln(), beta).unwrap();
        let caps: Vec<f64> = (0..2000).map(|_| d.sample(&mut rng)).collect();
        let Fit::Lognormal {
            median: m0,
            beta: b0,
            log_likelihood,
        } = fit_capacities(&caps)
        else {
            panic!("no closed-form fit")
        };
        // the closed form against the sample's own moments of ln c, computed another way
        let mut l: Vec<f64> = caps.iter().map(|c| c.ln()).collect();
        l.sort_by(f64::total_cmp);
        let mean = l.iter().rev().sum::<f64>() / l.len() as f64;
        let var = l.iter().map(|x| x * x).sum::<f64>() / l.len() as f64 - mean * mean;
        assert!((m0.ln() - mean).abs() < 1e-12 && (b0 - var.sqrt()).abs() < 1e-9);
        // the stated log-likelihood is the sum of the lognormal log densities
        let direct: f64 = caps
            .iter()
            .map(|c| {
                let z = (c.ln() - m0.ln()) / b0;
                -0.5 * z * z - SQRT_2PI_LN - (b0 * c).ln()
            })
            .sum();
        assert!((log_likelihood - direct).abs() < 1e-9 * direct.abs());
        // sampling error of the MLE: sd(ln theta) = beta / sqrt(n) = 0.011; 4 sd
        assert!((m0 / theta).ln().abs() < 0.045, "median {m0}");
        assert!((b0 / beta - 1.0).abs() < 0.07, "beta {b0}");
        // exceedance counts of the same capacities at 400 log-spaced intensities: the
        // censored likelihood tends to the exact one as the stripes close up (spacing 0.6 %)
        let xs: Vec<f64> = (0..400).map(|k| 0.1 * (k as f64 * 0.006).exp()).collect();
        let Fit::Lognormal {
            median: m1,
            beta: b1,
            ..
        } = fit(&stripes_from(&caps, &xs), "g")
        else {
            panic!("no fit on counts")
        };
        assert!((m1 / m0 - 1.0).abs() < 0.01, "median {m1} vs {m0}");
        assert!((b1 / b0 - 1.0).abs() < 0.02, "beta {b1} vs {b0}");
        assert!(matches!(fit_capacities(&[1.0, 1.0]), Fit::None(_)));
        assert!(matches!(fit_capacities(&[1.0]), Fit::None(_)));
    }
}

//! Seeded parameter samples: multiplicative factors on story masses, stiffnesses and damping.

use crate::error::{check, ParameterError};
use crate::rng::{domain, normal, stream, symmetric_unit};
use rand_chacha::ChaCha20Rng;

/// Distribution of a multiplicative factor (nominal 1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Distribution {
    /// Factor 1 (no perturbation).
    #[default]
    Fixed,
    /// Uniform on [1 - rel, 1 + rel], 0 <= rel < 1: mean 1, std rel / sqrt(3).
    Uniform { rel: f64 },
    /// Normal with mean 1 and standard deviation rel_std, truncated below at min_factor
    /// (0 < min_factor < 1) to keep the factor positive (drawn by rejection). For
    /// rel_std <= 0.3 and min_factor = 0.01 the truncation is beyond 3.3 sigma and shifts the
    /// mean by < 2e-3 rel_std; [`Distribution::mean`] and [`Distribution::std`] give the exact
    /// moments of the truncated law.
    Normal { rel_std: f64, min_factor: f64 },
}

impl Distribution {
    /// Normal(1, rel_std^2) truncated below at 0.01.
    pub fn normal(rel_std: f64) -> Distribution {
        Distribution::Normal {
            rel_std,
            min_factor: 0.01,
        }
    }

    /// Uniform on [1 - rel, 1 + rel].
    pub fn uniform(rel: f64) -> Distribution {
        Distribution::Uniform { rel }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParameterError> {
        match *self {
            Distribution::Fixed => Ok(()),
            Distribution::Uniform { rel } => check(
                "uniform rel",
                rel,
                (0.0..1.0).contains(&rel),
                "must be in [0, 1) so that factors stay positive",
            ),
            Distribution::Normal {
                rel_std,
                min_factor,
            } => {
                check(
                    "normal rel_std",
                    rel_std,
                    rel_std >= 0.0,
                    "must be non-negative and finite",
                )?;
                check(
                    "normal min_factor",
                    min_factor,
                    min_factor > 0.0 && min_factor < 1.0,
                    "must be in (0, 1)",
                )
            }
        }
    }

    /// Exact mean of the factor (truncated-normal moments: Johnson, Kotz & Balakrishnan,
    /// *Continuous Univariate Distributions* vol. 1, 2nd ed., eq. 13.134).
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Fixed | Distribution::Uniform { .. } => 1.0,
            Distribution::Normal {
                rel_std,
                min_factor,
            } => {
                if rel_std == 0.0 {
                    return 1.0;
                }
                let (_, lambda) = truncation(rel_std, min_factor);
                1.0 + rel_std * lambda
            }
        }
    }

    /// Exact standard deviation of the factor.
    pub fn std(&self) -> f64 {
        match *self {
            Distribution::Fixed => 0.0,
            Distribution::Uniform { rel } => rel / 3f64.sqrt(),
            Distribution::Normal {
                rel_std,
                min_factor,
            } => {
                if rel_std == 0.0 {
                    return 0.0;
                }
                let (alpha, lambda) = truncation(rel_std, min_factor);
                rel_std * (1.0 + alpha * lambda - lambda * lambda).max(0.0).sqrt()
            }
        }
    }

    fn draw(&self, rng: &mut ChaCha20Rng) -> f64 {
        match *self {
            Distribution::Fixed => 1.0,
            Distribution::Uniform { rel } => 1.0 + rel * symmetric_unit(rng),
            Distribution::Normal {
                rel_std,
                min_factor,
            } => {
                // acceptance probability >= 1/2 since min_factor < 1
                for _ in 0..10_000 {
                    let f = 1.0 + rel_std * normal(rng);
                    if f >= min_factor {
                        return f;
                    }
                }
                min_factor
            }
        }
    }
}

/// alpha = (min - 1) / sigma and the inverse Mills ratio lambda = phi(alpha) / (1 - Phi(alpha)).
fn truncation(rel_std: f64, min_factor: f64) -> (f64, f64) {
    let alpha = (min_factor - 1.0) / rel_std;
    let pdf = (-0.5 * alpha * alpha).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let tail = 0.5 * erfc(alpha / std::f64::consts::SQRT_2); // 1 - Phi(alpha)
    (alpha, pdf / tail)
}

/// Complementary error function, relative error < 1.2e-7 (Press et al., *Numerical Recipes*,
/// 3rd ed., sec. 6.2, Chebyshev fit `erfccheb`'s predecessor `erfcc`).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// One factor for the whole building, or one per story.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scope {
    /// One independent factor per story (floor 1 first).
    #[default]
    PerStory,
    /// One factor applied to every story.
    Global,
}

/// How one kind of parameter is perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Perturbation {
    /// The factor's distribution.
    pub distribution: Distribution,
    /// Per story or global.
    pub scope: Scope,
}

impl Perturbation {
    /// A perturbation with the given distribution and scope.
    pub fn new(distribution: Distribution, scope: Scope) -> Perturbation {
        Perturbation {
            distribution,
            scope,
        }
    }
}

/// What to perturb. Masses and stiffnesses: factors on the story masses m_j and inter-story
/// stiffnesses k_j. Damping: factors on the damping (story dampers c_j per story, or the whole
/// damping matrix / all modal ratios when global); the default perturbs nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParameterSpec {
    pub mass: Perturbation,
    pub stiffness: Perturbation,
    pub damping: Perturbation,
}

impl ParameterSpec {
    /// Checks every distribution.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.mass.distribution.validate()?;
        self.stiffness.distribution.validate()?;
        self.damping.distribution.validate()
    }
}

/// One parameter sample: factors (nominal 1), floor / story 1 first.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSample {
    /// The sample's index in its sampler's sequence.
    pub index: u64,
    /// Factors on the floor masses.
    pub mass_factors: Vec<f64>,
    /// Factors on the story stiffnesses.
    pub stiffness_factors: Vec<f64>,
    /// Factors on the story damping (all equal under [`Scope::Global`]).
    pub damping_factors: Vec<f64>,
}

impl ParameterSample {
    /// The damping factor as one number: the common value under [`Scope::Global`] (the mean of
    /// the per-story factors otherwise); 1 for an empty building.
    pub fn damping_factor(&self) -> f64 {
        if self.damping_factors.is_empty() {
            1.0
        } else if self
            .damping_factors
            .iter()
            .all(|v| *v == self.damping_factors[0])
        {
            self.damping_factors[0]
        } else {
            self.damping_factors.iter().sum::<f64>() / self.damping_factors.len() as f64
        }
    }

    /// Element-wise product of nominal values with `factors`; None on a length mismatch.
    pub fn apply(nominal: &[f64], factors: &[f64]) -> Option<Vec<f64>> {
        (nominal.len() == factors.len())
            .then(|| nominal.iter().zip(factors).map(|(v, f)| v * f).collect())
    }
}

/// Seeded sampler of [`ParameterSample`]s. Sample i is a function of (seed, i, nfloors, spec)
/// only: [`ParameterSampler::sample_at`] can be called from any thread in any order (e.g. with
/// rayon: `(0..n).into_par_iter().map(|i| sampler.sample_at(nfloors, i))`) and gives what the
/// sequential [`ParameterSampler::sample`] and [`ParameterSampler::samples`] give.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSampler {
    spec: ParameterSpec,
    seed: u64,
    next: u64,
}

impl ParameterSampler {
    /// A sampler; errors on an invalid distribution.
    pub fn new(spec: ParameterSpec, seed: u64) -> Result<ParameterSampler, ParameterError> {
        spec.validate()?;
        Ok(ParameterSampler {
            spec,
            seed,
            next: 0,
        })
    }

    /// The spec.
    pub fn spec(&self) -> &ParameterSpec {
        &self.spec
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The next sample of the sequence (index 0, 1, 2, ...).
    pub fn sample(&mut self, nfloors: usize) -> ParameterSample {
        let s = self.sample_at(nfloors, self.next);
        self.next += 1;
        s
    }

    /// Sample number `index`, independent of any other call.
    pub fn sample_at(&self, nfloors: usize, index: u64) -> ParameterSample {
        let mut rng = stream(self.seed, domain::PARAMETERS, index);
        let mut draw = |p: &Perturbation| -> Vec<f64> {
            match p.scope {
                Scope::Global => vec![p.distribution.draw(&mut rng); nfloors],
                Scope::PerStory => (0..nfloors)
                    .map(|_| p.distribution.draw(&mut rng))
                    .collect(),
            }
        };
        let mass_factors = draw(&self.spec.mass);
        let stiffness_factors = draw(&self.spec.stiffness);
        let damping_factors = draw(&self.spec.damping);
        ParameterSample {
            index,
            mass_factors,
            stiffness_factors,
            damping_factors,
        }
    }

    /// Samples 0..n as an iterator (does not advance [`ParameterSampler::sample`]'s sequence).
    pub fn samples(&self, nfloors: usize, n: u64) -> Samples<'_> {
        Samples {
            sampler: self,
            nfloors,
            next: 0,
            end: n,
        }
    }
}

/// Iterator over samples of a [`ParameterSampler`].
#[derive(Debug, Clone)]
pub struct Samples<'a> {
    sampler: &'a ParameterSampler,
    nfloors: usize,
    next: u64,
    end: u64,
}

impl Iterator for Samples<'_> {
    type Item = ParameterSample;
    fn next(&mut self) -> Option<ParameterSample> {
        if self.next >= self.end {
            return None;
        }
        let s = self.sampler.sample_at(self.nfloors, self.next);
        self.next += 1;
        Some(s)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let r = (self.end - self.next) as usize;
        (r, Some(r))
    }
}

impl ExactSizeIterator for Samples<'_> {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_reference_values() {
        // erfc(0) = 1, erfc(1) = 0.157299207050285, erfc(-0.5) = 1.520499877813047
        for (x, want) in [
            (0.0, 1.0),
            (1.0, 0.157_299_207_050_285),
            (-0.5, 1.520_499_877_813_047),
            (2.5, 4.069_520_174_449_59e-4),
        ] {
            assert!((erfc(x) - want).abs() <= 1.2e-7 * want, "erfc({x})");
        }
    }
}

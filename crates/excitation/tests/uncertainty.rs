//! Unmodelled-dynamics inputs, sensor noise and parameter samples.

use plumb_excitation::spectral::periodogram;
use plumb_excitation::stochastic::TimeGrid;
use plumb_excitation::uncertainty::{
    sensor_noise, sensor_noise_std_from_psd, unmodelled_sine, Distribution, Interpolation,
    ParameterSampler, ParameterSpec, Perturbation, Scope, UnmodelledInput,
};

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

#[test]
fn seed_paper_unmodelled_input() {
    let grid = TimeGrid::new(0.01, 10.0).unwrap();
    let f = UnmodelledInput::seed_paper().sample(grid).unwrap();
    for (k, v) in f.iter().enumerate() {
        let t = k as f64 * 0.01;
        assert!((v - 0.02 * (10.0 * t).sin()).abs() < 1e-16);
    }
    assert_eq!(UnmodelledInput::seed_paper().bound(), 0.02);
    let g = unmodelled_sine(0.5, 3.0, 1.0, &[0.0, 1.0]);
    assert!((g[0] - 0.5 * 1.0f64.sin()).abs() < 1e-16);
    assert!((g[1] - 0.5 * 4.0f64.sin()).abs() < 1e-16);
}

#[test]
fn held_random_input_is_bounded_held_and_reproducible() {
    let grid = TimeGrid::new(0.01, 2000.0).unwrap();
    let beta = 0.02;
    let tau = 0.5;
    let make = |interpolation, seed| UnmodelledInput::HeldRandom {
        beta,
        correlation_time: tau,
        interpolation,
        seed,
    };
    let held = make(Interpolation::Hold, 5);
    let f = held.sample(grid).unwrap();
    assert!(f.iter().all(|v| v.abs() <= beta));
    // constant over each interval of tau (50 samples)
    for j in 0..100 {
        let block = &f[j * 50..(j + 1) * 50];
        assert!(block.iter().all(|v| *v == block[0]), "block {j}");
    }
    // knot values are uniform on [-beta, beta]: mean 0, variance beta^2 / 3
    let knots: Vec<f64> = f.iter().step_by(50).copied().collect();
    let (m, s) = mean_std(&knots);
    let n = knots.len() as f64;
    let sd = beta / 3f64.sqrt();
    println!(
        "held random: {} knots, mean {m:.2e}, std {s:.5} (uniform: {sd:.5})",
        knots.len()
    );
    assert!(m.abs() < 4.0 * sd / n.sqrt());
    assert!((s / sd - 1.0).abs() < 0.05);
    assert_eq!(held.sample(grid).unwrap(), f);
    let other = make(Interpolation::Hold, 6);
    assert_ne!(other.sample(grid).unwrap(), f);
    // linear interpolation passes through the same knots and stays within the bound
    let lin = make(Interpolation::Linear, 5);
    let g = lin.sample(grid).unwrap();
    assert!(g.iter().all(|v| v.abs() <= beta));
    for j in 0..100 {
        assert!((g[j * 50] - f[j * 50]).abs() < 1e-15);
        // midpoint is the average of the two knots
        assert!((g[j * 50 + 25] - 0.5 * (f[j * 50] + f[(j + 1) * 50])).abs() < 1e-15);
    }
}

#[test]
fn multisine_is_bounded_by_beta_and_band_limited() {
    let grid = TimeGrid::with_len(0.01, 8192).unwrap();
    let make = |components, seed| UnmodelledInput::MultiSine {
        beta: 0.02,
        omega_min: 5.0,
        omega_max: 15.0,
        components,
        seed,
    };
    let ms = make(20, 3);
    let f = ms.sample(grid).unwrap();
    let peak = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((peak - 0.02).abs() < 1e-15);
    assert_eq!(ms.sample(grid).unwrap(), f);
    assert_ne!(make(20, 4).sample(grid).unwrap(), f);
    // power inside [4, 16] rad/s (leakage margin) is most of the total
    let p = periodogram(&f, 0.01).unwrap();
    let total: f64 = p.two_sided.iter().sum();
    let (inside, nb) = p.band_mean(4.0, 16.0);
    let frac = inside * nb as f64 / total;
    println!("multisine: {:.4} of the power in 4-16 rad/s", frac);
    assert!(frac > 0.99);
    assert!(make(0, 3).validate().is_err());
}

#[test]
fn sensor_noise_channels() {
    let std = [0.01, 0.5, 2.0];
    let n = 40_000;
    let v = sensor_noise(&std, n, 77).unwrap();
    assert_eq!(v.len(), 3);
    for (c, ch) in v.iter().enumerate() {
        assert_eq!(ch.len(), n);
        let (m, s) = mean_std(ch);
        println!("sensor {c}: mean {m:.2e}, std {s:.5} (target {})", std[c]);
        assert!(m.abs() < 4.0 * std[c] / (n as f64).sqrt());
        assert!((s / std[c] - 1.0).abs() < 0.02);
    }
    // independent channels: correlation ~ 1/sqrt(n)
    let corr =
        v[0].iter().zip(&v[1]).map(|(a, b)| a * b).sum::<f64>() / (n as f64 * std[0] * std[1]);
    assert!(corr.abs() < 4.0 / (n as f64).sqrt(), "corr {corr}");
    // channel c is the same whether or not other sensors exist; reproducible; seed matters
    let w = sensor_noise(&[0.01, 0.5], n, 77).unwrap();
    assert_eq!(w[1], v[1]);
    assert_eq!(sensor_noise(&std, n, 77).unwrap(), v);
    assert_ne!(sensor_noise(&std, n, 78).unwrap()[0], v[0]);
    assert!(sensor_noise(&[-1.0], 10, 1).is_err());
    let s = sensor_noise_std_from_psd(1.0 / std::f64::consts::TAU, 0.01).unwrap();
    assert!((s - 10.0).abs() < 1e-12);
}

fn spec(dist: Distribution, scope: Scope) -> ParameterSpec {
    ParameterSpec {
        mass: Perturbation::new(dist, scope),
        stiffness: Perturbation::new(dist, scope),
        damping: Perturbation::new(dist, Scope::Global),
    }
}

#[test]
fn parameter_sample_moments() {
    let nfloors = 5;
    let n = 4000;
    for dist in [
        Distribution::uniform(0.1),
        Distribution::normal(0.05),
        // heavy truncation: the exact truncated-normal moments are used as the target
        Distribution::Normal {
            rel_std: 0.8,
            min_factor: 0.2,
        },
    ] {
        let sampler = ParameterSampler::new(spec(dist, Scope::PerStory), 2024).unwrap();
        let samples: Vec<_> = sampler.samples(nfloors, n).collect();
        assert_eq!(samples.len(), n as usize);
        let (mean_t, std_t) = (dist.mean(), dist.std());
        for story in 0..nfloors {
            for (what, x) in [
                (
                    "mass",
                    samples
                        .iter()
                        .map(|s| s.mass_factors[story])
                        .collect::<Vec<_>>(),
                ),
                (
                    "stiffness",
                    samples.iter().map(|s| s.stiffness_factors[story]).collect(),
                ),
            ] {
                let (m, s) = mean_std(&x);
                if story == 0 {
                    println!("{dist:?} {what}: mean {m:.5} (exact {mean_t:.5}), std {s:.5} (exact {std_t:.5})");
                }
                assert!(
                    (m - mean_t).abs() < 4.0 * std_t / (n as f64).sqrt(),
                    "{dist:?} {what} mean {m}"
                );
                assert!((s / std_t - 1.0).abs() < 0.06, "{dist:?} {what} std {s}");
                assert!(x.iter().all(|v| *v > 0.0));
            }
        }
        // stories are independent: correlation of stories 1 and 2
        let a: Vec<f64> = samples.iter().map(|s| s.mass_factors[0] - mean_t).collect();
        let b: Vec<f64> = samples.iter().map(|s| s.mass_factors[1] - mean_t).collect();
        let corr = a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() / (n as f64 * std_t * std_t);
        assert!(corr.abs() < 4.0 / (n as f64).sqrt(), "corr {corr}");
        // global damping: one value per sample
        for s in &samples {
            assert!(s.damping_factors.iter().all(|v| *v == s.damping_factors[0]));
            assert_eq!(s.damping_factor(), s.damping_factors[0]);
        }
    }
    // uniform bounds
    let sampler =
        ParameterSampler::new(spec(Distribution::uniform(0.1), Scope::Global), 1).unwrap();
    for s in sampler.samples(3, 500) {
        assert!(s.mass_factors.iter().all(|v| (0.9..=1.1).contains(v)));
        assert!(s.mass_factors.iter().all(|v| *v == s.mass_factors[0]));
    }
    // the default spec perturbs nothing
    let s = ParameterSampler::new(ParameterSpec::default(), 1)
        .unwrap()
        .sample_at(4, 9);
    assert_eq!(s.mass_factors, vec![1.0; 4]);
    assert_eq!(s.stiffness_factors, vec![1.0; 4]);
    assert_eq!(s.damping_factor(), 1.0);
}

#[test]
fn parameter_samples_depend_only_on_seed_and_index() {
    let sp = spec(Distribution::normal(0.1), Scope::PerStory);
    let mut seq = ParameterSampler::new(sp, 99).unwrap();
    let first: Vec<_> = (0..50).map(|_| seq.sample(5)).collect();
    let sampler = ParameterSampler::new(sp, 99).unwrap();
    let iter: Vec<_> = sampler.samples(5, 50).collect();
    assert_eq!(first, iter);
    // drawn on 4 threads, in reverse order: the same samples
    let sampler = std::sync::Arc::new(sampler);
    let handles: Vec<_> = (0..4u64)
        .map(|t| {
            let s = sampler.clone();
            std::thread::spawn(move || {
                (0..50u64)
                    .rev()
                    .filter(|i| i % 4 == t)
                    .map(|i| s.sample_at(5, i))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let mut par: Vec<_> = handles
        .into_iter()
        .flat_map(|h| h.join().unwrap())
        .collect();
    par.sort_by_key(|s| s.index);
    assert_eq!(par, first);
    for (i, s) in first.iter().enumerate() {
        assert_eq!(s.index, i as u64);
    }
    // different indices and different seeds differ
    assert_ne!(first[0].mass_factors, first[1].mass_factors);
    let other = ParameterSampler::new(sp, 100).unwrap();
    assert_ne!(other.sample_at(5, 0), first[0]);
    // apply
    let m = plumb_excitation::uncertainty::ParameterSample::apply(&[2.0, 3.0], &[0.5, 2.0]);
    assert_eq!(m, Some(vec![1.0, 6.0]));
    assert_eq!(
        plumb_excitation::uncertainty::ParameterSample::apply(&[2.0], &[0.5, 2.0]),
        None
    );
}

#[test]
fn invalid_distributions_are_refused() {
    for d in [
        Distribution::uniform(1.0),
        Distribution::uniform(-0.1),
        Distribution::uniform(f64::NAN),
        Distribution::normal(-0.1),
        Distribution::Normal {
            rel_std: 0.1,
            min_factor: 0.0,
        },
        Distribution::Normal {
            rel_std: 0.1,
            min_factor: 1.0,
        },
    ] {
        assert!(
            ParameterSampler::new(spec(d, Scope::PerStory), 1).is_err(),
            "{d:?}"
        );
    }
}

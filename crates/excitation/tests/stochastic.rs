//! Stochastic generators against their target spectra (two-sided PSD, (m/s^2)^2 s/rad).

use plumb_excitation::spectral::{periodogram, welch, Psd, Window};
use plumb_excitation::stochastic::{
    band_limited_white_noise, clough_penzien, clough_penzien_with, harmonic, kanai_tajimi,
    kanai_tajimi_with, BandLimited, CloughPenzien, Envelope, FilteredNoiseOptions, InitialState,
    Integration, KanaiTajimi, Spectrum, Sweep, SweptSine, TimeGrid,
};
use plumb_excitation::Record;

const TOL: f64 = 0.15; // band-averaged PSD tolerance

/// Sum over aliases: the spectrum of the exactly sampled continuous process.
fn aliased(s: &dyn Spectrum, omega: f64, dt: f64) -> f64 {
    let ws = std::f64::consts::TAU / dt;
    (-30..=30).map(|m| s.psd(omega + m as f64 * ws)).sum()
}

/// Average Welch estimate over realisations.
fn ensemble_psd(records: &[Record], segment: usize) -> Psd {
    let est: Vec<Psd> = records
        .iter()
        .map(|r| welch(&r.accel_mps2, r.dt, segment, segment / 2, Window::Hann).unwrap())
        .collect();
    Psd::average(&est).unwrap()
}

/// Worst relative error of band means of `est` against `target` over `bands`.
fn band_errors(est: &Psd, target: &dyn Fn(f64) -> f64, bands: &[(f64, f64)], label: &str) -> f64 {
    let mut worst = 0.0f64;
    for &(lo, hi) in bands {
        let (m, nbins) = est.band_mean(lo, hi);
        assert!(nbins >= 2, "{label}: band {lo}-{hi} has {nbins} bins");
        let t: f64 = est
            .omega_rad_s
            .iter()
            .filter(|w| **w >= lo && **w <= hi)
            .map(|w| target(*w))
            .sum::<f64>()
            / nbins as f64;
        let e = (m - t).abs() / t;
        println!("{label}: band {lo:>5.1}-{hi:>5.1} rad/s: estimate {m:.4e}, target {t:.4e}, error {:.2} %", 100.0 * e);
        worst = worst.max(e);
    }
    println!(
        "{label}: worst band error {:.2} % ({} segments)",
        100.0 * worst,
        est.segments
    );
    worst
}

const KT_BANDS: [(f64, f64); 8] = [
    (1.0, 5.0),
    (5.0, 10.0),
    (10.0, 15.0),
    (15.0, 20.0),
    (20.0, 30.0),
    (30.0, 50.0),
    (50.0, 80.0),
    (80.0, 150.0),
];

fn kt() -> KanaiTajimi {
    KanaiTajimi::firm_soil(0.01)
}

#[test]
fn kanai_tajimi_exact_matches_its_psd() {
    let grid = TimeGrid::with_len(0.01, 4096).unwrap();
    let opts = FilteredNoiseOptions::default();
    let recs: Vec<Record> = (0..60)
        .map(|s| kanai_tajimi_with(&kt(), grid, &opts, 1000 + s).unwrap())
        .collect();
    let est = ensemble_psd(&recs, 512);
    let k = kt();
    let worst = band_errors(&est, &|w| aliased(&k, w, 0.01), &KT_BANDS, "KT exact");
    assert!(worst < TOL, "worst band error {worst}");
    // sample variance against the closed form pi S0 wg (1 + 4 zg^2) / (2 zg)
    let n: f64 = recs.iter().map(|r| r.len() as f64).sum();
    let var = recs
        .iter()
        .flat_map(|r| r.accel_mps2.iter())
        .map(|a| a * a)
        .sum::<f64>()
        / n;
    println!(
        "KT exact: sample variance {var:.5}, closed form {:.5}",
        k.variance()
    );
    assert!((var / k.variance() - 1.0).abs() < 0.05);
}

/// At a coarse step (Nyquist 63 rad/s) the exact scheme follows the *aliased* spectrum, as the
/// samples of the continuous process must; the unaliased S(omega) is off near Nyquist.
#[test]
fn kanai_tajimi_exact_at_coarse_step_follows_the_aliased_spectrum() {
    let dt = 0.05;
    let grid = TimeGrid::with_len(dt, 2048).unwrap();
    let recs: Vec<Record> = (0..60)
        .map(|s| kanai_tajimi(&kt(), grid, 6000 + s).unwrap())
        .collect();
    let est = ensemble_psd(&recs, 256);
    let k = kt();
    let bands = [
        (2.0, 10.0),
        (10.0, 20.0),
        (20.0, 35.0),
        (35.0, 50.0),
        (50.0, 62.0),
    ];
    let worst = band_errors(&est, &|w| aliased(&k, w, dt), &bands, "KT exact dt=0.05");
    assert!(worst < TOL);
    let (m, _) = est.band_mean(50.0, 62.0);
    let (plain, nb) = (
        est.omega_rad_s
            .iter()
            .filter(|w| **w >= 50.0 && **w <= 62.0)
            .map(|w| k.psd(*w))
            .sum::<f64>(),
        est.band_mean(50.0, 62.0).1,
    );
    let plain = plain / nb as f64;
    println!("KT exact dt=0.05: 50-62 rad/s estimate {m:.3e}, unaliased S {plain:.3e}");
    assert!(m / plain > 1.3, "aliasing visible near Nyquist");
}

#[test]
fn kanai_tajimi_fine_step_matches_its_psd() {
    let grid = TimeGrid::with_len(0.01, 4096).unwrap();
    let opts =
        FilteredNoiseOptions::default().with_integration(Integration::FineStep { substeps: 10 });
    let recs: Vec<Record> = (0..60)
        .map(|s| kanai_tajimi_with(&kt(), grid, &opts, 2000 + s).unwrap())
        .collect();
    let est = ensemble_psd(&recs, 512);
    let k = kt();
    let worst = band_errors(&est, &|w| aliased(&k, w, 0.01), &KT_BANDS, "KT fine-step");
    assert!(worst < TOL, "worst band error {worst}");
}

#[test]
fn clough_penzien_exact_and_fine_step_match_its_psd() {
    let cp = CloughPenzien::firm_soil(0.01);
    let grid = TimeGrid::with_len(0.01, 8192).unwrap();
    let bands = [
        (0.6, 1.5),
        (1.5, 3.0),
        (3.0, 6.0),
        (6.0, 12.0),
        (12.0, 20.0),
        (20.0, 35.0),
        (35.0, 60.0),
        (60.0, 120.0),
    ];
    for (label, integration, seed0) in [
        ("CP exact", Integration::Exact, 3000),
        ("CP fine-step", Integration::FineStep { substeps: 10 }, 4000),
    ] {
        let opts = FilteredNoiseOptions::default().with_integration(integration);
        let recs: Vec<Record> = (0..50)
            .map(|s| clough_penzien_with(&cp, grid, &opts, seed0 + s).unwrap())
            .collect();
        // long segments (d_omega = 0.15 rad/s): the steep omega^4 rise below wf would otherwise
        // be smoothed by the window's main lobe (a 10-16 % bias below 3 rad/s with 1024)
        let est = ensemble_psd(&recs, 4096);
        let worst = band_errors(&est, &|w| aliased(&cp, w, 0.01), &bands, label);
        assert!(worst < TOL, "{label}: worst band error {worst}");
    }
}

/// integral_{-inf}^{inf} S, by Simpson's rule on omega = w0 tan(theta).
fn integral(s: &dyn Spectrum, w0: f64) -> f64 {
    let n = 200_000;
    let h = std::f64::consts::FRAC_PI_2 / n as f64;
    let f = |th: f64| {
        if th >= std::f64::consts::FRAC_PI_2 {
            // S ~ c / omega^2: S w0 sec^2 -> limit, use the last interior value
            0.0
        } else {
            let c = th.cos();
            s.psd(w0 * th.tan()) * w0 / (c * c)
        }
    };
    let mut acc = f(0.0) + f(std::f64::consts::FRAC_PI_2 - 1e-12);
    for i in 1..n {
        acc += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    2.0 * acc * h / 3.0
}

#[test]
fn variances_agree_with_the_integral_of_the_psd() {
    let k = kt();
    let num = integral(&k, k.omega_g);
    println!(
        "KT variance: closed form {:.8}, integral of PSD {:.8}",
        k.variance(),
        num
    );
    assert!((num / k.variance() - 1.0).abs() < 1e-4);
    let cp = CloughPenzien::firm_soil(0.01);
    let lyap = cp.variance().unwrap();
    let num = integral(&cp, cp.omega_g);
    println!("CP variance: Lyapunov {lyap:.8}, integral of PSD {num:.8}");
    assert!((num / lyap - 1.0).abs() < 1e-4);
    // s0_for_std inverts variance
    let s0 = KanaiTajimi::s0_for_std(15.6, 0.6, 1.5);
    assert!((KanaiTajimi::firm_soil(s0).variance().sqrt() - 1.5).abs() < 1e-12);
}

#[test]
fn band_limited_white_noise_matches_its_psd() {
    let band = BandLimited {
        s0: 0.02,
        omega_lo: 5.0,
        omega_hi: 40.0,
    };
    let grid = TimeGrid::with_len(0.01, 4096).unwrap();
    let recs: Vec<Record> = (0..60)
        .map(|s| band_limited_white_noise(&band, grid, 5000 + s).unwrap())
        .collect();
    let est = ensemble_psd(&recs, 512);
    let inside = [(7.0, 12.0), (12.0, 20.0), (20.0, 30.0), (30.0, 38.0)];
    let worst = band_errors(&est, &|w| band.psd(w), &inside, "band-limited");
    assert!(worst < TOL);
    // outside the band (away from the edges' leakage) the estimate is small
    for (lo, hi) in [(0.0, 2.5), (45.0, 300.0)] {
        let (m, _) = est.band_mean(lo, hi);
        println!(
            "band-limited: out-of-band {lo}-{hi} rad/s mean {:.2e} of S0",
            m / band.s0
        );
        assert!(m < 0.01 * band.s0, "out of band {lo}-{hi}: {m}");
    }
    let var: f64 = recs
        .iter()
        .flat_map(|r| r.accel_mps2.iter())
        .map(|a| a * a)
        .sum::<f64>()
        / (60.0 * 4096.0);
    println!(
        "band-limited: variance {var:.4}, target {:.4}",
        band.variance()
    );
    assert!((var / band.variance() - 1.0).abs() < 0.05);
    // bands above the Nyquist frequency, or narrower than the grid, are refused
    let bad = BandLimited {
        omega_hi: 400.0,
        ..band
    };
    assert!(band_limited_white_noise(&bad, grid, 1).is_err());
}

#[test]
fn same_seed_same_signal_different_seed_different_signal() {
    let grid = TimeGrid::new(0.01, 20.0).unwrap();
    let cp = CloughPenzien::firm_soil(0.01);
    for opts in [
        FilteredNoiseOptions::default(),
        FilteredNoiseOptions::default()
            .with_integration(Integration::FineStep { substeps: 5 })
            .with_initial(InitialState::Rest)
            .with_envelope(Envelope::Jennings {
                t1: 2.0,
                t2: 10.0,
                c: 0.3,
            }),
    ] {
        let a = clough_penzien_with(&cp, grid, &opts, 42).unwrap();
        let b = clough_penzien_with(&cp, grid, &opts, 42).unwrap();
        let c = clough_penzien_with(&cp, grid, &opts, 43).unwrap();
        assert_eq!(a.accel_mps2, b.accel_mps2);
        assert_ne!(a.accel_mps2, c.accel_mps2);
        assert_eq!(a.len(), 2001);
    }
    let k1 = kanai_tajimi(&kt(), grid, 7).unwrap();
    let k2 = kanai_tajimi(&kt(), grid, 7).unwrap();
    assert_eq!(k1, k2);
    let band = BandLimited {
        s0: 1.0,
        omega_lo: 1.0,
        omega_hi: 30.0,
    };
    let b1 = band_limited_white_noise(&band, grid, 9).unwrap();
    let b2 = band_limited_white_noise(&band, grid, 9).unwrap();
    let b3 = band_limited_white_noise(&band, grid, 10).unwrap();
    assert_eq!(b1, b2);
    assert_ne!(b1, b3);
    // rest start is zero at t = 0; stationary start is not
    let rest = FilteredNoiseOptions::default().with_initial(InitialState::Rest);
    assert_eq!(
        kanai_tajimi_with(&kt(), grid, &rest, 1).unwrap().accel_mps2[0],
        0.0
    );
    assert_ne!(k1.accel_mps2[0], 0.0);
}

#[test]
fn filtered_noise_without_options_takes_the_documented_defaults() {
    let grid = TimeGrid::new(0.01, 5.0).unwrap();
    // exact integration, a stationary start, no envelope
    let documented = FilteredNoiseOptions::default()
        .with_integration(Integration::Exact)
        .with_initial(InitialState::Stationary)
        .with_envelope(Envelope::None);
    let k = kanai_tajimi(&kt(), grid, 3).unwrap();
    assert_eq!(
        k,
        kanai_tajimi_with(&kt(), grid, &Default::default(), 3).unwrap()
    );
    assert_eq!(k, kanai_tajimi_with(&kt(), grid, &documented, 3).unwrap());
    let cp = CloughPenzien::firm_soil(0.01);
    let c = clough_penzien(&cp, grid, 3).unwrap();
    assert_eq!(
        c,
        clough_penzien_with(&cp, grid, &Default::default(), 3).unwrap()
    );
    assert_eq!(c, clough_penzien_with(&cp, grid, &documented, 3).unwrap());
    // the option is read: a rest start differs from the stationary one
    let rest = FilteredNoiseOptions::default().with_initial(InitialState::Rest);
    assert_ne!(c, clough_penzien_with(&cp, grid, &rest, 3).unwrap());
}

#[test]
fn envelopes() {
    let j = Envelope::Jennings {
        t1: 2.0,
        t2: 10.0,
        c: 0.5,
    };
    assert_eq!(j.value(1.0), 0.25);
    assert_eq!(j.value(5.0), 1.0);
    assert!((j.value(12.0) - (-1.0f64).exp()).abs() < 1e-15);
    let sh = Envelope::saragoni_hart_boore(0.2, 0.05, 20.0).unwrap();
    assert!((sh.value(4.0) - 1.0).abs() < 1e-12, "peak at eps tn");
    assert!((sh.value(20.0) - 0.05).abs() < 1e-12, "eta at tn");
    assert!(sh.value(3.9) < 1.0 && sh.value(4.1) < 1.0);
    assert_eq!(sh.value(0.0), 0.0);
    assert!(Envelope::Jennings {
        t1: 3.0,
        t2: 2.0,
        c: 1.0
    }
    .validate()
    .is_err());
    assert!(Envelope::saragoni_hart_boore(1.5, 0.05, 20.0).is_err());
    // the enveloped process is e(t) times the stationary one, sample by sample
    let grid = TimeGrid::new(0.01, 30.0).unwrap();
    let plain = kanai_tajimi(&kt(), grid, 11).unwrap();
    let opts = FilteredNoiseOptions::default().with_envelope(sh);
    let env = kanai_tajimi_with(&kt(), grid, &opts, 11).unwrap();
    for (k, (a, b)) in env.accel_mps2.iter().zip(&plain.accel_mps2).enumerate() {
        assert!((a - sh.value(k as f64 * 0.01) * b).abs() < 1e-14);
    }
    assert_eq!(sh.apply(&plain).unwrap(), env);
}

#[test]
fn harmonic_and_swept_sines() {
    let grid = TimeGrid::new(0.001, 10.0).unwrap();
    let h = harmonic(0.5, 6.0, 0.3, grid).unwrap();
    for (k, a) in h.accel_mps2.iter().enumerate() {
        assert!((a - 0.5 * (6.0 * k as f64 * 0.001 + 0.3).sin()).abs() < 1e-15);
    }
    for sweep in [Sweep::Linear, Sweep::Log] {
        let s = SweptSine {
            amplitude: 1.0,
            omega_start: 2.0,
            omega_end: 40.0,
            sweep,
        };
        let r = s.generate(grid).unwrap();
        let t_total = grid.duration();
        assert!(r.pga() <= 1.0 + 1e-12);
        // the phase's derivative is the instantaneous frequency, from start to end
        assert!((s.omega_at(0.0, t_total) - 2.0).abs() < 1e-12);
        assert!((s.omega_at(t_total, t_total) - 40.0).abs() < 1e-9);
        for t in [0.5, 3.0, 7.7, 9.9] {
            let d = 1e-6;
            let num = (s.phase_at(t + d, t_total) - s.phase_at(t - d, t_total)) / (2.0 * d);
            assert!(
                (num - s.omega_at(t, t_total)).abs() < 1e-5 * num,
                "{sweep:?} t {t}"
            );
        }
        // zero crossings count the total phase: theta(T) / pi
        let crossings = r
            .accel_mps2
            .windows(2)
            .filter(|w| w[0] * w[1] < 0.0)
            .count() as f64;
        let want = s.phase_at(t_total, t_total) / std::f64::consts::PI;
        assert!(
            (crossings - want).abs() <= 1.5,
            "{sweep:?}: {crossings} vs {want}"
        );
        // the log sweep spends equal time per octave: local frequency from crossings at t
        if sweep == Sweep::Log {
            let mid = s.omega_at(5.0, t_total);
            assert!((mid - (2.0f64 * 40.0).sqrt()).abs() < 1e-9);
        }
    }
    assert!(SweptSine {
        amplitude: 1.0,
        omega_start: 0.0,
        omega_end: 10.0,
        sweep: Sweep::Log
    }
    .validate()
    .is_err());
}

#[test]
fn psd_convention_parseval_and_white_noise_level() {
    // a sine of amplitude A has variance A^2 / 2 = integral of S over both sides
    let dt = 0.01;
    let n = 4096;
    let x: Vec<f64> = (0..n)
        .map(|k| 2.0 * (std::f64::consts::TAU * 100.0 / (n as f64 * dt) * k as f64 * dt).sin())
        .collect();
    let p = periodogram(&x, dt).unwrap();
    let dw = p.d_omega();
    // two-sided integral: bins 1..N/2-1 count twice, DC and Nyquist once
    let last = p.two_sided.len() - 1;
    let total: f64 = p
        .two_sided
        .iter()
        .enumerate()
        .map(|(k, s)| {
            if k == 0 || k == last {
                s * dw
            } else {
                2.0 * s * dw
            }
        })
        .sum();
    assert!((total - 2.0).abs() < 1e-9, "Parseval: {total}");
    // one-sided is twice two-sided
    assert_eq!(p.one_sided()[3], 2.0 * p.two_sided[3]);
    // a held white sequence of variance s^2 has S = s^2 dt / (2 pi): use unit-variance KT?
    // -> use the band-limited generator with the full band instead
    let band = BandLimited {
        s0: 0.5,
        omega_lo: 0.0,
        omega_hi: std::f64::consts::PI / dt,
    };
    let grid = TimeGrid::with_len(dt, n).unwrap();
    let recs: Vec<Record> = (0..20)
        .map(|s| band_limited_white_noise(&band, grid, s).unwrap())
        .collect();
    let est = ensemble_psd(&recs, 256);
    let (m, _) = est.band_mean(10.0, 300.0);
    assert!((m / 0.5 - 1.0).abs() < 0.05, "white level {m}");
    // full-band noise is white: sample variance 2 pi S0 / dt
    let var: f64 = recs
        .iter()
        .flat_map(|r| r.accel_mps2.iter())
        .map(|a| a * a)
        .sum::<f64>()
        / (20.0 * n as f64);
    let want = std::f64::consts::TAU * 0.5 / dt;
    assert!((var / want - 1.0).abs() < 0.03, "{var} vs {want}");
}

#[test]
fn invalid_parameters_are_errors_not_panics() {
    let grid = TimeGrid::new(0.01, 1.0).unwrap();
    let bad = KanaiTajimi {
        omega_g: -1.0,
        zeta_g: 0.6,
        s0: 1.0,
    };
    assert!(kanai_tajimi(&bad, grid, 1).is_err());
    let bad = CloughPenzien {
        zeta_f: f64::NAN,
        ..CloughPenzien::firm_soil(1.0)
    };
    assert!(clough_penzien(&bad, grid, 1).is_err());
    let opts =
        FilteredNoiseOptions::default().with_integration(Integration::FineStep { substeps: 0 });
    assert!(kanai_tajimi_with(&kt(), grid, &opts, 1).is_err());
    assert!(TimeGrid::new(0.0, 1.0).is_err());
    assert!(TimeGrid::new(0.01, -1.0).is_err());
    assert!(TimeGrid::with_len(0.01, 0).is_err());
    // an unstable fine-step (h wg >> 1) reports instead of returning NaN
    let coarse = TimeGrid::new(0.5, 2000.0).unwrap();
    let opts =
        FilteredNoiseOptions::default().with_integration(Integration::FineStep { substeps: 1 });
    let stiff = KanaiTajimi {
        omega_g: 100.0,
        zeta_g: 0.6,
        s0: 1.0,
    };
    assert!(kanai_tajimi_with(&stiff, coarse, &opts, 1).is_err());
}

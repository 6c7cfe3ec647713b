//! The response-spectrum recursion against closed forms (step, ramp, harmonic steady state),
//! against an independent Newmark average-acceleration integration at a fine step, and its
//! exactness under sub-stepping.

use std::f64::consts::TAU;

use plumb_excitation::spectrum::{
    pseudo_spectral_acceleration, response_spectrum, response_spectrum_with, sdof_response,
    sdof_response_with, NigamJennings, SpectrumOptions,
};
use plumb_excitation::{default_record, Record};

/// Readings at the record's samples only, damping ratio `zeta`.
fn opts(zeta: f64) -> SpectrumOptions {
    let mut opts = SpectrumOptions::default();
    opts.damping_ratio = zeta;
    opts.max_step_over_period = None;
    opts
}

/// Sub-steps no longer than `fraction` of the period, damping ratio 0.05.
fn sub_stepped(fraction: f64) -> SpectrumOptions {
    let mut opts = opts(0.05);
    opts.max_step_over_period = Some(fraction);
    opts
}

/// u(t) from rest under a_g = a0 (constant from t = 0): the step response.
fn step_response(a0: f64, w: f64, z: f64, t: f64) -> f64 {
    let s = (1.0 - z * z).sqrt();
    let wd = w * s;
    -(a0 / (w * w)) * (1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / s * (wd * t).sin()))
}

/// u(t) from rest under a_g = c t: the ramp response.
fn ramp_response(c: f64, w: f64, z: f64, t: f64) -> f64 {
    let wd = w * (1.0 - z * z).sqrt();
    let a = -2.0 * z * c / (w * w * w);
    let b = c * (1.0 - 2.0 * z * z) / (w * w * wd);
    -(c / (w * w)) * (t - 2.0 * z / w)
        + (-z * w * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
}

#[test]
fn step_and_ramp_responses_are_exact_at_any_step() {
    for &(period, zeta, dt) in &[
        (1.0, 0.05, 0.01),
        (0.3, 0.0, 0.1),
        (2.5, 0.2, 0.37),
        (0.05, 0.05, 0.02),
        (8.0, 0.02, 0.005),
    ] {
        let w = TAU / period;
        let n = (20.0 * period / dt).ceil() as usize + 2;
        let step = Record::new("step", dt, vec![1.5; n]).unwrap();
        let ramp = Record::new("ramp", dt, (0..n).map(|k| 0.7 * k as f64 * dt).collect()).unwrap();
        let rs = sdof_response_with(&step, period, &opts(zeta)).unwrap();
        let rr = sdof_response_with(&ramp, period, &opts(zeta)).unwrap();
        let scale_s = 1.5 / (w * w);
        let scale_r = 0.7 * n as f64 * dt / (w * w);
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let t = k as f64 * dt;
            worst = worst.max((rs.u[k] - step_response(1.5, w, zeta, t)).abs() / scale_s);
            worst = worst.max((rr.u[k] - ramp_response(0.7, w, zeta, t)).abs() / scale_r);
        }
        assert!(
            worst < 1e-12,
            "T {period}, zeta {zeta}, dt {dt}: step/ramp error {worst:e}"
        );
    }
}

#[test]
fn harmonic_steady_state_amplitude() {
    let (period, zeta) = (1.0, 0.05);
    let w = TAU / period;
    let dt = 5e-4;
    for r in [0.5, 0.8, 1.0, 1.3] {
        let big_w = r * w;
        let n = (60.0 / dt) as usize;
        let a: Vec<f64> = (0..n)
            .map(|k| 2.0 * (big_w * k as f64 * dt).sin())
            .collect();
        let rec = Record::new("sine", dt, a).unwrap();
        let h = sdof_response_with(&rec, period, &opts(zeta)).unwrap();
        // The last five forcing periods, when the transient has decayed by e^-18.
        let tail = (5.0 * TAU / big_w / dt) as usize;
        let peak = h.u[n - tail..].iter().fold(0.0_f64, |m, u| m.max(u.abs()));
        let exact = 2.0 / (w * w) / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
        let rel = (peak - exact).abs() / exact;
        assert!(
            rel < 1e-5,
            "r = {r}: steady-state amplitude {peak} vs {exact} ({rel:e})"
        );
    }
}

/// Newmark's average-acceleration method (gamma = 1/2, beta = 1/4) on the record interpolated
/// linearly at `m` sub-steps per sample; u at the record's samples.
fn newmark(rec: &Record, period: f64, zeta: f64, m: usize) -> Vec<f64> {
    let w = TAU / period;
    let (k, c) = (w * w, 2.0 * zeta * w);
    let h = rec.dt / m as f64;
    let (mut u, mut v) = (0.0, 0.0);
    let a = &rec.accel_mps2;
    let mut acc = -a[0] - c * v - k * u;
    let kh = k + 2.0 * c / h + 4.0 / (h * h);
    let mut out = vec![0.0];
    for i in 1..a.len() {
        for j in 1..=m {
            let ag = a[i - 1] + (a[i] - a[i - 1]) * j as f64 / m as f64;
            let p = -ag + (4.0 / (h * h) * u + 4.0 / h * v + acc) + c * (2.0 / h * u + v);
            let un = p / kh;
            let vn = 2.0 / h * (un - u) - v;
            let an = 4.0 / (h * h) * (un - u) - 4.0 / h * v - acc;
            (u, v, acc) = (un, vn, an);
        }
        out.push(u);
    }
    out
}

#[test]
fn el_centro_spectrum_agrees_with_fine_newmark() {
    let rec = default_record().unwrap();
    let periods = [0.1, 0.5, 1.0, 2.0, 5.0];
    let spec = response_spectrum_with(&rec, &periods, &opts(0.05)).unwrap();
    for (p, s) in periods.iter().zip(&spec) {
        let u = newmark(&rec, *p, 0.05, 200);
        let sd = u.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let rel = (s.sd_m - sd).abs() / sd;
        assert!(
            rel < 5e-4,
            "T = {p}: SD {} vs Newmark {sd} ({rel:e})",
            s.sd_m
        );
        let w = TAU / p;
        assert!((s.psa_mps2 - w * w * s.sd_m).abs() <= 1e-12 * s.psa_mps2);
        assert!((s.psv_mps - w * s.sd_m).abs() <= 1e-12 * s.psv_mps);
        assert_eq!(
            pseudo_spectral_acceleration(&rec, *p, 0.05).unwrap(),
            s.psa_mps2
        );
        // At 5 % damping PSA and the peak absolute acceleration differ little.
        assert!((s.sa_total_mps2 / s.psa_mps2 - 1.0).abs() < 0.1);
    }
}

#[test]
fn sub_steps_leave_the_response_at_the_samples_unchanged() {
    let rec = default_record().unwrap().window(0.0, 10.0).unwrap();
    for period in [0.05, 0.3, 1.0] {
        let plain = sdof_response_with(&rec, period, &opts(0.05)).unwrap();
        let fine = sdof_response_with(&rec, period, &sub_stepped(0.01)).unwrap();
        let m = (fine.u.len() - 1) / (plain.u.len() - 1);
        assert!(m >= 1 && (fine.u.len() - 1).is_multiple_of(plain.u.len() - 1));
        let scale = plain.u.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        for k in 0..plain.u.len() {
            assert!(
                (fine.u[k * m] - plain.u[k]).abs() <= 1e-10 * scale,
                "T = {period}, sample {k}"
            );
        }
    }
}

#[test]
fn spectra_without_options_take_the_documented_defaults() {
    let rec = default_record().unwrap().window(0.0, 5.0).unwrap();
    let periods = [0.3, 1.0];
    let plain = response_spectrum(&rec, &periods).unwrap();
    assert_eq!(
        plain,
        response_spectrum_with(&rec, &periods, &Default::default()).unwrap()
    );
    // 5 % damping at the record's samples: pseudo_spectral_acceleration's own options
    for (s, &t) in plain.iter().zip(&periods) {
        assert_eq!(
            s.psa_mps2,
            pseudo_spectral_acceleration(&rec, t, 0.05).unwrap()
        );
    }
    assert_eq!(
        sdof_response(&rec, 1.0).unwrap(),
        sdof_response_with(&rec, 1.0, &SpectrumOptions::default()).unwrap()
    );
    // the option is read: 2 % damping gives a larger displacement than 5 %
    let light = response_spectrum_with(&rec, &[1.0], &opts(0.02)).unwrap();
    assert!(light[0].sd_m > plain[1].sd_m);
}

#[test]
fn bad_oscillators_are_typed_errors() {
    assert_eq!(
        NigamJennings::new(-1.0, 0.05, 0.01).unwrap_err().name,
        "period"
    );
    assert_eq!(
        NigamJennings::new(1.0, 1.0, 0.01).unwrap_err().name,
        "damping ratio"
    );
    assert_eq!(NigamJennings::new(1.0, 0.05, 0.0).unwrap_err().name, "dt");
    let rec = default_record().unwrap();
    let e = response_spectrum_with(&rec, &[1.0], &sub_stepped(f64::NAN)).unwrap_err();
    assert_eq!(e.name, "max_step_over_period");
}

#[test]
fn chopra_el_centro_deformations_at_two_percent() {
    // Chopra, Dynamics of Structures (4th ed., 2012), fig. 6.4.1 / example values for his
    // El Centro record at zeta = 2 %: D = 2.67, 5.97, 7.47 in. at T = 0.5, 1, 2 s.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../records/elcentro_chopra.csv");
    let rec = Record::read(&path).unwrap();
    let spec = response_spectrum_with(&rec, &[0.5, 1.0, 2.0], &opts(0.02)).unwrap();
    for (s, d_in) in spec.iter().zip([2.67, 5.97, 7.47]) {
        let d = d_in * 0.0254;
        println!("T = {}: D = {} m (Chopra {d} m)", s.period_s, s.sd_m);
        assert!(
            (s.sd_m / d - 1.0).abs() < 5e-3,
            "T = {}: {} vs {d}",
            s.period_s,
            s.sd_m
        );
    }
}

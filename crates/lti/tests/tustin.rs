//! Tustin discretisation against its defining frequency map and a scalar closed form; the
//! digital controller's checks.

mod common;

use common::*;
use faer::{c64, Mat};
use plumb_lti::{DigitalController, Discretisation, LtiError, StateSpace};

fn max_rel(a: &Mat<c64>, b: &Mat<c64>) -> f64 {
    let mut num: f64 = 0.0;
    let mut den: f64 = 0.0;
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            num = num.max((a[(i, j)] - b[(i, j)]).norm());
            den = den.max(b[(i, j)].norm());
        }
    }
    num / den
}

/// `H(e^{jwT}) = G(j (2/T) tan(wT/2))` at frequencies up to near Nyquist.
#[test]
fn tustin_is_the_bilinear_frequency_map() {
    let mut r = rng(2);
    let g = random_stable(&mut r, 6, 2, 3, true);
    for dt in [1e-3, 0.05, 0.4] {
        let h = g.c2d_tustin(dt, None).unwrap();
        for frac in [0.01, 0.2, 0.7, 0.95] {
            let w = frac * std::f64::consts::PI / dt;
            let warped = 2.0 / dt * (0.5 * w * dt).tan();
            let e = max_rel(&h.freqresp(w).unwrap(), &g.freqresp(warped).unwrap());
            assert!(e < 1e-11, "dt {dt}, w {w}: {e:e}");
        }
        // stable maps into the unit disc
        let hs = StateSpace::new(h.a.clone(), h.b.clone(), h.c.clone(), h.d.clone()).unwrap();
        assert!(hs.poles().unwrap().iter().all(|z| z.norm() < 1.0));
    }
}

/// `d2c_tustin` inverts `c2d_tustin`: the round trip keeps the transfer matrix, and the
/// w-plane system's response on the imaginary axis is the discrete one on the unit circle
/// (the defining map, evaluated on both sides independently).
#[test]
fn inverse_tustin_is_the_bilinear_frequency_map() {
    let mut r = rng(5);
    let g = random_stable(&mut r, 7, 3, 2, true);
    for dt in [1e-3, 0.01, 0.3] {
        let h = g.c2d_zoh(dt).unwrap();
        let w_plane = h.d2c_tustin().unwrap();
        for frac in [0.003, 0.1, 0.6, 0.97] {
            let w = frac * std::f64::consts::PI / dt;
            let warped = 2.0 / dt * (0.5 * w * dt).tan();
            let e = max_rel(&w_plane.freqresp(warped).unwrap(), &h.freqresp(w).unwrap());
            assert!(e < 1e-10, "dt {dt}, w {w}: {e:e}");
        }
        // a stable discrete system (ZOH of a stable one) maps into the left half-plane
        assert!(w_plane.poles().unwrap().iter().all(|s| s.re < 0.0));
        let back = w_plane.c2d_tustin(dt, None).unwrap();
        for z in [c64::new(0.3, 0.4), c64::new(-0.5, 0.1), c64::new(1.5, -0.2)] {
            let e = max_rel(&back.eval_z(z).unwrap(), &h.eval_z(z).unwrap());
            assert!(e < 1e-10, "dt {dt}, z {z}: {e:e}");
        }
    }
    // a pole at z = -1 has no continuous equivalent
    let bad = plumb_lti::Discrete {
        a: mat(1, 1, &[-1.0]),
        b: mat(1, 1, &[1.0]),
        c: mat(1, 1, &[1.0]),
        d: mat(1, 1, &[0.0]),
        dt: 0.1,
    };
    assert!(matches!(bad.d2c_tustin(), Err(LtiError::Singular { .. })));
}

/// Prewarped at w0, the response is exact there.
#[test]
fn prewarping_is_exact_at_its_frequency() {
    let g = second_order(0.02, 30.0);
    let dt = 0.02;
    let h = g.c2d_tustin(dt, Some(30.0)).unwrap();
    let e = max_rel(&h.freqresp(30.0).unwrap(), &g.freqresp(30.0).unwrap());
    assert!(e < 1e-12, "{e:e}");
    // without prewarping the resonance moves
    let plain = g.c2d_tustin(dt, None).unwrap();
    assert!(max_rel(&plain.freqresp(30.0).unwrap(), &g.freqresp(30.0).unwrap()) > 0.1);
}

/// `1 / (s + a)` -> `(T/2)(z + 1) / ((1 + aT/2) z - (1 - aT/2))`: pole `(1 - aT/2)/(1 + aT/2)`,
/// DC gain `1 / a`, and `H(-1) = 0`.
#[test]
fn scalar_closed_form() {
    let (a, dt) = (3.0, 0.1);
    let g = StateSpace::new(
        mat(1, 1, &[-a]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    let h = g.c2d_tustin(dt, None).unwrap();
    let pole = (1.0 - a * dt / 2.0) / (1.0 + a * dt / 2.0);
    assert!((h.a[(0, 0)] - pole).abs() < 1e-15);
    assert!((h.d[(0, 0)] - (dt / 2.0) / (1.0 + a * dt / 2.0)).abs() < 1e-15);
    let dc = h.eval_z(c64::new(1.0, 0.0)).unwrap()[(0, 0)];
    assert!((dc.re - 1.0 / a).abs() < 1e-14 && dc.im.abs() < 1e-15);
    assert!(h.eval_z(c64::new(-1.0, 0.0)).unwrap()[(0, 0)].norm() < 1e-15);
    for z in [c64::new(0.3, 0.4), c64::new(-2.0, 1.0)] {
        let by_hand = (z + 1.0) * (dt / 2.0) / (z * (1.0 + a * dt / 2.0) - (1.0 - a * dt / 2.0));
        assert!((h.eval_z(z).unwrap()[(0, 0)] - by_hand).norm() < 1e-14);
    }
}

#[test]
fn digital_controller_records_its_method_and_checks_its_inputs() {
    let k = second_order(0.3, 10.0)
        .with_input_names(["a1"])
        .unwrap()
        .with_output_names(["u1"])
        .unwrap();
    let dk = DigitalController::new(&k, 0.005, Discretisation::Tustin, 1).unwrap();
    assert_eq!(dk.method.name(), "tustin");
    assert_eq!((dk.sample_time_s, dk.delay_samples), (0.005, 1));
    assert_eq!(dk.input_names, ["a1"]);
    let zoh = DigitalController::new(&k, 0.005, Discretisation::Zoh, 0).unwrap();
    let direct = k.c2d_zoh(0.005).unwrap();
    assert_eq!(zoh.a, direct.a);
    assert_eq!(zoh.method.name(), "zoh");
    for t in [0.0, -1e-3, f64::NAN] {
        assert!(matches!(
            DigitalController::new(&k, t, Discretisation::Tustin, 0),
            Err(LtiError::InvalidArgument {
                what: "sample_time_s",
                ..
            })
        ));
    }
    // prewarping at or above Nyquist, and a pole at s = 2 / T
    assert!(matches!(
        DigitalController::new(&k, 0.1, Discretisation::TustinPrewarp(40.0), 0),
        Err(LtiError::InvalidArgument {
            what: "prewarp frequency",
            ..
        })
    ));
    let bad = StateSpace::new(
        mat(1, 1, &[20.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(matches!(
        bad.c2d_tustin(0.1, None),
        Err(LtiError::Singular { .. })
    ));
}

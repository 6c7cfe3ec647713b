//! The H-infinity norm's interval on nearly all-pass systems whose band is flat to 1e-7 over
//! eight decades: `d + eps h(s)` (h a resonance, `Re h(jw)` rising 19 % above `h(0)` at 0.63
//! rad/s below the pole) in series with an all-pass of real poles spread from 0.01-0.1 to
//! 1e6-1e8 rad/s and a roll-off a decade above them. The gain is in closed form,
//! `|d + eps h(jw)| / |1 + jw / w_r|`; its dense sweep must lie inside plumb's interval.

use faer::{c64, mat};
use plumb_lti::StateSpace;

const ZETA: f64 = 0.3;

fn resonance(d: f64, eps: f64) -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0], [-1.0, -2.0 * ZETA]],
        mat![[0.0], [1.0]],
        mat![[eps, 0.0]],
        mat![[d]],
    )
    .unwrap()
}

/// `prod (s - p_i) / (s + p_i)`, `k` poles log-spaced over `[lo, hi]`.
fn allpass(k: usize, lo: f64, hi: f64) -> StateSpace {
    let mut g = StateSpace::new(mat![[-lo]], mat![[1.0]], mat![[-2.0 * lo]], mat![[1.0]]).unwrap();
    for i in 1..k {
        let p = lo * (hi / lo).powf(i as f64 / (k - 1) as f64);
        let s = StateSpace::new(mat![[-p]], mat![[1.0]], mat![[-2.0 * p]], mat![[1.0]]).unwrap();
        g = g.series(&s).unwrap();
    }
    g
}

fn gain(d: f64, eps: f64, wr: f64, w: f64) -> f64 {
    let s = c64::new(0.0, w);
    let h = c64::new(1.0, 0.0) / (s * s + s * (2.0 * ZETA) + 1.0);
    (c64::new(d, 0.0) + h * eps).norm() / (1.0 + (w / wr).powi(2)).sqrt()
}

#[test]
fn flat_all_pass_bands_keep_the_closed_form_peak_inside_the_interval() {
    for &(k, lo, hi, d, eps) in &[
        (16usize, 0.1, 1e6, 1.0, 1e-7),
        (8, 0.1, 1e6, 1.0, 1e-8),
        (24, 0.01, 1e8, 1.0, 1e-7),
        (8, 0.1, 1e6, 100.0, 1e-5),
    ] {
        let wr = 10.0 * hi;
        let roll = StateSpace::new(mat![[-wr]], mat![[1.0]], mat![[wr]], mat![[0.0]]).unwrap();
        let sys = resonance(d, eps)
            .series(&allpass(k, lo, hi))
            .unwrap()
            .series(&roll)
            .unwrap();
        let h = sys.hinf_norm().unwrap();
        // the peak of Re h(jw) is near 0.63 rad/s; sigma decreases beyond 2 rad/s
        let (peak, at) = (0..=20000)
            .map(|j| 2.0 * j as f64 / 20000.0)
            .map(|w| (gain(d, eps, wr, w), w))
            .fold((0.0, 0.0), |b, x| if x.0 > b.0 { x } else { b });
        let case = format!("{k} poles over [{lo:e}, {hi:e}], d {d}, eps {eps:e}: {h:?}");
        assert!(peak > gain(d, eps, wr, 0.0) * (1.0 + 1e-9), "{case}");
        assert!(
            h.lower_bound <= peak * (1.0 + 1e-13),
            "{case}; sweep {peak} at {at}"
        );
        assert!(h.upper_bound >= peak, "{case}; sweep {peak} at {at}");
        assert!(
            h.upper_bound <= peak * (1.0 + 1e-6),
            "{case}; sweep {peak} at {at}"
        );
    }
}

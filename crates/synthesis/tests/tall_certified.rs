//! The synchronised 20-story building of the SB10AD comparison (uniform stories 2.2e5 kg,
//! 1.06e8 N/m, Rayleigh 5 % in modes 1 and 5, actuators in every story, accelerometers on
//! floors 3, 6, ..., 18 and the roof, z = [100 (I + T) q; u]): its optimal closed loop is
//! nearly all-pass (sigma_max flat to 2e-6 from 0 to 4 rad/s), where plumb's norm used to stop
//! at the peak at w = 0 while a dense sweep found 1.65e-6 more at 2.79 rad/s. With the
//! certified norm, the returned controller's closed loop has a certified upper bound at most
//! its gamma, and a dense sweep (an independent lower bound of the norm) stays below it.

use faer::Mat;
use plumb_lti::{StateSpace, UpperBoundBasis};
use plumb_structure::{Actuators, Damping, Sensor, ShearBuilding};
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions};

fn sync_plant(n: usize) -> (StateSpace, usize, usize) {
    let b = ShearBuilding::from_stories(&vec![2.2e5; n], &vec![1.06e8; n], &vec![3.6; n])
        .unwrap()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.05,
            mode_i: 1,
            ratio_j: 0.05,
            mode_j: 5.min(n),
        })
        .unwrap();
    let mut floors: Vec<usize> = (3..=n).step_by(3).collect();
    if floors.last() != Some(&n) {
        floors.push(n);
    }
    let sensors: Vec<Sensor> = floors
        .iter()
        .map(|&f| Sensor::absolute_acceleration(f, 0.01))
        .collect();
    let model = b
        .model(&Actuators::every_story(n, 1e6).unwrap(), &sensors)
        .unwrap();
    let reg = plumb_sync::RegulatedOutputs::new(n, n)
        .coupled_error(plumb_sync::Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .unwrap();
    let extra: Vec<(String, Mat<f64>)> = vec![];
    let p = model
        .generalised_plant(&extra, &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    (p, sensors.len(), n)
}

/// The largest sigma_max over a dense grid: 0, then 4000 points from 1e-2 to 1e3 rad/s (log)
/// and 4000 from 0 to 5 rad/s (linear, the flat band).
fn sweep(cl: &StateSpace) -> (f64, f64) {
    let fr = cl.frequency_response().unwrap();
    let log = (0..4000).map(|k| 10f64.powf(-2.0 + 5.0 * k as f64 / 3999.0));
    let lin = (0..=4000).map(|k| 5.0 * k as f64 / 4000.0);
    log.chain(lin)
        .map(|w| (fr.sigma_max_at(w).unwrap(), w))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

#[test]
fn twenty_story_controllers_are_certified_at_their_level() {
    let (p, nmeas, ncon) = sync_plant(20);
    for (tag, opts) in [
        ("default", HinfOptions::default()),
        (
            "conditioning off",
            HinfOptions::default().with_conditioning(Conditioning::Off),
        ),
    ] {
        let sol = hinfsyn(&p, nmeas, ncon, &opts).unwrap();
        let a = sol.achieved;
        let (s, w) = sweep(&sol.closed_loop);
        println!(
            "{tag}: gamma_opt {:.10} gamma {:.10}, achieved [{:.10}, {:.10}] (gap {:.1e}, {:?}; upper bound by {}) at {:.4} rad/s; sweep {s:.10} at {w:.4}",
            sol.gamma_opt, sol.gamma, a.norm, a.upper_bound, a.rel_gap, a.gap_limit, a.upper_bound_basis, a.peak_frequency
        );
        assert!(
            a.upper_bound <= sol.gamma,
            "{tag}: certified bound above gamma"
        );
        // the optimal loop is nearly all-pass: the bound rests on the flat band's sampling
        // (plumb-lti `UpperBoundBasis`), and says so, over a band that holds the peak
        assert!(
            matches!(a.upper_bound_basis, UpperBoundBasis::FlatBandSampling { low, high }
                if low <= a.peak_frequency && a.peak_frequency <= high),
            "{tag}: {:?}",
            a.upper_bound_basis
        );
        assert!(
            s <= a.upper_bound,
            "{tag}: the sweep exceeds the certified bound"
        );
        // the interval holds the sweep's maximum: the lower bound is within the interval's gap
        // of it (the peak to the sweep's resolution where the gap is 1e-10)
        assert!(
            a.norm >= s * (1.0 - a.rel_gap.max(1e-12)),
            "{tag}: the sweep found more than the interval allows"
        );
    }
}

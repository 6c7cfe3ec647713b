//! plumb chooses its own parallelism: no result may depend on faer's *global* parallelism,
//! which any crate in a user's graph can switch to rayon (faer's default features do).
//!
//! One test (faer's global setting is process-wide): the seed's H-infinity design, CAREs by
//! both methods, Lyapunov / Sylvester solves, eigenvalues on faer's blocked QR path, a
//! simulation of El Centro, expm, the H-infinity norm, controller reduction, Tustin and the
//! sampled-data loop, a building's modes, the coupling check and stochastic ground motion are
//! computed with faer's global parallelism set to rayon,
//! then to sequential, then *disabled* (any read of it panics), and must agree bitwise;
//! `Parallelism::Rayon` must give the same to rounding.

use faer::{Mat, Par};
use plumb_benches::problems::{hinf_care, random_care, CareProblem};
use plumb_benches::record::{el_centro, GroundRecord};
use plumb_benches::seed::{seed_plant, Plant};
use plumb_dense::Parallelism;
use plumb_excitation::spectral::periodogram;
use plumb_excitation::stochastic::{kanai_tajimi, KanaiTajimi, TimeGrid};
use plumb_lti::{BalredMethod, DigitalController, Discretisation, ReducedOrder};
use plumb_riccati::{care_lqr_with, care_with, CareMethod, CareOptions};
use plumb_sim::{
    lsim_with, Disturbance, Hold, LsimOptions, Recording, SampledLoop, SampledOptions,
};
use plumb_sync::{check_coupling, Alpha};
use plumb_synthesis::{hinfsyn, reduce_controller, HinfOptions};

fn flat(m: &Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect()
}

/// The problems, built before the global parallelism is disabled (the benchmark crate's own
/// problem generators use faer's operators).
struct Inputs {
    cares: Vec<CareProblem>,
    small: CareProblem,
    big: Mat<f64>,
    plant: Plant,
    record: GroundRecord,
}

fn inputs() -> Inputs {
    Inputs {
        cares: vec![random_care(20), hinf_care(20)],
        small: random_care(12),
        big: random_care(140).a,
        plant: seed_plant().unwrap(),
        record: el_centro().unwrap(),
    }
}

/// Every number the run produces, labelled.
fn run(inp: &Inputs, parallelism: Parallelism) -> Vec<(&'static str, Vec<f64>)> {
    let mut out = Vec::new();
    for method in [CareMethod::Sign, CareMethod::Schur] {
        let opts = CareOptions::default()
            .with_method(method)
            .with_parallelism(parallelism);
        for p in &inp.cares {
            let c = care_with(p.a.as_ref(), p.g.as_ref(), p.q.as_ref(), &opts).unwrap();
            out.push(("care X", flat(&c.x)));
        }
    }
    let p = &inp.small;
    let b = Mat::from_fn(12, 3, |i, j| ((i + 2 * j) % 5) as f64 - 2.0);
    let r = Mat::<f64>::identity(3, 3);
    let opts = CareOptions::default().with_parallelism(parallelism);
    let lqr = care_lqr_with(
        p.a.as_ref(),
        b.as_ref(),
        p.q.as_ref(),
        r.as_ref(),
        None,
        &opts,
    );
    out.push(("care_lqr K", flat(&lqr.unwrap().k)));
    let stable = Mat::from_fn(12, 12, |i, j| p.a[(i, j)] - if i == j { 5.0 } else { 0.0 });
    out.push((
        "lyap",
        flat(&plumb_riccati::lyap(stable.as_ref(), p.q.as_ref()).unwrap()),
    ));
    let eig = plumb_riccati::schur::eigvals_with(inp.big.as_ref(), parallelism).unwrap();
    out.push(("eigvals", eig.iter().flat_map(|z| [z.re, z.im]).collect()));

    let plant = &inp.plant;
    let hopts = HinfOptions::default().with_parallelism(parallelism);
    let sol = hinfsyn(&plant.p, plant.nmeas, plant.ncon, &hopts).unwrap();
    out.push(("gamma_opt", vec![sol.gamma_opt, sol.achieved_norm]));
    out.push(("Ak", flat(&sol.controller.a)));
    out.push(("Bk", flat(&sol.controller.b)));
    let cl = sol.closed_loop.select_inputs(&[0]).unwrap();
    out.push(("hinf_norm", vec![cl.hinf_norm().unwrap().norm]));
    out.push((
        "expm",
        flat(&plumb_lti::expm((&cl.a * faer::Scale(0.01)).as_ref()).unwrap()),
    ));
    let rec = &inp.record;
    let mut lopts = LsimOptions::default()
        .with_record(Recording::Outputs)
        .with_parallelism(parallelism);
    lopts.hold = Hold::Foh;
    let h = lsim_with(&cl, &[&rec.accel_mps2[..2000]], rec.dt, &lopts).unwrap();
    out.push(("lsim", h.peaks()));

    // the controller pieces of issue 13: reduction, residualisation, Tustin, sampled loop
    let k = &sol.controller;
    out.push(("conditioning", vec![sol.gamma, sol.fastest_pole]));
    let red = k
        .balred(ReducedOrder::Order(6), BalredMethod::MatchDc)
        .unwrap();
    out.push(("hsv", red.hsv.clone()));
    out.push(("balred", flat(&red.system.a)));
    out.push((
        "residualise",
        flat(&k.residualise_fast(1e3).unwrap().system.d),
    ));
    let kr = reduce_controller(
        &plant.p,
        plant.nmeas,
        plant.ncon,
        k,
        ReducedOrder::Order(8),
        BalredMethod::Truncate,
    )
    .unwrap();
    out.push(("reduced norm", vec![kr.achieved_norm]));
    let dk = DigitalController::new(k, 0.005, Discretisation::Tustin, 1).unwrap();
    out.push(("tustin", flat(&dk.a)));
    let model = plumb_structure::presets::seed_building()
        .model(
            &plumb_structure::presets::seed_actuators(),
            &plumb_structure::presets::seed_sensors(),
        )
        .unwrap();
    let sampled = SampledLoop::new(
        &plant.p,
        plant.nmeas,
        plant.ncon,
        &model.physical_outputs().unwrap(),
        &dk,
    )
    .unwrap()
    .simulate(
        &Disturbance::ground(rec.dt, rec.accel_mps2[..2000].to_vec()),
        &SampledOptions::default(),
    )
    .unwrap();
    out.push(("sampled loop", sampled.peaks()));

    let building = plumb_structure::presets::seed_building();
    out.push(("modes", building.natural_frequencies().unwrap()));
    out.push((
        "coupling",
        vec![check_coupling(40, &Alpha::Scalar(-0.5)).unwrap()],
    ));
    let kt = KanaiTajimi::firm_soil(0.01);
    let grid = TimeGrid::new(0.01, 20.0).unwrap();
    let a = kanai_tajimi(&kt, grid, 7).unwrap();
    out.push((
        "periodogram",
        periodogram(&a.accel_mps2, a.dt).unwrap().one_sided(),
    ));
    out
}

#[test]
fn results_do_not_depend_on_faer_global_parallelism() {
    let inp = inputs();
    faer::set_global_parallelism(Par::rayon(2));
    let on_rayon = run(&inp, Parallelism::Auto);
    faer::set_global_parallelism(Par::Seq);
    let sequential = run(&inp, Parallelism::Auto);
    faer::disable_global_parallelism();
    let disabled = run(&inp, Parallelism::Auto);
    let explicit_seq = run(&inp, Parallelism::Sequential);
    for other in [&sequential, &disabled, &explicit_seq] {
        for ((what, a), (_, b)) in on_rayon.iter().zip(other.iter()) {
            assert_eq!(
                a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{what} depends on faer's global parallelism"
            );
        }
    }
    // the option is honoured: rayon runs give the same to rounding
    let rayon = run(&inp, Parallelism::Rayon { threads: 2 });
    for ((what, a), (_, b)) in on_rayon.iter().zip(rayon.iter()) {
        let scale = a
            .iter()
            .fold(0.0f64, |s, v| s.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-9 * scale, "{what}: {x} vs {y} on rayon");
        }
    }
}

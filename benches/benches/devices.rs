//! Evaluation runs of the seed closed loop (plumb-structure's seed building, the hinf-sync
//! design of plumb's hinfsyn) under El Centro 1940 (54 s, 5372 samples), one per device
//! model, against the exact FOH simulation of the linear loop:
//!
//! - group `devices_seed`: the controller rebuilt at 1.05 gamma_opt (fastest controller pole
//!   about 5e3 rad/s): ideal, saturated at 1 MN, first-order (20 Hz) and hydraulic actuators
//!   at 1 MN, MR dampers (Spencer et al. 1997, forces x500), yielding stories (Bouc-Wen,
//!   n = 2, yield drift half the linear peak, post-yield ratio 0.1) with ideal, saturated
//!   and MR devices;
//! - group `devices_seed_gamma_opt`: the controller at gamma_opt (a pole near -1.4e8 rad/s,
//!   beyond DP45, so the runs go to the Rosenbrock method): ideal, saturated, first-order,
//!   MR (the slowest case, about 16 s a run on the shared 2-core machine).
//!
//! Default evaluation options (rtol 1e-6, atol 1e-10, integrator Auto). `cargo bench -p
//! plumb-benches --bench devices` reproduces every number.

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_benches::record::{el_centro, GroundRecord};
use plumb_lti::StateSpace;
use plumb_sim::{
    inter_story_drift, inter_story_velocity, ActuatorModel, BoucWenStory, ClosedLoop,
    ClosedLoopOptions, Device, Disturbance, EvaluationLoop, EvaluationOptions, HydraulicActuator,
    HystereticStories, MrDamper,
};
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_structure::{ShearBuilding, StructuralModel};
use plumb_sync::{Alpha, RegulatedOutputs};
use plumb_synthesis::{hinfsyn, HinfOptions};

mod common;

struct Seed {
    building: ShearBuilding,
    model: StructuralModel,
    plant: StateSpace,
    physical: StateSpace,
}

fn seed() -> Result<Seed, String> {
    let building = seed_building();
    let model = building
        .model(&seed_actuators(), &seed_sensors())
        .map_err(|e| e.to_string())?;
    let reg = RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .map_err(|e| e.to_string())?;
    let plant = model
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .map_err(|e| e.to_string())?;
    let physical = model.physical_outputs().map_err(|e| e.to_string())?;
    Ok(Seed {
        building,
        model,
        plant,
        physical,
    })
}

fn controller(s: &Seed, backoff: f64) -> Result<StateSpace, String> {
    let opts = HinfOptions::default().with_backoff(backoff);
    Ok(hinfsyn(&s.plant, 3, 5, &opts)
        .map_err(|e| e.to_string())?
        .controller)
}

fn stories(s: &Seed, yield_drift: &[f64]) -> Result<HystereticStories, String> {
    let ks = s.building.story_stiffnesses().map_err(|e| e.to_string())?;
    let m = s
        .building
        .story_force_maps(&s.model)
        .map_err(|e| e.to_string())?;
    Ok(HystereticStories {
        stories: (0..5)
            .map(|j| BoucWenStory::new(ks[j], yield_drift[j], 0.1))
            .collect(),
        drift: m.drift,
        state_input: m.state,
        measurement_input: m.sensors,
        physical_input: m.physical,
    })
}

type Case = (&'static str, Vec<Device>, bool);

fn cases() -> Vec<Case> {
    let cap = Some(1.0); // 1 MN in the plant's control units
    let act = |model: ActuatorModel| {
        vec![
            Device::Actuator {
                model,
                capacity: cap
            };
            5
        ]
    };
    let hydraulic = HydraulicActuator::sized(1e6, 0.5).expect("valid sizing");
    let mr = vec![Device::MrDamper(MrDamper::spencer_1997().scaled(500.0)); 5];
    let first_order = ActuatorModel::FirstOrder {
        time_constant: 1.0 / (2.0 * std::f64::consts::PI * 20.0),
    };
    vec![
        ("ideal", vec![Device::ideal(); 5], false),
        ("saturated_1MN", act(ActuatorModel::Ideal), false),
        ("first_order_20Hz_1MN", act(first_order), false),
        (
            "hydraulic_1MN",
            act(ActuatorModel::Hydraulic(hydraulic)),
            false,
        ),
        ("mr_damper", mr.clone(), false),
        ("yielding_ideal", vec![Device::ideal(); 5], true),
        ("yielding_saturated_1MN", act(ActuatorModel::Ideal), true),
        ("yielding_mr_damper", mr, true),
    ]
}

fn group(c: &mut Criterion, name: &str, backoff: f64, keep: &[&str]) {
    let setup = || -> Result<(Seed, StateSpace, GroundRecord), String> {
        let s = seed()?;
        let k = controller(&s, backoff)?;
        Ok((s, k, el_centro()?))
    };
    let (s, k, rec) = match setup() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("{name}: setup failed ({e}); not timed");
            return;
        }
    };
    let ex = Disturbance::ground(rec.dt, rec.accel_mps2.clone());
    let Ok(exact) = ClosedLoop::new(&s.plant, 3, 5, &s.physical, Some(&k)) else {
        eprintln!("{name}: closed loop failed; not timed");
        return;
    };
    let Ok(lin) = exact.simulate(&ex, &ClosedLoopOptions::default()) else {
        eprintln!("{name}: linear run failed; not timed");
        return;
    };
    let dy: Vec<f64> = (1..=5)
        .map(|j| 0.5 * lin.peak(&format!("drift_story{j}")).unwrap_or(1e-2))
        .collect();
    let Ok(hs) = stories(&s, &dy) else {
        eprintln!("{name}: stories failed; not timed");
        return;
    };
    let stories_on: Vec<usize> = (1..=5).collect();
    let (Ok(kd), Ok(kv)) = (
        inter_story_drift(5, &stories_on),
        inter_story_velocity(5, &stories_on),
    ) else {
        return;
    };
    let mut g = c.benchmark_group(name);
    g.bench_function("exact_lsim", |b| {
        b.iter(|| {
            exact
                .simulate(&ex, &ClosedLoopOptions::default())
                .map(|h| h.len())
        })
    });
    for (id, devices, yielding) in cases() {
        if !keep.is_empty() && !keep.contains(&id) {
            continue;
        }
        let build = || -> Result<EvaluationLoop, plumb_sim::SimError> {
            let mut lp =
                EvaluationLoop::new(&s.plant, 3, 5, &s.physical, Some(&k), devices.clone())?
                    .with_unit_newtons(1e6)?
                    .with_kinematics(kd.clone(), kv.clone())?;
            if yielding {
                lp = lp.with_stories(hs.clone())?;
            }
            Ok(lp)
        };
        let lp = match build() {
            Ok(lp) => lp,
            Err(e) => {
                eprintln!("{name}/{id}: {e}; not timed");
                continue;
            }
        };
        let opts = EvaluationOptions::default().with_label(format!("{name}/{id}"));
        match lp.simulate(&ex, &opts) {
            Ok(run) => eprintln!(
                "{name}/{id}: {} ({} steps, {} rejected, {} evaluations), peak drift story 1 {:.4e} m",
                run.integrator.name(),
                run.stats.accepted,
                run.stats.rejected,
                run.stats.evaluations,
                run.histories.peak("drift_story1").unwrap_or(f64::NAN)
            ),
            Err(e) => {
                eprintln!("{name}/{id}: {e}; not timed");
                continue;
            }
        }
        g.bench_function(id, |b| {
            b.iter(|| lp.simulate(&ex, &opts).map(|r| r.stats.accepted))
        });
    }
    g.finish();
}

fn bench_devices(c: &mut Criterion) {
    group(c, "devices_seed", 1.05, &[]);
    group(
        c,
        "devices_seed_gamma_opt",
        1.0,
        &[
            "ideal",
            "saturated_1MN",
            "first_order_20Hz_1MN",
            "mr_damper",
        ],
    );
}

criterion_group! { name = benches; config = common::config(); targets = bench_devices }
criterion_main!(benches);

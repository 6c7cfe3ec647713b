//! The ASCE benchmark criteria, a lognormal fragility and the controller fragility check of the
//! seed's synchronised H-infinity design, from the library crates alone (plumb-assess on plumb-sim's histories):
//! `cargo run --release --example assess`.

use std::error::Error;

use plumb_assess::criteria::{measures, ratios, Building, Histories};
use plumb_assess::fragility::{fit_capacities, Fit};
use plumb_assess::fragility_check::{check, FragilityCheck, Outcome};
use plumb_assess::ida::{intensity_g, IntensityMeasure};
use plumb_excitation::uncertainty::{
    Distribution, ParameterSampler, ParameterSpec, Perturbation, Scope,
};
use plumb_excitation::Record;
use plumb_sim::{ClosedLoop, ClosedLoopOptions, Disturbance};
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_sync::{Alpha, RegulatedOutputs};
use plumb_synthesis::{hinfsyn, HinfOptions};

fn main() -> Result<(), Box<dyn Error>> {
    let (building, act) = (seed_building(), seed_actuators());
    let model = building.model(&act, &seed_sensors())?;
    let (n, nmeas, ncon) = (model.nfloors(), model.nsensors(), model.ncontrols());
    let reg = RegulatedOutputs::new(n, ncon)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()?;
    let plant = model.generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)?;
    let k = hinfsyn(&plant, nmeas, ncon, &HinfOptions::default())?.controller;
    let physical = model.physical_outputs()?;
    let masses: Vec<f64> = (0..n).map(|i| building.mass()[(i, i)]).collect();
    let b = Building {
        masses_kg: &masses,
        heights_m: building.heights(),
    };
    // one run's histories, plumb-structure's layout (forces per story in N: MN control units)
    let run = |r: &Record, k| -> Result<_, Box<dyn Error>> {
        let (rates, rate_names) = model.drift_rates();
        let h = ClosedLoop::new(&plant, nmeas, ncon, &physical, k)?
            .with_rates(rates, rate_names, "m/s")?
            .simulate(
                &Disturbance::ground(r.dt, r.accel_mps2.clone()),
                &ClosedLoopOptions::default(),
            )?;
        let get = |p: &str| -> Result<Vec<Vec<f64>>, Box<dyn Error>> {
            (1..=n)
                .map(|i| Ok(h.signal(&format!("{p}{i}"))?.to_vec()))
                .collect()
        };
        // the physical outputs' actuator forces are in newtons already
        let force = (1..=n).map(|i| Ok(h.signal(&format!("force_u{i}"))?.to_vec()));
        let (drift, acc, rate) = (
            get("drift_story")?,
            get("acc_abs_floor")?,
            get("drift_rate_story")?,
        );
        let force = if k.is_some() {
            force.collect::<Result<Vec<Vec<f64>>, Box<dyn Error>>>()?
        } else {
            vec![]
        };
        let h = Histories {
            drift_m: &drift,
            abs_acceleration_mps2: &acc,
            force_n: &force,
            drift_rate_mps: &rate,
        };
        Ok(measures(
            &b,
            &h,
            if k.is_some() { &[1, 2, 3, 4, 5] } else { &[] },
        )?)
    };
    // 1. the ASCE criteria under El Centro 1940 N-S (shipped inside plumb-excitation)
    let elcentro = plumb_excitation::default_record()?;
    let (open, closed) = (run(&elcentro, None)?, run(&elcentro, Some(&k))?);
    let q = ratios(&closed, &open, "uncontrolled").ratios;
    println!(
        "J1 peak drift {:.3}, J2 peak acceleration {:.3}, J3 peak base shear {:.3}",
        q.peak_drift_ratio.unwrap(),
        q.peak_acceleration.unwrap(),
        q.peak_base_shear.unwrap()
    );
    println!(
        "J11 peak force / weight {:.4}, J13 peak power {:.3e} W",
        closed.peak_force_over_weight, closed.peak_power_w
    );
    // 2. a fragility: the PGA at which each record drives the controlled building to 1 % drift
    // (a linear loop scales exactly), and the maximum-likelihood lognormal of those capacities
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../records");
    let mut capacities = Vec::new();
    for f in [
        "RSN6_IMPVALL_ELC180",
        "RSN6_IMPVALL_ELC270",
        "RSN1690_NORTH_SYL360",
        "RSN753_LOMAP_CLS000",
        "RSN77_SFERN_PUL164",
    ] {
        let r = Record::read_at2(dir.join(format!("{f}.AT2")))?;
        capacities.push(
            0.01 / run(&r, Some(&k))?.peak_drift_ratio * intensity_g(&IntensityMeasure::Pga, &r)?,
        );
    }
    if let Fit::Lognormal { median, beta, .. } = fit_capacities(&capacities) {
        println!(
            "fragility at 1 % drift: median PGA {median:.3} g, beta {beta:.3} ({} records)",
            capacities.len()
        );
    }
    // 3. the controller fragility check: the design loop on 200 buildings of story stiffness
    // +-20 % and floor mass +-10 % (uniform, seeded), and the smallest destabilising change
    let spread = |rel| Perturbation::new(Distribution::uniform(rel), Scope::PerStory);
    let (stiffness, mass) = (spread(0.2), spread(0.1));
    let spec = ParameterSpec {
        stiffness,
        mass,
        ..Default::default()
    };
    let sampler = ParameterSampler::new(spec, 1)?;
    let stable = |kf: &[f64], mf: &[f64]| -> Result<bool, String> {
        let e = |e: &dyn std::fmt::Display| e.to_string();
        let m = building.scaled(mf, kf, 1.0).map_err(|x| e(&x))?;
        let m = m.model(&act, &seed_sensors()).map_err(|x| e(&x))?;
        let p = m
            .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
            .map_err(|x| e(&x))?;
        p.lft_lower(&k, nmeas, ncon)
            .map_err(|x| e(&x))?
            .is_stable()
            .map_err(|x| e(&x))
    };
    // the rate only: no run on the perturbed buildings, so no peak drift (0)
    let outcome = |kf: &[f64], mf: &[f64]| {
        Ok(if stable(kf, mf)? {
            Outcome::Stable(0.0)
        } else {
            Outcome::Unstable
        })
    };
    let r = check(
        &FragilityCheck::new(n, 0.2, 0.1, &sampler, 200),
        outcome,
        stable,
    )?;
    let smallest = r.destabilising.map_or("none found in the box".into(), |d| {
        format!(
            "{:.1} % (largest factor change)",
            100.0 * d.max_relative_change
        )
    });
    println!(
        "stable on {:.1} % of 200 buildings; smallest destabilising change {smallest}",
        100.0 * r.stability_rate
    );
    Ok(())
}

//! The seed study's synchronised H-infinity design (`hinf-sync` of `configs/paper.toml`),
//! from the library crates alone:
//!
//! 1. the seed building, its actuators and sensors (plumb-structure's `presets`,
//!    docs/SEED.md);
//! 2. the regulated outputs z = [100 (I + T) q; 1.0 u] (plumb-sync) and the generalised plant;
//! 3. `hinfsyn` with its verified gamma iteration (plumb-synthesis);
//! 4. El Centro 1940 N-S from `records/` (plumb-excitation);
//! 5. the exact (first-order-hold) closed-loop simulation of the building with and without
//!    the controller (plumb-sim), and the peak drift of every story.
//!
//! Run from anywhere in the workspace:
//!
//! ```sh
//! cargo run --release --example hinf_sync
//! ```

use std::error::Error;
use std::path::Path;

use plumb_excitation::Record;
use plumb_sim::{ClosedLoop, ClosedLoopOptions, Disturbance, Histories};
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_sync::{Alpha, RegulatedOutputs};
use plumb_synthesis::{hinfsyn, HinfOptions};

/// Peak absolute value of the signals named `drift_story1` .. `drift_story<n>`, story 1 first.
fn peak_drifts(h: &Histories, n: usize) -> Result<Vec<f64>, Box<dyn Error>> {
    (1..=n)
        .map(|j| {
            let s = h.signal(&format!("drift_story{j}"))?;
            Ok(s.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
        })
        .collect()
}

fn main() -> Result<(), Box<dyn Error>> {
    // 1. the building: x = [q; q'] (m, m/s), u = 5 story forces in MN, y = floors 1, 3, 5
    let model = seed_building().model(&seed_actuators(), &seed_sensors())?;
    let (nfloors, nmeas, ncon) = (model.nfloors(), model.nsensors(), model.ncontrols());

    // 2. z = [100 (I + alpha T) q; 1.0 u] with alpha = 1: the synchronised design
    let reg = RegulatedOutputs::new(nfloors, ncon)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()?;
    let plant = model.generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)?;

    // 3. H-infinity synthesis; every level is verified on the closed loop
    let sol = hinfsyn(&plant, nmeas, ncon, &HinfOptions::default())?;
    println!(
        "hinf-sync: gamma_opt {:.4}, controller level {:.4}, achieved closed-loop norm {:.4} \
         (independent), controller order {}",
        sol.gamma_opt,
        sol.gamma,
        sol.achieved_norm,
        sol.controller.nstates()
    );

    // 4. El Centro 1940 N-S (m/s^2 at 0.01 s), unscaled
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../records/RSN6_IMPVALL_ELC180.AT2");
    let record = Record::read_at2(&path)?;
    let excitation = Disturbance::ground(record.dt, record.accel_mps2.clone());
    println!(
        "El Centro: {} samples at {} s, PGA {:.3} m/s^2",
        record.accel_mps2.len(),
        record.dt,
        record
            .accel_mps2
            .iter()
            .fold(0.0_f64, |m, a| m.max(a.abs()))
    );

    // 5. exact closed-loop runs: uncontrolled and with the controller
    let physical = model.physical_outputs()?;
    let opts = ClosedLoopOptions::default();
    let open =
        ClosedLoop::new(&plant, nmeas, ncon, &physical, None)?.simulate(&excitation, &opts)?;
    let closed = ClosedLoop::new(&plant, nmeas, ncon, &physical, Some(&sol.controller))?
        .simulate(&excitation, &opts)?;
    let (d0, d1) = (peak_drifts(&open, nfloors)?, peak_drifts(&closed, nfloors)?);

    println!("\npeak drift per story (m)");
    println!("story  uncontrolled  hinf-sync  reduction");
    for j in 0..nfloors {
        println!(
            "{:>5}  {:>12.3e}  {:>9.3e}  {:>8.0} %",
            j + 1,
            d0[j],
            d1[j],
            100.0 * (1.0 - d1[j] / d0[j])
        );
    }
    let max = |d: &[f64]| d.iter().copied().fold(0.0_f64, f64::max);
    println!(
        "largest: {:.3e} m uncontrolled, {:.3e} m with hinf-sync ({:.0} % less)",
        max(&d0),
        max(&d1),
        100.0 * (1.0 - max(&d1) / max(&d0))
    );
    Ok(())
}

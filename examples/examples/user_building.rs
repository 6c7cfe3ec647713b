//! A building of your own: M and K from files (`examples/data/`: a 5-story shear building's
//! lumped masses as Matrix Market, its stiffness as CSV; any `.mtx`, `.csv` or `.npy`, any
//! number of degrees of freedom), devices in every story and three accelerometers, a
//! synchronised H-infinity design, and El Centro 1940 with and without it:
//! `cargo run --release --example user_building`. (`plumb experiment` does the same from a
//! `[building]` config: configs/README.md, "General buildings".)

use std::error::Error;
use std::path::Path;

use plumb_sim::{ClosedLoop, ClosedLoopOptions, Disturbance};
use plumb_structure::files::{read_building, MatrixFiles};
use plumb_structure::{Actuators, Damping, Floor, Sensor};
use plumb_sync::{Alpha, RegulatedOutputs};
use plumb_synthesis::{hinfsyn, HinfOptions};

fn main() -> Result<(), Box<dyn Error>> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let files = MatrixFiles {
        m: data.join("user5_mass.mtx"),
        k: data.join("user5_stiffness.csv"),
        c: None, // Rayleigh damping below instead
        r: None, // every dof moves with the ground
    };
    let floors = (0..5)
        .map(|i| Floor::dof(format!("floor {}", i + 1), i))
        .collect();
    let heights = [4.2, 3.6, 3.6, 3.6, 3.6];
    let rayleigh = Damping::Rayleigh {
        ratio_i: 0.02,
        mode_i: 1,
        ratio_j: 0.02,
        mode_j: 3,
    };
    let building = read_building(&files, floors, &heights, &rayleigh)?;

    // one device per story (controls in MN), accelerometers on floors 1, 3, 5
    let actuators = Actuators::inter_story_devices(5, &[1, 2, 3, 4, 5], &[1; 5], 1e6)?;
    let sensors: Vec<Sensor> = [1, 3, 5]
        .map(|f| Sensor::absolute_acceleration(f, 0.01))
        .into();
    let model = building.model(&actuators, &sensors)?;
    let (nmeas, ncon) = (model.nsensors(), model.ncontrols());

    // z = [100 (I + T) q; u]: the synchronised drifts and the effort
    let reg = RegulatedOutputs::new(5, ncon)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()?;
    let plant =
        model.generalised_plant(&[], &model.lift_floor_rows(&reg.c1)?, &reg.d12, &reg.names)?;
    let sol = hinfsyn(&plant, nmeas, ncon, &HinfOptions::default())?;
    println!(
        "{} dofs; hinf-sync gamma {:.4} (gamma_opt {:.4})",
        building.ndof(),
        sol.gamma,
        sol.gamma_opt
    );

    // El Centro 1940 N-S, the exact closed loop with and without the controller
    let record = plumb_excitation::default_record()?;
    let ground = Disturbance::ground(record.dt, record.accel_mps2.clone());
    let physical = model.physical_outputs()?;
    let peak_ratio = |k| -> Result<f64, Box<dyn Error>> {
        let h = ClosedLoop::new(&plant, nmeas, ncon, &physical, k)?
            .simulate(&ground, &ClosedLoopOptions::default())?;
        let story = |j: usize| {
            h.signal(&format!("drift_story{j}"))
                .map(|d| d.iter().fold(0.0f64, |m, v| m.max(v.abs())) / heights[j - 1])
        };
        Ok((1..=5)
            .map(story)
            .collect::<Result<Vec<_>, _>>()?
            .into_iter()
            .fold(0.0, f64::max))
    };
    let (open, closed) = (peak_ratio(None)?, peak_ratio(Some(&sol.controller))?);
    println!(
        "peak drift ratio: {open:.3e} uncontrolled, {closed:.3e} with hinf-sync ({:.0} % less)",
        100.0 * (1.0 - closed / open)
    );
    Ok(())
}

//! The histories of a run: the recorded signals every output and assessment reads (below
//! the runs that fill them and the loops that record them).

use crate::config::Quantity;

/// The unit of the story drift rates every loop records (plumb-structure's `drift_rates`,
/// `drift_rate_story<j>`), for the power criterion.
pub const DRIFT_RATE_UNIT: &str = "m/s";

/// One quantity of a run, one signal per floor (or story), floor 1 first.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct QuantityHistory {
    pub quantity: Quantity,
    /// The unit of every signal (from the simulation's outputs).
    pub unit: String,
    /// The signals' names in the history files (without the unit).
    pub names: Vec<String>,
    /// The samples of each signal.
    pub values: Vec<Vec<f64>>,
}

/// One recorded signal with its name (without the unit) and unit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct NamedSignal {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
}

/// The histories of a run: every [`Quantity`], in the order of [`Quantity::ALL`], and the
/// signals the history files carry beside them.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunHistory {
    pub t: Vec<f64>,
    pub quantities: Vec<QuantityHistory>,
    /// Floor velocities relative to the ground (m/s), floor 1 first (`vel_floor<i>`).
    pub velocity: Vec<Vec<f64>>,
    /// Story drift rates with every input acting (m/s), story 1 first (plumb-sim's rates of
    /// plumb-structure's `drift_rates`, `drift_rate_story<j>`): what the power criterion
    /// reads. Not written to the history files.
    #[serde(default)]
    pub drift_rate: Vec<Vec<f64>>,
    /// The ground acceleration (m/s^2); empty when the history was built without the
    /// excitation ([`history`] alone).
    pub ground: Vec<f64>,
    /// The controls u as applied, in control units, one per actuator (`u_story<j>`).
    pub controls: Vec<NamedSignal>,
    /// The measurements y of the plant (those the controller reads, noise included;
    /// `y_<measurement>`); empty for [`history`] alone.
    pub measurements: Vec<NamedSignal>,
}

impl RunHistory {
    /// Drops the samples (names, units and one empty column per signal stay, so a cleared
    /// history still has a column per name): a run whose history no output needs.
    pub fn clear(&mut self) {
        self.t.clear();
        self.quantities
            .iter_mut()
            .for_each(|q| q.values.iter_mut().for_each(Vec::clear));
        self.velocity.iter_mut().for_each(Vec::clear);
        self.drift_rate.iter_mut().for_each(Vec::clear);
        self.ground.clear();
        self.controls.iter_mut().for_each(|c| c.values.clear());
        self.measurements.iter_mut().for_each(|c| c.values.clear());
    }

    /// One quantity.
    pub fn get(&self, q: Quantity) -> &QuantityHistory {
        let i = Quantity::ALL.iter().position(|x| *x == q).unwrap_or(0);
        &self.quantities[i]
    }
}

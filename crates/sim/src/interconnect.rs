//! The pieces of a closed loop: generalised plant P (w, u -> z, y), the building's
//! physical-output system (inputs [ground acceleration; u], same state as P), and a controller
//! u = K y (positive feedback, as hinfsyn returns it); plus the loop's disturbance w.

use faer::Mat;
use plumb_dense::max_abs;
use plumb_lti::{Partitioned, StateSpace};

use crate::inputs::{check_channels, check_dt};
use crate::SimError;

/// A w channel of the generalised plant, by index or by input name.
#[derive(Debug, Clone, PartialEq)]
pub enum Channel {
    /// 0-based index among the w inputs.
    Index(usize),
    /// The plant's input name.
    Name(String),
}

/// The disturbance w of a closed-loop run: ground acceleration and other w channels, all sampled at
/// `dt` from t = 0 and equally long. Unlisted w channels are zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    /// Sample step (s).
    pub dt: f64,
    /// Ground acceleration samples (m/s^2), fed to the ground w channel and to the physical
    /// outputs' ground input.
    pub ground: Vec<f64>,
    /// Other w channels (f(t), sensor noise, ...).
    pub channels: Vec<(Channel, Vec<f64>)>,
}

impl Disturbance {
    /// Ground acceleration only.
    pub fn ground(dt: f64, ground: Vec<f64>) -> Self {
        Self {
            dt,
            ground,
            channels: Vec::new(),
        }
    }

    /// Adds a w channel.
    pub fn with_channel(mut self, channel: Channel, samples: Vec<f64>) -> Self {
        self.channels.push((channel, samples));
        self
    }

    /// Number of samples.
    pub fn nsamples(&self) -> usize {
        self.ground.len()
    }
}

/// Validated loop data shared by the linear and nonlinear closed loops.
#[derive(Debug, Clone)]
pub(crate) struct Loop {
    pub p: Partitioned,
    pub w_names: Vec<String>,
    pub u_names: Vec<String>,
    pub y_names: Vec<String>,
    pub z_names: Vec<String>,
    /// Controller (Ak, Bk, Ck, Dk); a zero gain when uncontrolled.
    pub k: StateSpace,
    /// Physical outputs: C (np x nx), D ground column (np), D force (np x nu).
    pub c_phys: Mat<f64>,
    pub d_ground: Vec<f64>,
    pub d_force: Mat<f64>,
    pub phys_names: Vec<String>,
    pub phys_units: Vec<String>,
    pub ground_channel: usize,
}

/// `max |A - B| / max |A|` (`max |A - B|` for a zero A).
fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let num = max_abs(a - b);
    let den = max_abs(a);
    if den == 0.0 {
        num
    } else {
        num / den
    }
}

/// Default units of the physical outputs, by the layout [q; q'; abs acc; drift; story force]
/// of plumb-structure's `physical_outputs()` (nf = nstates / 2 rows each, the rest force in N).
pub(crate) fn default_phys_units(np: usize, nx: usize) -> Vec<String> {
    let nf = nx / 2;
    if nf == 0 || np < 4 * nf {
        return vec![String::new(); np];
    }
    (0..np)
        .map(|i| {
            match i / nf {
                0 => "m",
                1 => "m/s",
                2 => "m/s^2",
                3 => "m",
                _ => "N",
            }
            .to_string()
        })
        .collect()
}

impl Loop {
    pub fn new(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: Option<&StateSpace>,
        ground_channel: usize,
    ) -> Result<Self, SimError> {
        let p = plant.partition(nmeas, ncon)?;
        let (nx, nw, nu, ny) = (plant.nstates(), p.nw(), p.nu(), p.ny());
        if ground_channel >= nw {
            return Err(SimError::Index {
                what: "ground w channel",
                index: ground_channel,
                available: nw,
            });
        }
        if physical.nstates() != nx {
            return Err(SimError::Interconnection {
                what: "physical outputs",
                detail: format!(
                    "{} states, the plant has {nx}: they must share the state [q; q']",
                    physical.nstates()
                ),
            });
        }
        if physical.ninputs() != 1 + nu {
            return Err(SimError::Interconnection {
                what: "physical outputs",
                detail: format!(
                    "{} inputs, expected [ground; u] = {}",
                    physical.ninputs(),
                    1 + nu
                ),
            });
        }
        let da = rel_diff(&plant.a, &physical.a);
        if da > 1e-9 {
            return Err(SimError::Interconnection {
                what: "physical outputs",
                detail: format!(
                    "A differs from the plant's A by {da:e} (relative): not the same state"
                ),
            });
        }
        let k = match controller {
            Some(k) => {
                if k.ninputs() != ny || k.noutputs() != nu {
                    return Err(SimError::Interconnection {
                        what: "controller",
                        detail: format!(
                            "maps {} inputs to {} outputs; the plant has {ny} measurements and {nu} controls",
                            k.ninputs(),
                            k.noutputs()
                        ),
                    });
                }
                k.clone()
            }
            None => StateSpace::gain(Mat::zeros(nu, ny))?,
        };
        let np = physical.noutputs();
        let m_w = plant.ninputs() - ncon;
        Ok(Self {
            c_phys: physical.c.clone(),
            d_ground: (0..np).map(|i| physical.d[(i, 0)]).collect(),
            d_force: Mat::from_fn(np, nu, |i, j| physical.d[(i, 1 + j)]),
            phys_names: physical.output_names.clone(),
            phys_units: default_phys_units(np, nx),
            w_names: plant.input_names[..m_w].to_vec(),
            u_names: plant.input_names[m_w..].to_vec(),
            y_names: plant.output_names[plant.noutputs() - nmeas..].to_vec(),
            z_names: plant.output_names[..plant.noutputs() - nmeas].to_vec(),
            p,
            k,
            ground_channel,
        })
    }

    pub fn nx(&self) -> usize {
        self.p.a.nrows()
    }
    pub fn nk(&self) -> usize {
        self.k.nstates()
    }

    /// The w samples (one Vec per w channel) of an excitation; ground into its channel.
    pub fn w_samples(&self, ex: &Disturbance) -> Result<Vec<Vec<f64>>, SimError> {
        check_dt(ex.dt, "excitation dt")?;
        let n = ex.ground.len();
        if n < 2 {
            return Err(SimError::InputLength {
                what: "ground acceleration",
                channel: 0,
                expected: 2,
                found: n,
            });
        }
        check_channels(&[&ex.ground], "ground acceleration", Some(n))?;
        let nw = self.p.nw();
        let mut w = vec![vec![0.0; n]; nw];
        w[self.ground_channel].clone_from(&ex.ground);
        for (c, s) in &ex.channels {
            let idx = match c {
                Channel::Index(i) => {
                    if *i >= nw {
                        return Err(SimError::Index {
                            what: "w channel",
                            index: *i,
                            available: nw,
                        });
                    }
                    *i
                }
                Channel::Name(name) => {
                    self.w_names.iter().position(|x| x == name).ok_or_else(|| {
                        SimError::UnknownSignal {
                            what: "w channel",
                            name: name.clone(),
                        }
                    })?
                }
            };
            if idx == self.ground_channel {
                return Err(SimError::InvalidOption {
                    what: "excitation channels",
                    detail: format!("channel {idx} is the ground channel; give it as `ground`"),
                });
            }
            check_channels(&[s], "excitation channel", Some(n)).map_err(|e| match e {
                SimError::InputLength {
                    what,
                    expected,
                    found,
                    ..
                } => SimError::InputLength {
                    what,
                    channel: idx,
                    expected,
                    found,
                },
                SimError::NonFinite { what, sample, .. } => SimError::NonFinite {
                    what,
                    channel: idx,
                    sample,
                },
                e => e,
            })?;
            w[idx].clone_from(s);
        }
        Ok(w)
    }
}

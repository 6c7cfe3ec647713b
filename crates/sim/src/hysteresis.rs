//! Yielding stories: Bouc-Wen hysteretic restoring forces (Wen, "Method for random
//! vibration of hysteretic systems", J. Eng. Mech. Div. 102(2) (1976) 249-263; Baber & Wen,
//! "Random vibration of hysteretic, degrading systems", J. Eng. Mech. Div. 107(6) (1981)
//! 1069-1087, without degradation):
//!
//! ```text
//!   f  = alpha k d + (1 - alpha) k d_y z
//!   z' = (A - (beta sign(d' z) + gamma) |z|^n) d' / d_y
//! ```
//!
//! with `d` the story drift, `k` the elastic story stiffness, `d_y` the yield drift (yield
//! strength `k d_y`), `alpha` the post-yield stiffness ratio and `A`, `beta`, `gamma`, `n` the
//! shape (`z` tends to `(A / (beta + gamma))^(1/n)` under monotonic loading; larger `n`
//! yields more sharply). For `A = 1` and `beta + gamma = 1` the story yields at `f = k d_y`
//! when `alpha = 0`.
//!
//! Dissipated hysteretic energy: the work of the hysteretic part of `f` less what `z` stores,
//! `E_h = (1 - alpha) k d_y (integral of z d' dt - d_y z^2 / (2 A))`, whose rate
//! `(1 - alpha) k d_y z d' (beta sign(d' z) + gamma) |z|^n / A` is non-negative whenever
//! `beta >= |gamma|` (thermodynamically admissible shapes).
//!
//! In a closed loop ([`crate::EvaluationLoop::with_stories`]) the linear plant keeps its
//! elastic story stiffness `k d`; the stories add the deficit `r = k d - f =
//! (1 - alpha) k (d - d_y z)` as a story force: it enters the state, the measurements and the
//! physical outputs like an inter-story actuator of one newton per unit in each story.

use faer::Mat;

use crate::mr_damper::abs_pow;
use crate::{Disturbance, SimError};

/// Bouc-Wen shape parameters. The default, `A = 1`, `beta = gamma = 0.5`, `n = 2`, is the
/// usual symmetric smooth shape (e.g. the Bouc-Wen examples of OpenSees' `BoucWen` material
/// with its defaults `beta = gamma = 0.5`); `n` from 1 (smooth) to 20 (nearly bilinear).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoucWenShape {
    pub a: f64,
    pub beta: f64,
    pub gamma: f64,
    pub n: f64,
}

impl Default for BoucWenShape {
    fn default() -> Self {
        Self {
            a: 1.0,
            beta: 0.5,
            gamma: 0.5,
            n: 2.0,
        }
    }
}

/// One yielding story.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoucWenStory {
    /// Elastic story stiffness `k` (N/m).
    pub stiffness: f64,
    /// Yield drift `d_y` (m).
    pub yield_drift: f64,
    /// Post-yield stiffness ratio `alpha` (0 to 1).
    pub post_yield_ratio: f64,
    /// Shape parameters.
    pub shape: BoucWenShape,
}

impl BoucWenStory {
    /// A story from its stiffness (N/m), yield drift (m) and post-yield ratio, default shape.
    pub fn new(stiffness: f64, yield_drift: f64, post_yield_ratio: f64) -> Self {
        Self {
            stiffness,
            yield_drift,
            post_yield_ratio,
            shape: BoucWenShape::default(),
        }
    }

    /// A story from its yield strength `f_y = k d_y` (N) instead of the yield drift.
    pub fn from_yield_strength(stiffness: f64, yield_strength: f64, post_yield_ratio: f64) -> Self {
        Self::new(stiffness, yield_strength / stiffness, post_yield_ratio)
    }

    /// With another shape.
    pub fn with_shape(mut self, shape: BoucWenShape) -> Self {
        self.shape = shape;
        self
    }

    /// Yield strength `k d_y` (N).
    pub fn yield_strength(&self) -> f64 {
        self.stiffness * self.yield_drift
    }

    pub(crate) fn validate(&self, story: usize) -> Result<(), SimError> {
        let bad = |what: &str, v: f64, why: &str| SimError::InvalidOption {
            what: "yielding story",
            detail: format!("story {story}: {what} = {v} {why}"),
        };
        for (what, v) in [
            ("stiffness", self.stiffness),
            ("yield_drift", self.yield_drift),
            ("A", self.shape.a),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(what, v, "must be finite and positive"));
            }
        }
        let alpha = self.post_yield_ratio;
        if !(alpha.is_finite() && (0.0..=1.0).contains(&alpha)) {
            return Err(bad("post_yield_ratio", alpha, "must be in [0, 1]"));
        }
        let (beta, gamma, n) = (self.shape.beta, self.shape.gamma, self.shape.n);
        if !(beta.is_finite() && gamma.is_finite() && beta + gamma > 0.0) {
            return Err(bad(
                "beta + gamma",
                beta + gamma,
                "must be finite and positive (z bounded)",
            ));
        }
        if !(n.is_finite() && n >= 1.0) {
            return Err(bad("n", n, "must be finite and at least 1"));
        }
        Ok(())
    }

    /// The restoring force `f` (N) at drift `d` (m) and hysteretic variable `z`.
    #[inline]
    pub fn force(&self, d: f64, z: f64) -> f64 {
        let (k, a) = (self.stiffness, self.post_yield_ratio);
        a * k * d + (1.0 - a) * k * self.yield_drift * z
    }

    /// `z'` at `z` and drift rate `dd` (m/s).
    #[inline]
    pub fn z_rate(&self, z: f64, dd: f64) -> f64 {
        let s = &self.shape;
        let sign = if dd * z > 0.0 {
            1.0
        } else if dd * z < 0.0 {
            -1.0
        } else {
            0.0
        };
        (s.a - (s.beta * sign + s.gamma) * abs_pow(z.abs(), s.n)) * dd / self.yield_drift
    }

    /// Rate of dissipated hysteretic energy (W) at `z` and drift rate `dd`: `(1 - alpha) k d_y
    /// (z d' - d_y z z' / A)`.
    #[inline]
    pub fn dissipation_rate(&self, z: f64, dd: f64) -> f64 {
        let (k, a, dy) = (self.stiffness, self.post_yield_ratio, self.yield_drift);
        (1.0 - a) * k * dy * (z * dd - dy * z * self.z_rate(z, dd) / self.shape.a)
    }
}

/// The yielding stories of an evaluation model and how their forces enter the loop. `r =
/// k d - f` (N, one per story) is the story-force deficit of the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct HystereticStories {
    /// One per story, story 1 first.
    pub stories: Vec<BoucWenStory>,
    /// Story drifts from the plant state, `d = drift x` (nstories x nstates); the drift rate
    /// driving `z` is `drift x'`, so inputs that enter the displacement rows count.
    pub drift: Mat<f64>,
    /// State derivative per newton of `r` (nstates x nstories).
    pub state_input: Mat<f64>,
    /// Measurements per newton of `r` (nmeas x nstories).
    pub measurement_input: Mat<f64>,
    /// Physical outputs per newton of `r` (nphysical x nstories).
    pub physical_input: Mat<f64>,
}

impl HystereticStories {
    /// Number of stories.
    pub fn nstories(&self) -> usize {
        self.stories.len()
    }

    pub(crate) fn validate(&self, nx: usize, ny: usize, np: usize) -> Result<(), SimError> {
        let ns = self.stories.len();
        if ns == 0 {
            return Err(SimError::InvalidOption {
                what: "yielding stories",
                detail: "no stories".into(),
            });
        }
        for (i, s) in self.stories.iter().enumerate() {
            s.validate(i + 1)?;
        }
        for (what, m, r, c) in [
            ("drift", &self.drift, ns, nx),
            ("state_input", &self.state_input, nx, ns),
            ("measurement_input", &self.measurement_input, ny, ns),
            ("physical_input", &self.physical_input, np, ns),
        ] {
            if m.nrows() != r || m.ncols() != c {
                return Err(SimError::InvalidOption {
                    what: "yielding stories",
                    detail: format!("{what} is {}x{}, expected {r}x{c}", m.nrows(), m.ncols()),
                });
            }
            for j in 0..c {
                for i in 0..r {
                    if !m[(i, j)].is_finite() {
                        return Err(SimError::InvalidOption {
                            what: "yielding stories",
                            detail: format!("{what}[{i}, {j}] is not finite"),
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// Residual drift: the mean of `drift` over the last `window` seconds of the history `t`
/// (the whole history if it is shorter). Run the record followed by free vibration
/// ([`Disturbance::with_free_vibration`]) so the mean is taken at rest: the oscillation about
/// the permanent offset has decayed and averages out over the window.
pub fn residual_drift(t: &[f64], drift: &[f64], window: f64) -> f64 {
    let n = t.len().min(drift.len());
    if n == 0 {
        return 0.0;
    }
    let t_end = t[n - 1];
    let first = t[..n].partition_point(|&ti| ti < t_end - window);
    let first = first.min(n - 1);
    if first + 1 >= n {
        return drift[n - 1];
    }
    // Trapezoidal mean over the window.
    let mut area = 0.0;
    for k in first + 1..n {
        area += 0.5 * (t[k] - t[k - 1]) * (drift[k] + drift[k - 1]);
    }
    area / (t[n - 1] - t[first])
}

impl Disturbance {
    /// The excitation followed by `seconds` of rest (every channel zero), to let the
    /// structure come to rest for [`residual_drift`]. Rounded up to whole samples.
    pub fn with_free_vibration(mut self, seconds: f64) -> Result<Self, SimError> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(SimError::InvalidOption {
                what: "free vibration",
                detail: format!("{seconds} s must be finite and non-negative"),
            });
        }
        let extra = (seconds / self.dt).ceil() as usize;
        self.ground.resize(self.ground.len() + extra, 0.0);
        for (_, c) in &mut self.channels {
            c.resize(c.len() + extra, 0.0);
        }
        Ok(self)
    }
}

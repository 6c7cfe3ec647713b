//! Amplitude envelopes e(t) of uniformly modulated ground motion a(t) = e(t) a_s(t).

use crate::error::{check, finite, non_negative, positive, ParameterError};
use crate::record::Record;

/// An amplitude envelope, peak value 1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Envelope {
    /// e(t) = 1 (stationary motion).
    #[default]
    None,
    /// Jennings, Housner & Tsai (1968, *Simulated earthquake motions*, EERL Caltech), the
    /// trapezoid with quadratic rise and exponential decay: (t/t1)^2 for t < t1, 1 for
    /// t1 <= t <= t2, exp(-c (t - t2)) after t2. 0 <= t1 <= t2, c >= 0 (1/s).
    Jennings { t1: f64, t2: f64, c: f64 },
    /// Saragoni & Hart (1974, *Earthquake Eng. Struct. Dyn.* 2, 249-266): e(t) = a t^b
    /// exp(-c t), a > 0, b > 0, c > 0 (1/s). [`Envelope::saragoni_hart_boore`] sets a, b, c from
    /// the shape parameters of Boore (2003, *Pure Appl. Geophys.* 160, eq. 11), with peak 1.
    SaragoniHart { a: f64, b: f64, c: f64 },
}

impl Envelope {
    /// Saragoni-Hart envelope with its peak 1 at t = eps tn and value eta at t = tn (Boore 2003:
    /// b = -eps ln(eta) / (1 + eps (ln(eps) - 1)), c = b / (eps tn), a = (e / (eps tn))^b; Boore
    /// uses eps = 0.2, eta = 0.05, tn = the duration of the motion). 0 < eps < 1, 0 < eta < 1.
    pub fn saragoni_hart_boore(eps: f64, eta: f64, tn: f64) -> Result<Envelope, ParameterError> {
        check("eps", eps, eps > 0.0 && eps < 1.0, "must be in (0, 1)")?;
        check("eta", eta, eta > 0.0 && eta < 1.0, "must be in (0, 1)")?;
        positive("tn", tn)?;
        let b = -eps * eta.ln() / (1.0 + eps * (eps.ln() - 1.0));
        check(
            "b (from eps, eta)",
            b,
            b > 0.0,
            "must be positive: choose eps, eta so",
        )?;
        let c = b / (eps * tn);
        let a = (std::f64::consts::E / (eps * tn)).powf(b);
        let env = Envelope::SaragoniHart { a, b, c };
        env.validate()?;
        Ok(env)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParameterError> {
        match *self {
            Envelope::None => Ok(()),
            Envelope::Jennings { t1, t2, c } => {
                non_negative("t1", t1)?;
                check("t2", t2, t2 >= t1, "must be >= t1 and finite")?;
                non_negative("c", c)
            }
            Envelope::SaragoniHart { a, b, c } => {
                positive("a", a)?;
                positive("b", b)?;
                positive("c", c)
            }
        }
    }

    /// e(t); 0 for t < 0 except for [`Envelope::None`].
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            Envelope::None => 1.0,
            _ if t < 0.0 => 0.0,
            Envelope::Jennings { t1, t2, c } => {
                if t < t1 {
                    (t / t1).powi(2)
                } else if t <= t2 {
                    1.0
                } else {
                    (-c * (t - t2)).exp()
                }
            }
            Envelope::SaragoniHart { a, b, c } => {
                if t == 0.0 {
                    0.0
                } else {
                    // a t^b e^{-ct} in logs, safe for large t
                    (a.ln() + b * t.ln() - c * t).exp()
                }
            }
        }
    }

    /// The record modulated by this envelope.
    pub fn apply(&self, record: &Record) -> Result<Record, ParameterError> {
        self.validate()?;
        let mut out = record.clone();
        for (k, a) in out.accel_mps2.iter_mut().enumerate() {
            *a *= self.value(k as f64 * record.dt);
        }
        if let Some(v) = out.accel_mps2.iter().find(|v| !v.is_finite()) {
            finite("enveloped sample", *v)?;
        }
        Ok(out)
    }
}

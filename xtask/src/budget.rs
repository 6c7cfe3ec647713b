//! Peak memory and compute time of an experiment, estimated from the validated config before
//! any work, and compared with the memory available and a time ceiling (issue 31 item 5).
//!
//! Both are order-of-magnitude estimates (configs/README.md, "Limits"): they exist to refuse
//! a study that cannot finish (a million stories of history in memory, a week of CPU), not to
//! predict a run's cost. The memory estimate counts what the runner holds at once: every
//! run's history (all are kept until written), the IDA suite's motions, the Monte Carlo and
//! fragility tables, and per worker thread the buffers of one design and one simulation. The
//! time estimate counts operations (a simulation step of a closed loop of order `q` is `q^2`,
//! a design at order `q` is `q^3` per level of its search, a stability test of a perturbed
//! building `(4n)^3`) and divides by [`OPS_PER_SECOND`].

use crate::config::{ConfigError, ConfigErrorKind, Experiment, Motion, Suite};

/// Operations per second of one core, the one constant of the time estimate: calibrated on
/// `configs/paper.toml` (configs/README.md gives the measurement); good to a factor of ten.
pub const OPS_PER_SECOND: f64 = 1e9;

/// Single-core hours above which a study is refused unless raised (`[limits] hours`,
/// `--allow-large`).
pub const MAX_HOURS: f64 = crate::config::limits::MAX_HOURS;

/// Levels of a design's search (the gamma bisection of an H-infinity design, the iterations of
/// a Riccati solve), counted for every controller.
const DESIGN_LEVELS: f64 = 30.0;

/// An estimate of what an experiment costs ([`estimate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// Peak memory, bytes, and its parts (name, bytes), largest first.
    pub memory_bytes: f64,
    pub memory_parts: Vec<(&'static str, f64)>,
    /// Operations, and their parts (name, operations), largest first.
    pub operations: f64,
    pub time_parts: Vec<(&'static str, f64)>,
}

impl Cost {
    /// Single-core seconds ([`OPS_PER_SECOND`]).
    pub fn seconds(&self) -> f64 {
        self.operations / OPS_PER_SECOND
    }

    /// What dominates the memory: `"histories (1.2 GB)"`.
    pub fn memory_dominant(&self) -> String {
        self.memory_parts
            .first()
            .map_or("nothing".into(), |(k, v)| format!("{k} ({})", gb(*v)))
    }

    /// What dominates the time: `"runs (3.0 h)"`.
    pub fn time_dominant(&self) -> String {
        self.time_parts.first().map_or("nothing".into(), |(k, v)| {
            format!("{k} ({})", duration(v / OPS_PER_SECOND))
        })
    }
}

/// Bytes as gigabytes for a message.
pub fn gb(bytes: f64) -> String {
    if bytes < 1e9 {
        format!("{:.1} MB", bytes / 1e6)
    } else {
        format!(
            "{} GB",
            crate::config::num((bytes / 1e9 * 10.0).round() / 10.0)
        )
    }
}

/// Seconds for a message: `40 s`, `12 min`, `3.0 h`, `2.1e5 h`.
pub fn duration(s: f64) -> String {
    if s < 60.0 {
        format!("{s:.0} s")
    } else if s < 3600.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        let h = s / 3600.0;
        if h < 1e5 {
            format!("{h:.1} h")
        } else {
            format!("{h:.1e} h")
        }
    }
}

/// The estimate of `exp` with `threads` worker threads ([`Cost`]).
pub fn estimate(exp: &Experiment, threads: usize) -> Cost {
    let n = exp.structure.nfloors() as f64;
    let threads = threads.max(1) as f64;
    let rows = crate::out_dir::run_rows(exp);
    // the order of a closed loop: the building's 2n states, a controller of as many and an
    // observer, a delay line, the actuators
    let delay = |c: usize| {
        exp.controllers[c]
            .digital
            .as_ref()
            .map_or(0.0, |d| d.delay_samples as f64 * n)
    };
    let base = 4.0 * n + n;
    let max_delay = (0..exp.controllers.len()).map(delay).fold(0.0, f64::max);
    let q = base + max_delay;
    let design_q = 8.0 * n; // a Hamiltonian of the 4n-state design plant
    let steps = |m: &Motion| match m {
        Motion::Record { record: r, .. } => r.duration() / r.dt + 1.0,
        Motion::Stochastic {
            duration_s, dt_s, ..
        }
        | Motion::Harmonic {
            duration_s, dt_s, ..
        } => duration_s / dt_s + 1.0,
    };

    // memory, bytes
    let columns = 2.0 + 8.0 * n;
    let histories: f64 = rows.iter().map(|r| r * columns * 8.0).sum();
    let signals: f64 = exp.excitations.iter().map(|e| steps(&e.motion) * 8.0).sum();
    let designs = threads * 20.0 * design_q * design_q * 8.0;
    let simulation = threads * (q * q + 16.0 * q) * 8.0;
    let (suite, ida_mem, ida_ops) = exp.ida.as_ref().map_or((0.0, 0.0, 0.0), |i| {
        let motion_steps: f64 = match &i.suite {
            Suite::Records(r) => r.iter().map(|r| r.accel_mps2.len() as f64).sum(),
            Suite::Stochastic { grid, count, .. } => grid.n as f64 * *count as f64,
        };
        let analyses = i.intensities_g.len() as f64 * i.controllers.len() as f64;
        let kept = analyses * i.suite.len() as f64 * n * 8.0 * 4.0;
        let nonlinear = if i.yielding { 5.0 } else { 1.0 };
        let buildings = match (&i.fragility, &exp.monte_carlo) {
            (Some(f), Some(m)) if f.monte_carlo => 1.0 + m.samples as f64,
            _ => 1.0,
        };
        (
            motion_steps * 8.0,
            kept * buildings,
            analyses * motion_steps * buildings * q * q * nonlinear,
        )
    });
    let (mc_mem, mc_ops) = exp.monte_carlo.as_ref().map_or((0.0, 0.0), |m| {
        let c = m.controllers.len() as f64;
        let r = steps(&exp.excitations[m.excitation].motion);
        (
            m.samples as f64 * c * n * 8.0 * 8.0,
            m.samples as f64 * c * (r * q * q + 10.0 * q.powi(3)),
        )
    });
    let (frag_mem, frag_ops) = exp.controller_fragility.as_ref().map_or((0.0, 0.0), |f| {
        let c = exp.controllers.len() as f64;
        // a bisection level tests the random points and vertices until the first unstable
        // one (half of them on average), each an eigenvalue test of the 4n-state loop
        let tests = 0.5 * (f.random_points + f.max_vertices) as f64 * f.bisection_steps as f64;
        (
            f.buildings as f64 * c * (n + 4.0) * 8.0,
            f.buildings as f64 * c * tests * (4.0 * n).powi(3),
        )
    });
    let tradeoff_ops = exp.tradeoff.as_ref().map_or(0.0, |t| {
        let points =
            (t.effort_weights.len().max(1) * t.alphas.len().max(1) * t.controllers.len()) as f64;
        let r = steps(&exp.excitations[t.excitation].motion);
        points * (DESIGN_LEVELS * design_q.powi(3) + r * q * q)
    });
    let mut memory_parts = vec![
        ("histories of the runs (kept until written)", histories),
        ("excitation signals", signals),
        ("IDA suite motions", suite),
        ("IDA results", ida_mem),
        ("Monte Carlo results", mc_mem),
        ("controller-fragility results", frag_mem),
        ("design matrices (per thread)", designs),
        ("simulation buffers (per thread)", simulation),
    ];
    // the process itself: code, records read, tables of the report
    let memory_bytes = 64e6 + memory_parts.iter().map(|(_, v)| v).sum::<f64>();

    // time, operations
    let runs: f64 = exp
        .runs
        .iter()
        .zip(&rows)
        .map(|(k, r)| {
            let q = base + delay(k.controller);
            r * q * q
        })
        .sum();
    let design_ops = exp.controllers.len() as f64 * DESIGN_LEVELS * design_q.powi(3);
    let mut time_parts = vec![
        ("simulations of the runs", runs),
        ("controller designs", design_ops),
        ("Monte Carlo samples", mc_ops),
        ("IDA analyses", ida_ops),
        ("controller-fragility tests", frag_ops),
        ("trade-off points", tradeoff_ops),
    ];
    let operations = time_parts.iter().map(|(_, v)| v).sum();
    let by_size = |a: &(&str, f64), b: &(&str, f64)| b.1.total_cmp(&a.1);
    memory_parts.sort_by(by_size);
    time_parts.sort_by(by_size);
    memory_parts.retain(|(_, v)| *v > 0.0);
    time_parts.retain(|(_, v)| *v > 0.0);
    Cost {
        memory_bytes,
        memory_parts,
        operations,
        time_parts,
    }
}

/// The memory available for a new process, bytes: Linux's `MemAvailable` of `/proc/meminfo`;
/// `None` where the system does not say (the check is then skipped).
pub fn memory_available() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Refuses, before any work, a study whose estimated peak memory exceeds the memory available
/// (`available`, or `[limits] memory_gb` where given; `--allow-large` skips the check) or whose
/// single-core time exceeds [`MAX_HOURS`] (or `[limits] hours`; `--allow-large` skips it).
pub fn check(exp: &Experiment, cost: &Cost, available: Option<f64>) -> Result<(), ConfigError> {
    let b = &exp.budget;
    let fail = |field: &str, message: String, hint: &str| ConfigError {
        file: exp.source.clone(),
        line: b.line.unwrap_or(1),
        column: 1,
        field: field.into(),
        kind: ConfigErrorKind::Invalid,
        message,
        hint: Some(hint.into()),
    };
    if !b.allow_large {
        let cap = b.memory_gb.map(|g| g * 1e9).or(available);
        if let Some(cap) = cap {
            if cost.memory_bytes > cap {
                let against = match b.memory_gb {
                    Some(_) => format!("the limit `[limits] memory_gb` of {}", gb(cap)),
                    None => format!("the {} of memory available", gb(cap)),
                };
                return Err(fail(
                    "limits.memory_gb",
                    format!(
                        "the study is estimated to hold {} in memory at once, mostly {}, beyond {against}; refusing to start",
                        gb(cost.memory_bytes),
                        cost.memory_dominant()
                    ),
                    "make it smaller (fewer or shorter runs, a coarser step, fewer samples or motions), run it in shards, or raise the limit with `[limits] memory_gb = ...` or --allow-large (configs/README.md)",
                ));
            }
        }
        let hours = b.hours.unwrap_or(MAX_HOURS);
        if cost.seconds() > hours * 3600.0 {
            return Err(fail(
                "limits.hours",
                format!(
                    "the study is estimated at {} of single-core compute, mostly {}, beyond plumb's limit of {} h; refusing to start",
                    duration(cost.seconds()),
                    cost.time_dominant(),
                    crate::config::num(hours)
                ),
                "make it smaller, run it in shards (plumb slurm), or raise the limit with `[limits] hours = ...` or --allow-large (configs/README.md)",
            ));
        }
    }
    Ok(())
}

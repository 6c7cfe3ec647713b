//! Sharded runs and their merge.
//!
//! `plumb experiment x.toml --shard K/N --out DIR` designs every controller, runs the K-th of N
//! slices of the experiment's units ([`crate::units`]: every N-th unit from the K-th) and
//! writes `DIR/shard-K-of-N.json`: a self-describing partial result with the config's text and
//! hash (of the text and of every record it reads), plumb's version, the designs' outputs and
//! hash, and each unit's id, seed and result. Numbers are written as JSON with the shortest
//! round-trip formatting (ryu) and read back with correct rounding (serde_json's
//! `float_roundtrip`), so they come back bit for bit.
//!
//! `plumb merge DIR... --out OUT` reads every `shard-*.json` of the folders (or the files
//! given), checks that they come from the same config, records, designs and plumb version and
//! that every unit is present exactly once (else an error naming what is missing or doubled,
//! and nothing is written), and writes the same outputs as an unsharded run
//! ([`crate::runner::write_results`]).
//!
//! A general-building experiment (`[building]`) with `[ida]` shards its IDA units the same way
//! ([`general`]).

pub mod general;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::config::{self, Experiment, FigureKind, Motion, Suite};
use crate::output::write::DesignOutputs;
use crate::output::{self, write};
use crate::runner::{self, Completed, RunOptions};
use crate::units::{self, Outcome, Unit};
use crate::Error;

/// The most shards (array tasks): Slurm's own bound on `MaxArraySize` (4000001, so indices up
/// to 4000000).
pub const MAX_TASKS: usize = 4_000_000;

/// `format` of a partial result.
pub const FORMAT: &str = "plumb-shard";
/// Its version; a merge accepts this one only (2: runs, designs and Monte Carlo samples carry
/// their status, trade-off points may have failed, IDA analyses may collapse; 3: the unit
/// results' hash `units_hash`).
pub const FORMAT_VERSION: u32 = 3;
/// plumb's version, recorded in every shard.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Shard K of N (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    pub k: usize,
    pub n: usize,
}

impl ShardSpec {
    /// `K/N` with 1 <= K <= N.
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!("`{text}` is not K/N with 1 <= K <= N (e.g. 2/8)");
        let (k, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || k > n {
            return Err(bad());
        }
        if n > MAX_TASKS {
            return Err(format!(
                "`{text}`: at most {} shards (Slurm's largest array)",
                MAX_TASKS
            ));
        }
        Ok(Self { k, n })
    }

    /// The shard of a Slurm array task: `SLURM_ARRAY_TASK_ID` (offset by
    /// `SLURM_ARRAY_TASK_MIN`, so `--array=0-7` and `--array=1-8` both work) of
    /// `SLURM_ARRAY_TASK_COUNT`; `None` outside an array job.
    pub fn from_slurm_env() -> Result<Option<Self>, String> {
        let var = |k: &str| std::env::var(k).ok();
        Self::from_vars(
            var("SLURM_ARRAY_TASK_ID").as_deref(),
            var("SLURM_ARRAY_TASK_COUNT").as_deref(),
            var("SLURM_ARRAY_TASK_MIN").as_deref(),
        )
    }

    /// [`ShardSpec::from_slurm_env`] from the variables' values.
    pub fn from_vars(
        id: Option<&str>,
        count: Option<&str>,
        min: Option<&str>,
    ) -> Result<Option<Self>, String> {
        let (Some(id), Some(count)) = (given(id), given(count)) else {
            return Ok(None);
        };
        let num = |name: &str, v: &str| -> Result<usize, String> {
            v.parse()
                .map_err(|_| format!("{name} = `{v}` is not a number"))
        };
        let id = num("SLURM_ARRAY_TASK_ID", id)?;
        let n = num("SLURM_ARRAY_TASK_COUNT", count)?;
        let min = match given(min) {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", m)?,
            None => usize::from(id > 0),
        };
        let k = id.checked_sub(min).map(|d| d + 1).filter(|k| *k <= n);
        match k {
            Some(k) if n > 0 && n <= MAX_TASKS => Ok(Some(Self { k, n })),
            _ => Err(format!(
                "SLURM_ARRAY_TASK_ID = {id} (min {min}) is not a task of an array of {n}: give the array as a contiguous range, e.g. --array=1-{n}"
            )),
        }
    }

    /// The partial result's file name, `shard-K-of-N.json`.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.json", self.k, self.n)
    }
}

/// A variable's value, trimmed, if it is set and not empty.
fn given(v: Option<&str>) -> Option<&str> {
    v.map(str::trim).filter(|v| !v.is_empty())
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

pub use crate::error::ShardError;

/// Checks a shard's header and each unit's result against the experiment: the shard's index
/// and count, its units (those of its slice, [`units::shard`]), each result of the unit's
/// kind, per-story and per-floor lists of the building's length, history columns of one
/// length, IDA controllers and intensities those of the config, finite numbers.
pub fn check_contents(exp: &Experiment, file: &Path, p: &Partial) -> Result<(), ShardError> {
    let all = units::all(exp);
    let header = |field: &str, what: String| ShardError::Header {
        file: file.to_owned(),
        field: field.to_owned(),
        what,
    };
    if p.shards == 0 || p.shards > MAX_TASKS || p.shard == 0 || p.shard > p.shards {
        return Err(header(
            "shard",
            format!(
                "shard {} of {} is not K of N with 1 <= K <= N <= {MAX_TASKS}",
                p.shard, p.shards
            ),
        ));
    }
    if p.units_total != all.len() {
        return Err(header(
            "units_total",
            format!("{} units, but the config has {}", p.units_total, all.len()),
        ));
    }
    // the designs: one summary and one count per controller of the config, frequency
    // responses of its controllers with a value per frequency
    let nc = exp.controllers.len();
    let d = &p.designs;
    let names: Vec<&str> = d.controllers.iter().map(|c| c.name.as_str()).collect();
    let want: Vec<&str> = exp.controllers.iter().map(|c| c.name.as_str()).collect();
    if names != want {
        return Err(header(
            "designs.controllers",
            format!("controllers {names:?}, but the config's are {want:?}"),
        ));
    }
    if d.counts.len() != nc {
        return Err(header(
            "designs.counts",
            format!(
                "{} entries, one per controller wanted ({nc})",
                d.counts.len()
            ),
        ));
    }
    for fr in &d.frequency_responses {
        finite("designs.frequency_responses.w", &fr.w).map_err(|(f, w)| header(&f, w))?;
        for (c, sigma) in &fr.curves {
            if *c >= nc || sigma.len() != fr.w.len() {
                return Err(header(
                    "designs.frequency_responses.curves",
                    format!(
                        "a curve of controller {c} with {} values for {} frequencies (the config has {nc} controllers)",
                        sigma.len(),
                        fr.w.len()
                    ),
                ));
            }
            finite("designs.frequency_responses.curves", sigma).map_err(|(f, w)| header(&f, w))?;
        }
    }
    let mine = units::shard(all.len(), p.shard, p.shards);
    if p.units.len() != mine.len() {
        return Err(header(
            "units",
            format!(
                "{} units, but shard {}/{} of {} units has {}",
                p.units.len(),
                p.shard,
                p.shards,
                all.len(),
                mine.len()
            ),
        ));
    }
    for (e, &i) in p.units.iter().zip(&mine) {
        if e.unit != all[i] || e.id != all[i].id() {
            return Err(header(
                "units",
                format!(
                    "unit {} where shard {}/{} has {}",
                    e.id,
                    p.shard,
                    p.shards,
                    all[i].id()
                ),
            ));
        }
        check_unit(exp, &e.unit, &e.result).map_err(|(field, what)| ShardError::Unit {
            file: file.to_owned(),
            unit: e.id.clone(),
            field,
            what,
        })?;
    }
    Ok(())
}

type Bad = (String, String);

/// A list of `want` values (an `what`), all finite.
fn finite_list(field: &str, v: &[f64], want: usize, what: &str) -> Result<(), Bad> {
    if v.len() != want {
        return Err((
            field.to_owned(),
            format!(
                "{} values, but the building has {want} {}",
                v.len(),
                if want == 1 {
                    what.strip_suffix("ies")
                        .map_or(what.trim_end_matches('s').to_owned(), |s| format!("{s}y"))
                } else {
                    what.to_owned()
                }
            ),
        ));
    }
    finite(field, v)
}

fn finite(field: &str, v: &[f64]) -> Result<(), Bad> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err((
            field.to_owned(),
            format!("value {i} is {}, not a finite number", v[i]),
        )),
        None => Ok(()),
    }
}

fn check_unit(exp: &Experiment, unit: &Unit, result: &Outcome) -> Result<(), Bad> {
    let n = exp.structure.nfloors();
    let kind = |want: &str| -> Bad {
        (
            "result".into(),
            format!("is not the result of a {want}, which this unit is"),
        )
    };
    match (unit, result) {
        (Unit::Run { index }, Outcome::Run(r)) => {
            if exp.runs.get(*index) != Some(&r.key) {
                return Err((
                    "result.run.key".into(),
                    "names another controller or excitation than the config's run of this unit"
                        .into(),
                ));
            }
            let s = &r.summary;
            if r.is_ok() {
                let f = |k: &str| format!("result.run.summary.{k}");
                for (k, v, what) in [
                    ("peak_displacement_m", &s.peak_displacement_m, "floors"),
                    ("peak_drift_m", &s.peak_drift_m, "stories"),
                    (
                        "peak_abs_acceleration_mps2",
                        &s.peak_abs_acceleration_mps2,
                        "floors",
                    ),
                    ("peak_force_N", &s.peak_force_n, "stories"),
                    ("rms_displacement_m", &s.rms_displacement_m, "floors"),
                ] {
                    finite_list(&f(k), v, n, what)?;
                }
                if !s.peak_coupled_error_m.is_empty() {
                    finite_list(
                        &f("peak_coupled_error_m"),
                        &s.peak_coupled_error_m,
                        n,
                        "stories",
                    )?;
                }
                for (k, v) in [
                    ("peak_force_over_capacity", &s.peak_force_over_capacity),
                    ("actuator_capacity_N", &s.actuator_capacity_n),
                ] {
                    if let Some(v) = v {
                        let vals: Vec<f64> = v.iter().flatten().copied().collect();
                        if v.len() != n {
                            return Err((
                                f(k),
                                format!("{} values, but the building has {n} stories", v.len()),
                            ));
                        }
                        finite(&f(k), &vals)?;
                    }
                }
                if !s.drift_check.is_empty() && s.drift_check.len() != n {
                    return Err((
                        f("drift_check"),
                        format!(
                            "{} rows, but the building has {n} stories",
                            s.drift_check.len()
                        ),
                    ));
                }
            }
            let h = &r.history;
            let rows = h.t.len();
            finite("result.run.history.t", &h.t)?;
            let columns = h
                .quantities
                .iter()
                .flat_map(|q| q.values.iter())
                .chain(&h.velocity)
                .chain(&h.drift_rate)
                .chain(std::iter::once(&h.ground).filter(|g| !g.is_empty()))
                .chain(h.controls.iter().chain(&h.measurements).map(|c| &c.values));
            for (j, c) in columns.enumerate() {
                if c.len() != rows {
                    return Err((
                        "result.run.history".into(),
                        format!(
                            "column {} has {} rows, the time column {rows}",
                            j + 1,
                            c.len()
                        ),
                    ));
                }
                finite("result.run.history", c)?;
            }
            for q in &h.quantities {
                if q.names.len() != q.values.len() {
                    return Err((
                        "result.run.history.quantities".into(),
                        format!("{} names for {} columns", q.names.len(), q.values.len()),
                    ));
                }
            }
            Ok(())
        }
        (Unit::Run { .. }, _) => Err(kind("run")),
        (Unit::Sample { .. }, Outcome::Sample(s)) => {
            let Some(mc) = &exp.monte_carlo else {
                return Err(kind("Monte Carlo sample"));
            };
            if s.len() != mc.controllers.len() {
                return Err((
                    "result.sample".into(),
                    format!(
                        "{} outcomes, but `monte_carlo.controllers` has {}",
                        s.len(),
                        mc.controllers.len()
                    ),
                ));
            }
            for o in s {
                if let plumb_assess::monte_carlo::SampleOutcome::Peaks(v) = o {
                    finite_list("result.sample.peaks", v, n, "stories")?;
                }
            }
            Ok(())
        }
        (Unit::Sample { .. }, _) => Err(kind("Monte Carlo sample")),
        (Unit::Tradeoff { .. }, Outcome::Tradeoff(t)) => finite(
            "result.tradeoff",
            &[
                t.value,
                t.gamma,
                t.max_peak_drift_m,
                t.max_peak_force_n,
                t.max_peak_drift_percent,
            ],
        ),
        (Unit::Tradeoff { .. }, Outcome::TradeoffFailed(_)) => Ok(()),
        (Unit::Tradeoff { .. }, _) => Err(kind("trade-off point")),
        (Unit::Ida(u), Outcome::Ida(o)) => {
            let Some(ida) = &exp.ida else {
                return Err(kind("IDA analysis"));
            };
            let want = if u.intensity.is_some() {
                1
            } else {
                ida.intensities_g.len()
            };
            check_ida(o, want, &ida.controllers)
        }
        (Unit::Ida(_), _) => Err(kind("IDA analysis")),
    }
}

/// An IDA unit's outcome: finite numbers, the drift ratios of the controllers `controllers`
/// (indices in the config, any order), `want` analyses each where the loop is stable.
fn check_ida(o: &crate::ida::IdaOutcome, want: usize, controllers: &[usize]) -> Result<(), Bad> {
    finite("result.ida.intensity_g", &[o.intensity_g, o.pga_g])?;
    let got: Vec<usize> = o.drift_ratios.iter().map(|(c, _)| *c).collect();
    let mut sorted = got.clone();
    sorted.sort_unstable();
    let mut expected = controllers.to_vec();
    expected.sort_unstable();
    if sorted != expected {
        return Err((
            "result.ida.drift_ratios".into(),
            format!(
                "controllers {got:?}, but the analysed ones are {controllers:?} (indices in the config)"
            ),
        ));
    }
    for (c, points) in &o.drift_ratios {
        let Some(points) = points else { continue };
        if points.len() != want {
            return Err((
                "result.ida.drift_ratios".into(),
                format!(
                    "controller {c}: {} intensities, but the unit has {want}",
                    points.len()
                ),
            ));
        }
        let d: Vec<f64> = points.iter().filter_map(|p| p.drift_ratio).collect();
        finite("result.ida.drift_ratios", &d)?;
    }
    Ok(())
}

/// One unit of a shard.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Entry {
    pub id: String,
    pub unit: Unit,
    pub seed: Option<u64>,
    pub result: Outcome,
}

/// A shard's partial result (`shard-K-of-N.json`); `D` what it records of the designs (the
/// shear path's outputs, a general experiment's [`general::GeneralDesigns`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial<D = DesignOutputs> {
    pub format: String,
    pub format_version: u32,
    pub plumb_version: String,
    pub experiment: String,
    /// The config path as given (summary.json's `config_file`; records resolve from it).
    pub config_file: String,
    pub config_hash: String,
    pub config_text: String,
    pub shard: usize,
    pub shards: usize,
    pub units_total: usize,
    pub designs_hash: String,
    pub designs: D,
    /// The hash of `units` (their JSON text), recomputed and checked at merge.
    #[serde(default)]
    pub units_hash: String,
    pub units: Vec<Entry>,
}

/// The hash of a shard's unit results (every number's bits through their JSON text, which
/// reads back bit for bit).
pub fn units_hash(units: &[Entry]) -> Result<String, Error> {
    let text = serde_json::to_string(units).map_err(|e| Error::Shard(format!("units: {e}")))?;
    Ok(Fnv::default().bytes(text.as_bytes()).hex())
}

/// FNV-1a, 64 bits: a stable hash (the same on every machine and Rust release).
#[derive(Debug, Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self
    }

    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.bytes(&(v.len() as u64).to_le_bytes());
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
        self
    }

    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The hash of an experiment: its file's text and every record it reads (name, step and the
/// bits of every sample), so that shards of a config whose records changed do not merge.
pub fn config_hash(exp: &Experiment, text: &str) -> String {
    let mut h = Fnv::default();
    h.bytes(text.as_bytes());
    let mut record = |r: &plumb_excitation::Record| {
        h.bytes(r.name.as_bytes()).f64s(&[r.dt]).f64s(&r.accel_mps2);
    };
    for e in &exp.excitations {
        if let Motion::Record { record: r, .. } = &e.motion {
            record(r);
        }
    }
    if let Some(Suite::Records(rs)) = exp.ida.as_ref().map(|i| &i.suite) {
        rs.iter().for_each(&mut record);
    }
    h.hex()
}

/// The hash of the designs' outputs (every number's bits through their JSON text, the
/// wall-clock times of the mu analyses left out).
pub fn designs_hash(d: &DesignOutputs) -> Result<String, Error> {
    let mut d = d.clone();
    for c in &mut d.controllers {
        c.mu = c.mu.take().map(crate::mu::without_timings);
    }
    let text = serde_json::to_string(&d).map_err(|e| Error::Shard(format!("designs: {e}")))?;
    Ok(Fnv::default().bytes(text.as_bytes()).hex())
}

/// Whether run `index`'s histories reach an output (its CSV, a time-history or a hysteresis
/// figure); a shard leaves out the samples of the others.
pub fn history_needed(exp: &Experiment, index: usize) -> bool {
    exp.write_csv
        || exp.figures.iter().any(|f| match &f.kind {
            FigureKind::TimeHistory { runs, .. } | FigureKind::Hysteresis { runs, .. } => {
                runs.contains(&index)
            }
            _ => false,
        })
}

/// Loads, validates and hashes a config file.
pub fn load(path: &Path) -> Result<(Experiment, String), Error> {
    load_with(path, &config::LoadOptions::default())
}

/// [`load`] with the command line's options (`--allow-large`), for a shear-building
/// experiment; a general-building one (`[building]`, [`crate::general`]):
/// [`Error::GeneralNotShardable`] ([`plan`] and [`run_shard`] take both).
pub fn load_with(path: &Path, opts: &config::LoadOptions) -> Result<(Experiment, String), Error> {
    let text = config::read_text(path)?;
    if crate::general::is_general(&text) {
        return Err(Error::GeneralNotShardable {
            file: path.to_owned(),
        });
    }
    let exp = config::parse_with(path, &text, opts)?;
    Ok((exp, text))
}

/// What sharding an experiment file splits: its name and its number of units.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    pub name: String,
    pub units: usize,
}

/// The [`Plan`] of the experiment in `path`, validated: a shear-building experiment's units
/// ([`units::all`]), or a general-building experiment's IDA units ([`general::all`]; one
/// without `[ida]` has none: [`Error::GeneralNotShardable`]).
pub fn plan(path: &Path, opts: &config::LoadOptions) -> Result<Plan, Error> {
    let text = config::read_text(path)?;
    if crate::general::is_general(&text) {
        let exp = general::load(path, &text)?;
        return Ok(Plan {
            name: exp.name.clone(),
            units: general::all(&exp).len(),
        });
    }
    let exp = config::parse_with(path, &text, opts)?;
    Ok(Plan {
        name: exp.name.clone(),
        units: units::all(&exp).len(),
    })
}

/// Where a shard's file goes without `--out`: `target/experiments/<name>-shards/`.
pub fn default_dir(name: &str) -> PathBuf {
    runner::default_root().join(format!("{name}-shards"))
}

/// What a shard wrote.
#[derive(Debug, Clone)]
pub struct ShardRun {
    /// The partial result's file.
    pub file: PathBuf,
    /// Its units, and how many of them did not finish (failed runs, trade-off points, Monte
    /// Carlo samples with a failed run; a failed design counts through its runs).
    pub units: usize,
    pub failed: usize,
}

/// Runs shard `spec` of the experiment in `path` and writes its partial result into `dir`.
pub fn run_shard(
    path: &Path,
    spec: ShardSpec,
    dir: &Path,
    opts: &RunOptions,
) -> Result<ShardRun, Error> {
    let text = config::read_text(path)?;
    if crate::general::is_general(&text) {
        return general::run_shard(path, text, spec, dir, opts);
    }
    let exp = config::parse_with(path, &text, &opts.load_options())?;
    if !opts.quiet {
        for w in &exp.warnings {
            eprintln!("{}", w.display(&exp.source));
        }
    }
    // the shard's file: its share of the units' results, and the designs
    let size = crate::out_dir::estimate(&exp);
    let share = (size.histories / spec.n as u64)
        .saturating_add(size.other)
        .saturating_add(size.figures / spec.n as u64);
    crate::out_dir::check_space(dir, share, &format!("shard {spec} of {}", size.parts()))
        .map_err(output::OutputError::from)?;
    let show = opts.progress && !opts.quiet;
    let prep = units::prepare(&exp, show)?;
    let all = units::all(&exp);
    let mine: Vec<Unit> = units::shard(all.len(), spec.k, spec.n)
        .into_iter()
        .map(|i| all[i])
        .collect();
    let outcomes = prep.compute_all(&mine, show)?;
    let failed = outcomes.iter().filter(|o| o.failed()).count();
    let designs = write::designs(
        &exp,
        &prep.model,
        &prep.designs,
        &prep.assessed,
        &prep.design_failures,
        &prep.loops,
    )?;
    let entries = mine
        .iter()
        .zip(outcomes)
        .map(|(u, mut result)| {
            if let (Unit::Run { index }, Outcome::Run(r)) = (u, &mut result) {
                if !history_needed(&exp, *index) {
                    r.history.clear();
                }
            }
            Entry {
                id: u.id(),
                unit: *u,
                seed: u.seed(&exp),
                result,
            }
        })
        .collect::<Vec<Entry>>();
    let partial = Partial {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        plumb_version: VERSION.into(),
        experiment: exp.name.clone(),
        config_file: exp.source.display().to_string(),
        config_hash: config_hash(&exp, &text),
        config_text: text,
        shard: spec.k,
        shards: spec.n,
        units_total: all.len(),
        designs_hash: designs_hash(&designs)?,
        designs,
        units_hash: units_hash(&entries)?,
        units: entries,
    };
    let file = write_partial(dir, spec, &partial)?;
    Ok(ShardRun {
        file,
        units: mine.len(),
        failed,
    })
}

/// Writes a partial result as `dir/shard-K-of-N.json`, atomically (a file beside it, renamed).
fn write_partial<D: Serialize>(
    dir: &Path,
    spec: ShardSpec,
    partial: &Partial<D>,
) -> Result<PathBuf, Error> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let file = dir.join(spec.file_name());
    let tmp = dir.join(format!(
        ".{}.partial-{}",
        spec.file_name(),
        crate::out_dir::unique()
    ));
    output::write_json(&tmp, partial)?;
    std::fs::rename(&tmp, &file).map_err(|e| io(&file, e))?;
    Ok(file)
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::Output(output::OutputError::Io {
        path: path.to_owned(),
        source: e,
    })
}

/// The shard files named by `inputs`: files as given, folders' `shard-*.json`, sorted.
pub fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    for p in inputs {
        if p.is_file() {
            files.push(p.clone());
            continue;
        }
        let rd = std::fs::read_dir(p).map_err(|e| {
            Error::Shard(format!(
                "`{}` is neither a shard file nor a folder: {e}",
                p.display()
            ))
        })?;
        let mut found: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|f| {
                f.is_file()
                    && f.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("shard-") && n.ends_with(".json"))
            })
            .collect();
        if found.is_empty() {
            return Err(Error::Shard(format!(
                "`{}` holds no shard files (shard-K-of-N.json)",
                p.display()
            )));
        }
        found.sort();
        files.extend(found);
    }
    files.dedup();
    Ok(files)
}

/// Reads every shard file: a `plumb-shard` of this format version, its contents matching the
/// hashes written with them (`stale`: which part does not, if any), so that an edited or
/// damaged shard is refused before anything is read from it.
fn read_partials<D: DeserializeOwned>(
    files: Vec<PathBuf>,
    stale: impl Fn(&Partial<D>) -> Result<Option<&'static str>, Error>,
) -> Result<Vec<(PathBuf, Partial<D>)>, Error> {
    let mut shards = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).map_err(|e| io(&f, e))?;
        let p: Partial<D> = serde_json::from_str(&text).map_err(|e| {
            Error::Shard(format!("`{}` is not a plumb shard file: {e}", f.display()))
        })?;
        if p.format != FORMAT || p.format_version != FORMAT_VERSION {
            return Err(Error::Shard(format!(
                "`{}` is a `{}` file of version {}; this plumb merges `{FORMAT}` version {FORMAT_VERSION}",
                f.display(),
                p.format,
                p.format_version
            )));
        }
        if let Some(what) = stale(&p)? {
            return Err(Error::Shard(format!(
                "`{}`: its {what} do not match the hash written with them: the file was edited or damaged; run its shard again",
                f.display(),
            )));
        }
        shards.push((f, p));
    }
    if shards.is_empty() {
        return Err(Error::Shard("no shard files given".into()));
    }
    Ok(shards)
}

/// The shards come from one run: this plumb's version, one config (by content and place) and
/// one set of designs.
fn check_same_run<D>(shards: &[(PathBuf, Partial<D>)]) -> Result<(), Error> {
    let Some((first_file, first)) = shards.first() else {
        return Err(Error::Shard("no shard files given".into()));
    };
    for (f, p) in shards {
        let differs = |what: &str, a: &str, b: &str| {
            Error::Shard(format!(
                "`{}` and `{}` have different {what} ({a} vs {b}): they are shards of different runs",
                first_file.display(),
                f.display()
            ))
        };
        if p.plumb_version != VERSION {
            return Err(Error::Shard(format!(
                "`{}` was written by plumb {}; this is plumb {VERSION}: merge with the plumb that ran the shards",
                f.display(),
                p.plumb_version
            )));
        }
        // one config by content and place: `sh.toml` and `./sh.toml` are one file
        let same_file = crate::out_dir::absolute(Path::new(&p.config_file))
            == crate::out_dir::absolute(Path::new(&first.config_file));
        if p.config_hash != first.config_hash || !same_file {
            return Err(differs(
                "configs",
                &format!("{} {}", first.config_file, first.config_hash),
                &format!("{} {}", p.config_file, p.config_hash),
            ));
        }
        if p.designs_hash != first.designs_hash {
            return Err(differs(
                "controller designs (a different machine or build?)",
                &first.designs_hash,
                &p.designs_hash,
            ));
        }
    }
    Ok(())
}

/// The outcomes of the experiment's units `all` (of experiment `name`), in order, from the
/// shards: each unit of the experiment, present exactly once (else an error naming what is
/// doubled, or missing and the shards that hold it).
fn fill_slots<D>(
    all: &[Unit],
    name: &str,
    shards: &[(PathBuf, Partial<D>)],
) -> Result<Vec<Outcome>, Error> {
    let index: HashMap<String, usize> = all.iter().enumerate().map(|(i, u)| (u.id(), i)).collect();
    let mut slots: Vec<Option<(usize, Outcome)>> = vec![None; all.len()];
    for (s, (f, p)) in shards.iter().enumerate() {
        for e in &p.units {
            let i = *index.get(&e.id).ok_or_else(|| {
                Error::Shard(format!(
                    "`{}`: unit {} is not a unit of experiment `{name}`",
                    f.display(),
                    e.id,
                ))
            })?;
            if all[i] != e.unit {
                return Err(Error::Shard(format!(
                    "`{}`: unit {} does not describe the experiment's unit of that id",
                    f.display(),
                    e.id
                )));
            }
            if let Some((other, _)) = &slots[i] {
                return Err(Error::Shard(format!(
                    "unit {} is doubled: in `{}` and in `{}`",
                    e.id,
                    shards[*other].0.display(),
                    f.display()
                )));
            }
            slots[i] = Some((s, e.result.clone()));
        }
    }
    let missing: Vec<usize> = (0..all.len()).filter(|&i| slots[i].is_none()).collect();
    if !missing.is_empty() {
        let ids: Vec<String> = missing.iter().take(12).map(|&i| all[i].id()).collect();
        let more = if missing.len() > ids.len() {
            format!(" and {} more", missing.len() - ids.len())
        } else {
            String::new()
        };
        let n = shards[0].1.shards;
        let hint = if shards.iter().all(|(_, p)| p.shards == n) {
            let mut absent: Vec<usize> = missing.iter().map(|&i| i % n + 1).collect();
            absent.sort_unstable();
            absent.dedup();
            let list: Vec<String> = absent.iter().map(|k| format!("{k}/{n}")).collect();
            format!("; they belong to shard(s) {}", list.join(", "))
        } else {
            String::new()
        };
        return Err(Error::Shard(format!(
            "{} of {} units missing: {}{more}{hint}",
            missing.len(),
            all.len(),
            ids.join(", ")
        )));
    }
    Ok(slots.into_iter().flatten().map(|(_, o)| o).collect())
}

/// What a merge wrote: a shear-building experiment's outputs, or a general one's.
#[derive(Debug, Clone)]
pub enum Merged {
    Shear(Box<Completed>),
    General(runner::GeneralCompleted),
}

impl Merged {
    /// The lines the merge prints.
    pub fn screen_summary(&self) -> &str {
        match self {
            Self::Shear(c) => &c.screen_summary,
            Self::General(g) => &g.screen_summary,
        }
    }

    /// Whether something did not finish (the exit status 3).
    pub fn failed(&self) -> bool {
        match self {
            Self::Shear(c) => !c.summary.failures.is_empty(),
            Self::General(g) => g.failed,
        }
    }
}

/// The config text of a shard file, read before its kind of designs is known.
#[derive(Deserialize)]
struct ConfigOf {
    config_text: String,
}

/// [`merge`] for the shards of either kind of experiment: a general-building experiment's
/// (its config has `[building]`) by [`general::merge`].
pub fn merge_any(
    inputs: &[PathBuf],
    out: Option<&Path>,
    opts: &RunOptions,
) -> Result<Merged, Error> {
    let files = shard_files(inputs)?;
    let Some(first) = files.first() else {
        return Err(Error::Shard("no shard files given".into()));
    };
    let text = std::fs::read_to_string(first).map_err(|e| io(first, e))?;
    let general = serde_json::from_str::<ConfigOf>(&text)
        .is_ok_and(|c| crate::general::is_general(&c.config_text));
    if general {
        general::merge(inputs, files, out, opts).map(Merged::General)
    } else {
        merge(inputs, out, opts).map(|c| Merged::Shear(Box::new(c)))
    }
}

/// Reads and checks the shards of `inputs` (a shear-building experiment's; [`merge_any`] takes
/// either kind) and writes the merged outputs to `out` (default: the experiment's output
/// folder). Nothing is written when a check fails.
pub fn merge(
    inputs: &[PathBuf],
    out: Option<&Path>,
    opts: &RunOptions,
) -> Result<Completed, Error> {
    let start = Instant::now();
    let files = shard_files(inputs)?;
    let shards: Vec<(PathBuf, Partial)> = read_partials(files, |p| {
        Ok(if designs_hash(&p.designs)? != p.designs_hash {
            Some("designs")
        } else if units_hash(&p.units)? != p.units_hash {
            Some("unit results")
        } else {
            None
        })
    })?;
    check_same_run(&shards)?;
    let first = &shards[0].1;
    let config_path = PathBuf::from(&first.config_file);
    let exp = config::parse_with(&config_path, &first.config_text, &opts.load_options())?;
    let hash = config_hash(&exp, &first.config_text);
    if hash != first.config_hash {
        return Err(Error::Shard(format!(
            "the records of `{}` read here differ from the shards' (hash {hash} vs {}): run the merge where the shards ran, with the same records",
            first.config_file, first.config_hash
        )));
    }
    // each shard's lengths and indices against the config, on their own: the hashes hold
    // against accidents, not against a file edited with its hashes recomputed
    for (f, p) in &shards {
        check_contents(&exp, f, p)?;
    }
    let all = units::all(&exp);
    let outcomes = fill_slots(&all, &exp.name, &shards)?;
    let signals = units::signals(&exp)?;
    let dest = out.map_or_else(
        || runner::output_dir(opts, &exp.name, false),
        Path::to_owned,
    );
    let mut read: Vec<PathBuf> = shards.iter().map(|(f, _)| f.clone()).collect();
    read.extend(inputs.iter().cloned());
    read.push(config_path.clone());
    crate::out_dir::check(&dest, &read, opts.force).map_err(output::OutputError::from)?;
    let size = crate::out_dir::estimate(&exp);
    crate::out_dir::check_space(&dest, size.total(), &size.parts())
        .map_err(output::OutputError::from)?;
    runner::write_results(&exp, &dest, opts, &first.designs, &signals, outcomes, start)
}

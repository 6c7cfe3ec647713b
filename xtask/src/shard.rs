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

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::{self, Experiment, FigureKind, Motion, Suite};
use crate::runner::{self, Completed, RunOptions};
use crate::units::{self, Outcome, Unit};
use crate::write::DesignOutputs;
use crate::{output, write, Error};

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

/// One unit of a shard.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Entry {
    pub id: String,
    pub unit: Unit,
    pub seed: Option<u64>,
    pub result: Outcome,
}

/// A shard's partial result (`shard-K-of-N.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial {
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
    pub designs: DesignOutputs,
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

/// Whether run `index`'s histories reach an output (its CSV or a time-history figure); a
/// shard leaves out the samples of the others.
fn history_needed(exp: &Experiment, index: usize) -> bool {
    exp.write_csv
        || exp.figures.iter().any(
            |f| matches!(&f.kind, FigureKind::TimeHistory { runs, .. } if runs.contains(&index)),
        )
}

/// Loads, validates and hashes a config file.
pub fn load(path: &Path) -> Result<(Experiment, String), Error> {
    load_with(path, &config::LoadOptions::default())
}

/// [`load`] with the command line's options (`--allow-large`).
pub fn load_with(path: &Path, opts: &config::LoadOptions) -> Result<(Experiment, String), Error> {
    let text = config::read_text(path)?;
    let exp = config::parse_with(path, &text, opts)?;
    Ok((exp, text))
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
    let (exp, text) = load_with(path, &opts.load_options())?;
    if !opts.quiet {
        for w in &exp.warnings {
            eprintln!("{}", w.display(&exp.source));
        }
    }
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
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let file = dir.join(spec.file_name());
    let tmp = dir.join(format!(
        ".{}.partial-{}",
        spec.file_name(),
        crate::out_dir::unique()
    ));
    output::write_json(&tmp, &partial)?;
    std::fs::rename(&tmp, &file).map_err(|e| io(&file, e))?;
    Ok(ShardRun {
        file,
        units: mine.len(),
        failed,
    })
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

/// Reads and checks the shards of `inputs` and writes the merged outputs to `out` (default:
/// the experiment's output folder). Nothing is written when a check fails.
pub fn merge(
    inputs: &[PathBuf],
    out: Option<&Path>,
    opts: &RunOptions,
) -> Result<Completed, Error> {
    let start = Instant::now();
    let files = shard_files(inputs)?;
    let mut shards: Vec<(PathBuf, Partial)> = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).map_err(|e| io(&f, e))?;
        let p: Partial = serde_json::from_str(&text).map_err(|e| {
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
        // the contents against their hashes: an edited or damaged shard is refused before
        // anything is read from it
        if designs_hash(&p.designs)? != p.designs_hash || units_hash(&p.units)? != p.units_hash {
            return Err(Error::Shard(format!(
                "`{}`: its {} do not match the hash written with them: the file was edited or damaged; run its shard again",
                f.display(),
                if designs_hash(&p.designs)? != p.designs_hash {
                    "designs"
                } else {
                    "unit results"
                }
            )));
        }
        shards.push((f, p));
    }
    let Some((first_file, first)) = shards.first() else {
        return Err(Error::Shard("no shard files given".into()));
    };
    for (f, p) in &shards {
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
    let config_path = PathBuf::from(&first.config_file);
    let exp = config::parse_with(&config_path, &first.config_text, &opts.load_options())?;
    let hash = config_hash(&exp, &first.config_text);
    if hash != first.config_hash {
        return Err(Error::Shard(format!(
            "the records of `{}` read here differ from the shards' (hash {hash} vs {}): run the merge where the shards ran, with the same records",
            first.config_file, first.config_hash
        )));
    }
    let all = units::all(&exp);
    let index: HashMap<String, usize> = all.iter().enumerate().map(|(i, u)| (u.id(), i)).collect();
    let mut slots: Vec<Option<(usize, Outcome)>> = vec![None; all.len()];
    for (s, (f, p)) in shards.iter().enumerate() {
        for e in &p.units {
            let i = *index.get(&e.id).ok_or_else(|| {
                Error::Shard(format!(
                    "`{}`: unit {} is not a unit of experiment `{}`",
                    f.display(),
                    e.id,
                    exp.name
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
        let n = first.shards;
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
    let outcomes: Vec<Outcome> = slots.into_iter().flatten().map(|(_, o)| o).collect();
    let signals = units::signals(&exp)?;
    let dest = out.map_or_else(
        || runner::output_dir(opts, &exp.name, false),
        Path::to_owned,
    );
    let mut read: Vec<PathBuf> = shards.iter().map(|(f, _)| f.clone()).collect();
    read.extend(inputs.iter().cloned());
    read.push(config_path.clone());
    crate::out_dir::check(&dest, &read, opts.force).map_err(output::OutputError::from)?;
    runner::write_results(&exp, &dest, opts, &first.designs, &signals, outcomes, start)
}

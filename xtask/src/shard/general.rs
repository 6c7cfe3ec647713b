//! Shards of a general-building experiment (`[building]`, [`crate::general`]) with `[ida]`:
//! its units are the IDA's ([`crate::general::ida::units`], the shear path's
//! [`crate::ida::IdaUnit`]s: per motion, and per intensity on a frame with hinges), sliced as
//! the shear path's ([`units::shard`]) and written in its partial-result format ([`Partial`],
//! `designs` the controllers' names and failures, `designs_hash` the designed laws' bits).
//! The merge checks the files by the shear path's rules, designs the controllers again
//! (their hash must be the shards'), runs the rest of the experiment (the fragility check and
//! the cases' runs, which are not units) and writes the outputs of an unsharded run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{
    check_same_run, fill_slots, read_partials, units_hash, Bad, Entry, Fnv, Partial, ShardRun,
    ShardSpec, FORMAT, FORMAT_VERSION, MAX_TASKS, VERSION,
};
use crate::config::Suite;
use crate::error::ShardError;
use crate::general::{self, DesignOutcome, GeneralExperiment};
use crate::ida::{IdaOutcome, IdaUnit};
use crate::runner::{GeneralCompleted, RunOptions};
use crate::units::{self, Outcome, Unit};
use crate::Error;

/// What a general shard records of the designs (their laws go into `designs_hash`): per
/// controller of the config its name and, where the design failed, why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneralDesigns {
    pub controllers: Vec<String>,
    pub failures: Vec<Option<String>>,
}

/// Loads and validates a general experiment for sharding: one with `[ida]` (its units);
/// without, [`Error::GeneralNotShardable`].
pub fn load(path: &Path, text: &str) -> Result<GeneralExperiment, Error> {
    let exp = general::config::parse(path, text)?;
    if exp.ida.is_none() {
        return Err(Error::GeneralNotShardable {
            file: path.to_owned(),
        });
    }
    Ok(exp)
}

/// The experiment's units, in order.
pub fn all(exp: &GeneralExperiment) -> Vec<Unit> {
    general::ida::units(exp)
        .into_iter()
        .map(Unit::Ida)
        .collect()
}

/// The hash of an experiment: its file's text, the building (M, K, C and the hinges), every
/// case's ground motion and every record of the IDA suite (name, step, every sample's bits).
pub fn config_hash(exp: &GeneralExperiment, text: &str) -> String {
    let mut h = Fnv::default();
    h.bytes(text.as_bytes());
    let b = &exp.building;
    for m in [b.mass(), b.stiffness(), b.damping()] {
        mat(&mut h, m);
    }
    // the hinges' data and initial state (Debug writes every number round-trip exactly)
    h.bytes(format!("{:?}", exp.plastic).as_bytes());
    for c in &exp.cases {
        h.bytes(c.name.as_bytes()).f64s(&c.ag);
    }
    if let Some(Suite::Records(rs)) = exp.ida.as_ref().map(|i| &i.suite) {
        for r in rs {
            h.bytes(r.name.as_bytes()).f64s(&[r.dt]).f64s(&r.accel_mps2);
        }
    }
    h.hex()
}

fn mat(h: &mut Fnv, m: &faer::Mat<f64>) {
    h.f64s(&[m.nrows() as f64, m.ncols() as f64]);
    for j in 0..m.ncols() {
        h.f64s(m.col_as_slice(j));
    }
}

/// The hash of the designs: every law's matrices (discrete, continuous, feedthrough), sample
/// time and unit, every summary (its mu analysis without wall-clock times) and failure.
pub fn designs_hash(designs: &[DesignOutcome]) -> Result<String, Error> {
    let mut h = Fnv::default();
    for d in designs {
        h.bytes(format!("{:?}", d.failure).as_bytes());
        if let Some(l) = &d.law {
            for m in [&l.a, &l.b, &l.c, &l.d] {
                mat(&mut h, m);
            }
            let k = &l.continuous;
            for m in [&k.a, &k.b, &k.c, &k.d] {
                mat(&mut h, m);
            }
            if let Some(f) = &l.feedthrough {
                mat(&mut h, f);
            }
            h.f64s(&[l.sample_time_s, l.unit_n]);
            h.bytes(format!("{:?}", l.method).as_bytes());
        }
        if let Some(i) = &d.info {
            let mut i = i.clone();
            i.mu = i.mu.take().map(crate::mu::without_timings);
            let text =
                serde_json::to_string(&i).map_err(|e| Error::Shard(format!("designs: {e}")))?;
            h.bytes(text.as_bytes());
        }
    }
    Ok(h.hex())
}

fn summary(exp: &GeneralExperiment, designs: &[DesignOutcome]) -> GeneralDesigns {
    GeneralDesigns {
        controllers: exp.controllers.iter().map(|c| c.name.clone()).collect(),
        failures: designs.iter().map(|d| d.failure.clone()).collect(),
    }
}

/// Runs shard `spec` of the general experiment in `path` (its text `text`) and writes its
/// partial result into `dir`: every controller designed, the shard's IDA units computed.
pub fn run_shard(
    path: &Path,
    text: String,
    spec: ShardSpec,
    dir: &Path,
    opts: &RunOptions,
) -> Result<ShardRun, Error> {
    let exp = load(path, &text)?;
    if !opts.quiet {
        for w in &exp.warnings {
            eprintln!("{}", w.display(&exp.source));
        }
    }
    let ida = exp.ida.as_ref().expect("load: [ida] given");
    let motions = general::ida::motions(ida)?;
    let designs = general::design_all(&exp);
    let all = all(&exp);
    let mine: Vec<Unit> = units::shard(all.len(), spec.k, spec.n)
        .into_iter()
        .map(|i| all[i])
        .collect();
    let ida_units: Vec<IdaUnit> = mine
        .iter()
        .filter_map(|u| match u {
            Unit::Ida(u) => Some(*u),
            _ => None,
        })
        .collect();
    let outcomes = general::ida::compute(&exp, &designs, &motions, &ida_units)?;
    let entries: Vec<Entry> = mine
        .iter()
        .zip(outcomes)
        .map(|(u, o)| Entry {
            id: u.id(),
            unit: *u,
            seed: match u {
                Unit::Ida(i) => ida.suite.seed(i.motion),
                _ => None,
            },
            result: Outcome::Ida(o),
        })
        .collect();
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
        designs: summary(&exp, &designs),
        units_hash: units_hash(&entries)?,
        units: entries,
    };
    let file = super::write_partial(dir, spec, &partial)?;
    Ok(ShardRun {
        file,
        units: mine.len(),
        failed: 0,
    })
}

/// Checks a general shard's header and each unit's result against the experiment and the
/// merge's own designs: the shard's index and count, its units (those of its slice), the
/// designs' names and failures, each result an IDA outcome of the analysed controllers (the
/// IDA controllers whose design finished) with one point per intensity of its unit.
pub fn check_contents(
    exp: &GeneralExperiment,
    designs: &GeneralDesigns,
    file: &Path,
    p: &Partial<GeneralDesigns>,
) -> Result<(), ShardError> {
    let all = all(exp);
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
    if &p.designs != designs {
        return Err(header(
            "designs",
            format!(
                "controllers {:?} with failures {:?}, but the merge designed {:?} with {:?}",
                p.designs.controllers, p.designs.failures, designs.controllers, designs.failures
            ),
        ));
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
    let ida = exp.ida.as_ref().expect("load: [ida] given");
    let analysed: Vec<usize> = ida
        .controllers
        .iter()
        .copied()
        .filter(|&c| designs.failures.get(c).is_some_and(Option::is_none))
        .collect();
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
        let unit_error = |(field, what): Bad| ShardError::Unit {
            file: file.to_owned(),
            unit: e.id.clone(),
            field,
            what,
        };
        let (Unit::Ida(u), Outcome::Ida(o)) = (&e.unit, &e.result) else {
            return Err(unit_error((
                "result".into(),
                "is not the result of an IDA analysis, which this unit is".into(),
            )));
        };
        let want = if u.intensity.is_some() {
            1
        } else {
            ida.intensities_g.len()
        };
        super::check_ida(o, want, &analysed).map_err(unit_error)?;
    }
    Ok(())
}

/// Merges the general shards `shards` (read from `files`, the `inputs` given): the checks of
/// the shear path's merge, the designs again (their hash the shards'), then the experiment's
/// other stages and its outputs into `out` (default: its output folder).
pub fn merge(
    inputs: &[PathBuf],
    files: Vec<PathBuf>,
    out: Option<&Path>,
    opts: &RunOptions,
) -> Result<GeneralCompleted, Error> {
    let start = Instant::now();
    // a general shard's `designs` holds names and failures; its laws are in `designs_hash`,
    // checked against the merge's own designs below
    let shards: Vec<(PathBuf, Partial<GeneralDesigns>)> = read_partials(files, |p| {
        Ok((units_hash(&p.units)? != p.units_hash).then_some("unit results"))
    })?;
    check_same_run(&shards)?;
    let (first_file, first) = &shards[0];
    let config_path = PathBuf::from(&first.config_file);
    let exp = load(&config_path, &first.config_text)?;
    let hash = config_hash(&exp, &first.config_text);
    if hash != first.config_hash {
        return Err(Error::Shard(format!(
            "the building or records of `{}` read here differ from the shards' (hash {hash} vs {}): run the merge where the shards ran, with the same files",
            first.config_file, first.config_hash
        )));
    }
    let dest = out.map_or_else(
        || crate::runner::output_dir(opts, &exp.name, false),
        Path::to_owned,
    );
    let mut read: Vec<PathBuf> = shards.iter().map(|(f, _)| f.clone()).collect();
    read.extend(inputs.iter().cloned());
    read.push(config_path.clone());
    crate::out_dir::check(&dest, &read, opts.force).map_err(crate::output::OutputError::from)?;
    let model = general::design_model(&exp)?;
    let t0 = Instant::now();
    let designs = general::design_all(&exp);
    let seconds_design = t0.elapsed().as_secs_f64();
    let hash = designs_hash(&designs)?;
    if hash != first.designs_hash {
        return Err(Error::Shard(format!(
            "the controller designs here differ from the shards' (hash {hash} vs {} in `{}`): merge with the plumb build, and on the kind of machine, that ran the shards",
            first.designs_hash,
            first_file.display()
        )));
    }
    let mine = summary(&exp, &designs);
    for (f, p) in &shards {
        check_contents(&exp, &mine, f, p)?;
    }
    let all = all(&exp);
    let outcomes = fill_slots(&all, &exp.name, &shards)?;
    let entries: Vec<(IdaUnit, &IdaOutcome)> = all
        .iter()
        .zip(&outcomes)
        .filter_map(|(u, o)| match (u, o) {
            (Unit::Ida(u), Outcome::Ida(o)) => Some((*u, o)),
            _ => None,
        })
        .collect();
    let res = general::finish(&exp, model, designs, seconds_design, |_| {
        Ok(general::ida::summarise(&exp, &entries))
    })?;
    crate::runner::write_general(&exp, &res, &dest, start)
}

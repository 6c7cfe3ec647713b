//! `plumb slurm x.toml --tasks N`: the sbatch scripts of a sharded study on a Slurm cluster:
//! a job array of N tasks (task K runs `plumb experiment x.toml --shard K/N`), a merge job
//! that starts only when every task has succeeded (`--dependency=afterok:<array job>`), and
//! `submit.sh`, which submits both. Everything lives in `<out>-slurm/`, beside `<out>` (never
//! in it): the scripts, `logs/` (one file per task), `shards/` (the partial results); the
//! merged results go to `<out>`.
//!
//! Every value written into a script is checked against its Slurm grammar first
//! ([`check_options`]: partition and account names, `--time` and `--mem` formats, counts
//! within bounds, `--sbatch` options without spaces or line breaks), paths are single-quoted
//! for the shell and refused when they hold a line break or another control character;
//! shard files of an earlier array with another `--tasks` are removed (only plumb's).
//!
//! Paths are written as given, after a `cd` into the folder `plumb slurm` ran in, so the
//! merged summary names the config file exactly as an unsharded run from that folder does.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::{output, Error};

/// The resources and place of the jobs.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// Number of array tasks (shards).
    pub tasks: usize,
    pub partition: Option<String>,
    /// Wall time of each task (Slurm's format: `MM`, `HH:MM:SS`, `D-HH`).
    pub time: Option<String>,
    pub cpus_per_task: Option<usize>,
    /// Memory per task (`2G`, `500M`).
    pub mem: Option<String>,
    pub account: Option<String>,
    /// More `#SBATCH` options, each as written after `#SBATCH ` (e.g. `--qos=short`).
    pub extra: Vec<String>,
    /// The merged results' folder (default: the experiment's output folder).
    pub out: Option<PathBuf>,
    /// `--allow-large`: the config is validated, and its shards and merge run, with plumb's
    /// limits at their ceilings.
    pub allow_large: bool,
}

/// The files written by [`write_scripts`].
#[derive(Debug, Clone)]
pub struct Scripts {
    pub dir: PathBuf,
    pub array: PathBuf,
    pub merge: PathBuf,
    pub submit: PathBuf,
    pub shards: PathBuf,
    pub out: PathBuf,
    /// Shard files of an earlier array with another `--tasks`, removed.
    pub stale_shards: Vec<PathBuf>,
}

/// A value in single quotes for the shell.
fn quote(p: &str) -> String {
    format!("'{}'", p.replace('\'', "'\\''"))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| {
        Error::Output(output::OutputError::Io {
            path: path.to_owned(),
            source: e,
        })
    }
}

/// `#SBATCH` lines common to both jobs (values checked by [`check_options`]).
fn common(o: &SlurmOptions, m: &mut String) {
    if let Some(p) = &o.partition {
        let _ = writeln!(m, "#SBATCH --partition={p}");
    }
    if let Some(a) = &o.account {
        let _ = writeln!(m, "#SBATCH --account={a}");
    }
    if let Some(t) = &o.time {
        let _ = writeln!(m, "#SBATCH --time={t}");
    }
    for x in &o.extra {
        let _ = writeln!(m, "#SBATCH {x}");
    }
}

pub use crate::shard::MAX_TASKS;
/// The most CPUs per task accepted.
pub const MAX_CPUS_PER_TASK: usize = 65_536;
/// The longest partition, account or `--sbatch` value accepted.
pub const MAX_VALUE_LEN: usize = 256;
/// The marker of a folder of scripts `plumb slurm` wrote.
pub const SLURM_MARKER: &str = ".plumb-slurm";

fn bad(option: &str, value: &str, why: &str) -> Error {
    Error::Shard(format!("--{option} {value:?}: {why}"))
}

/// A partition (comma-separated list allowed) or account name: letters, digits, `_`, `-`,
/// `.` (and `,` between partitions).
fn check_name(option: &str, v: &str, commas: bool) -> Result<(), Error> {
    let ok = !v.is_empty()
        && v.len() <= MAX_VALUE_LEN
        && v.split(',').all(|p| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        })
        && (commas || !v.contains(','));
    if ok {
        Ok(())
    } else {
        Err(bad(
            option,
            v,
            if commas {
                "not a Slurm partition name (letters, digits, '_', '-', '.'; several separated by ',')"
            } else {
                "not a Slurm account name (letters, digits, '_', '-', '.')"
            },
        ))
    }
}

/// Slurm's `--time` formats: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S` (minutes and
/// seconds below 60 after the first field), or `UNLIMITED` / `INFINITE`; a time of zero is
/// refused (Slurm reads it as no limit).
pub fn check_time(v: &str) -> Result<(), Error> {
    const WHY: &str =
        "not a Slurm time (M, M:S, H:M:S, D-H, D-H:M, D-H:M:S, e.g. 30, 02:00:00, 1-12)";
    if matches!(v, "UNLIMITED" | "INFINITE" | "unlimited" | "infinite") {
        return Ok(());
    }
    let num = |t: &str| -> Option<u64> {
        (!t.is_empty() && t.len() <= 9 && t.bytes().all(|b| b.is_ascii_digit()))
            .then(|| t.parse().ok())
            .flatten()
    };
    let (days, rest) = match v.split_once('-') {
        Some((d, r)) => (Some(num(d).ok_or_else(|| bad("time", v, WHY))?), r),
        None => (None, v),
    };
    let parts: Vec<u64> = rest
        .split(':')
        .map(|t| num(t).ok_or_else(|| bad("time", v, WHY)))
        .collect::<Result<_, _>>()?;
    // (hours, minutes, seconds)
    let (h, m, sec) = match (days.is_some(), parts.as_slice()) {
        (false, [m]) => (0, *m, 0),
        (false, [m, s]) => (0, *m, *s),
        (_, [h, m, s]) => (*h, *m, *s),
        (true, [h]) => (*h, 0, 0),
        (true, [h, m]) => (*h, *m, 0),
        _ => return Err(bad("time", v, WHY)),
    };
    let later = &parts[1..];
    if later.iter().any(|x| *x >= 60) || (days.is_some() && h >= 24) {
        return Err(bad("time", v, WHY));
    }
    if days.unwrap_or(0) + h + m + sec == 0 {
        return Err(bad(
            "time",
            v,
            "a time of zero is no limit to Slurm; give the wall time a task needs",
        ));
    }
    Ok(())
}

/// Slurm's `--mem`: a positive whole number with an optional unit K, M, G or T.
pub fn check_mem(v: &str) -> Result<(), Error> {
    let digits = v.trim_end_matches(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't']);
    let unit = v.len() - digits.len();
    let ok = unit <= 1
        && !digits.is_empty()
        && digits.len() <= 12
        && digits.bytes().all(|b| b.is_ascii_digit())
        && digits.parse::<u64>().is_ok_and(|x| x > 0);
    if ok {
        Ok(())
    } else {
        Err(bad(
            "mem",
            v,
            "not a Slurm memory size (a positive whole number and an optional unit K, M, G or T, e.g. 2G, 500M)",
        ))
    }
}

/// An `#SBATCH` option of `--sbatch`: starts with `-`, printable ASCII without spaces (no
/// line break can end the `#SBATCH` line).
fn check_extra(v: &str) -> Result<(), Error> {
    let ok =
        v.starts_with('-') && v.len() <= MAX_VALUE_LEN && v.bytes().all(|b| b.is_ascii_graphic());
    if ok {
        Ok(())
    } else {
        Err(bad(
            "sbatch",
            v,
            "not an sbatch option (it starts with '-' and has printable characters only, no spaces or line breaks, e.g. --qos=short)",
        ))
    }
}

/// A path written into a script: no control characters (a line break would end a comment or
/// an `#SBATCH` line and start a command).
fn check_path(what: &str, p: &Path) -> Result<(), Error> {
    let s = p.to_string_lossy();
    if s.chars().any(char::is_control) || s.contains('\u{fffd}') {
        return Err(Error::Shard(format!(
            "{what} {s:?}: has a line break, a control character or bytes that are not UTF-8, which a script cannot hold safely; use another folder"
        )));
    }
    Ok(())
}

/// A path in an `#SBATCH` line (not read by a shell, but split at spaces by sbatch, and
/// `%` and `\\` are Slurm's file-name patterns): [`check_path`] and none of those.
fn check_sbatch_path(what: &str, p: &Path) -> Result<(), Error> {
    check_path(what, p)?;
    let s = p.to_string_lossy();
    if s.chars()
        .any(|c| c.is_whitespace() || matches!(c, '%' | '\\' | '"' | '\''))
    {
        return Err(Error::Shard(format!(
            "{what} {s:?}: Slurm's #SBATCH --output cannot hold spaces, quotes, '%' or '\\'; choose an --out without them"
        )));
    }
    Ok(())
}

/// Checks every value [`write_scripts`] writes into a script.
pub fn check_options(o: &SlurmOptions) -> Result<(), Error> {
    if o.tasks == 0 || o.tasks > MAX_TASKS {
        return Err(Error::Shard(format!(
            "--tasks {}: must be between 1 and {MAX_TASKS} (Slurm's largest array)",
            o.tasks
        )));
    }
    if let Some(c) = o.cpus_per_task {
        if c == 0 || c > MAX_CPUS_PER_TASK {
            return Err(Error::Shard(format!(
                "--cpus-per-task {c}: must be between 1 and {MAX_CPUS_PER_TASK}"
            )));
        }
    }
    if let Some(p) = &o.partition {
        check_name("partition", p, true)?;
    }
    if let Some(a) = &o.account {
        check_name("account", a, false)?;
    }
    if let Some(t) = &o.time {
        check_time(t)?;
    }
    if let Some(m) = &o.mem {
        check_mem(m)?;
    }
    for x in &o.extra {
        check_extra(x)?;
    }
    Ok(())
}

/// Whether `f` is a shard file plumb wrote (`shard-K-of-N.json` whose text starts as
/// [`crate::output::write_json`] writes a shard); its N.
fn plumb_shard(f: &Path) -> Option<usize> {
    let name = f.file_name()?.to_str()?;
    let (k, n) = name
        .strip_prefix("shard-")?
        .strip_suffix(".json")?
        .split_once("-of-")?;
    let (_, n): (usize, usize) = (k.parse().ok()?, n.parse().ok()?);
    let mut head = [0u8; 64];
    let mut file = std::fs::File::open(f).ok()?;
    let got = std::io::Read::read(&mut file, &mut head).ok()?;
    let head = String::from_utf8_lossy(&head[..got]);
    head.contains(&format!("\"format\": \"{}\"", crate::shard::FORMAT))
        .then_some(n)
}

/// Removes the shards of an earlier array with another number of tasks from `shards` (only
/// shard files plumb wrote); returns them.
fn clear_stale_shards(shards: &Path, tasks: usize) -> Result<Vec<PathBuf>, Error> {
    let mut removed = Vec::new();
    let rd = std::fs::read_dir(shards).map_err(io(shards))?;
    for e in rd.flatten() {
        let f = e.path();
        if !e.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        if plumb_shard(&f).is_some_and(|n| n != tasks) {
            std::fs::remove_file(&f).map_err(io(&f))?;
            removed.push(f);
        }
    }
    removed.sort();
    Ok(removed)
}

/// Validates the config (so that a mistake shows before anything is submitted), then writes
/// the array script, the merge script and `submit.sh`. `plumb` is the binary the jobs run.
pub fn write_scripts(
    config: &Path,
    plumb: &Path,
    o: &SlurmOptions,
) -> Result<(Scripts, usize), Error> {
    check_options(o)?;
    // a shear-building experiment's units, or a general one's IDA units
    let exp = crate::shard::plan(
        config,
        &crate::config::LoadOptions {
            allow_large: o.allow_large,
        },
    )?;
    let units = exp.units;
    let cwd = std::env::current_dir().map_err(io(Path::new(".")))?;
    let given = o
        .out
        .clone()
        .unwrap_or_else(|| crate::runner::output_dir(&Default::default(), &exp.name, false));
    // `results/`, `./results` and `results` are one folder; the scripts go beside it
    let out = crate::out_dir::absolute(&given);
    let Some(out_name) = out.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return Err(Error::Shard(format!(
            "--out {}: does not name a folder",
            given.display()
        )));
    };
    let dir = out.with_file_name(format!("{out_name}-slurm"));
    let shards = dir.join("shards");
    let logs = dir.join("logs");
    for (what, p) in [
        ("the current folder", &cwd),
        ("--out", &out),
        ("the config", &config.to_owned()),
    ] {
        check_path(what, p)?;
    }
    check_sbatch_path("the logs folder", &logs)?;
    if !exp
        .name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    {
        return Err(Error::Shard(format!(
            "experiment name {:?}: not a Slurm job name",
            exp.name
        )));
    }
    // the merge's destination is checked now, not after the array has run
    crate::out_dir::check(&out, &[config.to_owned(), dir.clone()], false)
        .map_err(crate::output::OutputError::from)?;
    if dir.exists()
        && !dir.join(SLURM_MARKER).is_file()
        && std::fs::read_dir(&dir).map_err(io(&dir))?.next().is_some()
    {
        return Err(Error::Shard(format!(
            "{}: exists and was not written by `plumb slurm` (no `{SLURM_MARKER}` in it); refusing to write scripts into it: choose another --out or remove it",
            dir.display()
        )));
    }
    for d in [&dir, &shards, &logs] {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    let marker = dir.join(SLURM_MARKER);
    std::fs::write(
        &marker,
        "This folder was written by `plumb slurm`: its scripts, logs/ and shards/ (plumb's shard files).\n",
    )
    .map_err(io(&marker))?;
    let stale = clear_stale_shards(&shards, o.tasks)?;
    let plumb = if plumb.is_absolute() {
        plumb.to_owned()
    } else {
        cwd.join(plumb)
    };
    check_path("the plumb binary", &plumb)?;
    let name = &exp.name;
    let q = |p: &Path| quote(&p.display().to_string());
    let cfg = quote(&config.display().to_string());
    let large = if o.allow_large { " --allow-large" } else { "" };

    let mut a = String::new();
    let _ = writeln!(a, "#!/bin/bash");
    let _ = writeln!(
        a,
        "# plumb study `{name}`: {units} units in {} shards, one per array task.",
        o.tasks
    );
    let _ = writeln!(a, "#SBATCH --job-name=plumb-{name}");
    let _ = writeln!(a, "#SBATCH --array=1-{}", o.tasks);
    let _ = writeln!(a, "#SBATCH --output={}/%x-%A_%a.out", logs.display());
    let _ = writeln!(a, "#SBATCH --ntasks=1");
    if let Some(c) = o.cpus_per_task {
        let _ = writeln!(a, "#SBATCH --cpus-per-task={c}");
    }
    if let Some(mem) = &o.mem {
        let _ = writeln!(a, "#SBATCH --mem={mem}");
    }
    common(o, &mut a);
    let _ = writeln!(a, "set -euo pipefail");
    let _ = writeln!(a, "cd {}", q(&cwd));
    let _ = writeln!(
        a,
        "# rayon uses the task's CPUs (plumb reads SLURM_CPUS_PER_TASK when RAYON_NUM_THREADS is unset)."
    );
    let _ = writeln!(
        a,
        "exec {} experiment {cfg} --shard \"${{SLURM_ARRAY_TASK_ID}}/${{SLURM_ARRAY_TASK_COUNT}}\" --out {}{large}",
        q(&plumb),
        q(&shards)
    );

    let mut mg = String::new();
    let _ = writeln!(mg, "#!/bin/bash");
    let _ = writeln!(
        mg,
        "# Merges the shards of plumb study `{name}` into {}.",
        out.display()
    );
    let _ = writeln!(mg, "#SBATCH --job-name=plumb-{name}-merge");
    let _ = writeln!(mg, "#SBATCH --output={}/%x-%j.out", logs.display());
    let _ = writeln!(mg, "#SBATCH --ntasks=1");
    common(o, &mut mg);
    let _ = writeln!(mg, "set -euo pipefail");
    let _ = writeln!(mg, "cd {}", q(&cwd));
    let _ = writeln!(
        mg,
        "exec {} merge {} --out {}{large}",
        q(&plumb),
        q(&shards),
        q(&out)
    );

    let array = dir.join("array.sbatch");
    let merge = dir.join("merge.sbatch");
    let submit = dir.join("submit.sh");
    let mut s = String::new();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# Submits the array of plumb study `{name}` and its merge, which waits for every task to succeed."
    );
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "array=$(sbatch --parsable {})", q(&array));
    let _ = writeln!(s, "array=${{array%%;*}}");
    let _ = writeln!(
        s,
        "merge=$(sbatch --parsable --dependency=afterok:\"$array\" {})",
        q(&merge)
    );
    let _ = writeln!(s, "merge=${{merge%%;*}}");
    let _ = writeln!(
        s,
        "echo \"array job $array ({} tasks), merge job $merge\"",
        o.tasks
    );
    let _ = writeln!(s, "echo \"$array $merge\" > {}", q(&dir.join("jobs")));

    for (path, text) in [(&array, &a), (&merge, &mg), (&submit, &s)] {
        std::fs::write(path, text).map_err(io(path))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
                .map_err(io(path))?;
        }
    }
    Ok((
        Scripts {
            dir,
            array,
            merge,
            submit,
            shards,
            out,
            stale_shards: stale,
        },
        units,
    ))
}

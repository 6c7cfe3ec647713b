//! `plumb slurm x.toml --tasks N`: the sbatch scripts of a sharded study on a Slurm cluster:
//! a job array of N tasks (task K runs `plumb experiment x.toml --shard K/N`), a merge job
//! that starts only when every task has succeeded (`--dependency=afterok:<array job>`), and
//! `submit.sh`, which submits both. Everything lives in `<out>-slurm/`: the scripts, `logs/`
//! (one file per task), `shards/` (the partial results); the merged results go to `<out>`.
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

/// `#SBATCH` lines common to both jobs.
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

/// Validates the config (so that a mistake shows before anything is submitted), then writes
/// the array script, the merge script and `submit.sh`. `plumb` is the binary the jobs run.
pub fn write_scripts(
    config: &Path,
    plumb: &Path,
    o: &SlurmOptions,
) -> Result<(Scripts, usize), Error> {
    if o.tasks == 0 {
        return Err(Error::Shard("--tasks must be at least 1".into()));
    }
    let (exp, _) = crate::shard::load(config)?;
    let units = crate::units::all(&exp).len();
    let cwd = std::env::current_dir().map_err(io(Path::new(".")))?;
    let out = o
        .out
        .clone()
        .unwrap_or_else(|| crate::runner::output_dir(&Default::default(), &exp.name, false));
    let out = if out.is_absolute() {
        out
    } else {
        cwd.join(out)
    };
    let dir = PathBuf::from(format!("{}-slurm", out.display()));
    let shards = dir.join("shards");
    let logs = dir.join("logs");
    for d in [&dir, &shards, &logs] {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    let plumb = if plumb.is_absolute() {
        plumb.to_owned()
    } else {
        cwd.join(plumb)
    };
    let name = &exp.name;
    let q = |p: &Path| quote(&p.display().to_string());
    let cfg = quote(&config.display().to_string());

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
        "exec {} experiment {cfg} --shard \"${{SLURM_ARRAY_TASK_ID}}/${{SLURM_ARRAY_TASK_COUNT}}\" --out {}",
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
        "exec {} merge {} --out {}",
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
        },
        units,
    ))
}

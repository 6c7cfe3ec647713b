//! `plumb` (installed by `cargo install --path xtask`; `cargo xtask` in the workspace): the
//! experiment runner and the benchmark driver, a thin wrapper over the `xtask` library so the
//! test suite can run experiments without spawning cargo.

mod bench;

use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use xtask::shard::ShardSpec;

#[derive(Parser)]
#[command(
    name = "plumb",
    version,
    about = "plumb: design and test seismic controllers from TOML experiment files",
    after_help = "In the plumb workspace `cargo xtask <command>` runs the same commands.\n\nExit status: 0 every experiment written and everything in it finished; 3 every experiment written, but some run, design, Monte Carlo sample or trade-off point did not finish (summary.json `failures`, the top of report.md; for a sharded study the merge says so, a shard exits 0 once its file is written); 1 an error, nothing written for the experiment at fault; 2 a usage error on the command line."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run experiment files: validate each, design controllers, simulate, write results.
    Experiment {
        /// One or more experiment files (TOML); all are validated before any work starts.
        #[arg(required = true)]
        configs: Vec<PathBuf>,
        /// Output folder (default target/experiments/<name>/: in the plumb workspace under
        /// `cargo xtask`, in the current folder otherwise). With several files, each
        /// experiment goes to DIR/<name>/.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// No progress bars, warnings or summary on the terminal (warnings stay in
        /// report.md and summary.json).
        #[arg(long)]
        quiet: bool,
        /// Run only shard K of N of the experiment's units and write the partial result
        /// DIR/shard-K-of-N.json (default DIR: target/experiments/<name>-shards) for `merge`.
        /// Inside a Slurm array job it defaults to the task's: SLURM_ARRAY_TASK_ID of
        /// SLURM_ARRAY_TASK_COUNT (`--shard none` runs the whole experiment there).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Replace an existing output folder that plumb did not write (its files are lost).
        /// Without it plumb refuses such a folder; a folder it wrote earlier is replaced
        /// atomically.
        #[arg(long)]
        force: bool,
        /// Raise plumb's limits on counts, durations and sizes (stories, samples, motions,
        /// delay samples, time steps) to their hard ceilings; each raise is a warning. A
        /// `[limits]` table in the config raises them one at a time (configs/README.md).
        #[arg(long)]
        allow_large: bool,
    },
    /// Merge the partial results of `experiment --shard` into the outputs of an unsharded
    /// run (after checking that every unit is there exactly once).
    Merge {
        /// Shard files, or folders holding shard-K-of-N.json files.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder (default target/experiments/<name>/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// No warnings or summary on the terminal.
        #[arg(long)]
        quiet: bool,
        /// Replace an existing output folder that plumb did not write (its files are lost).
        /// Without it plumb refuses such a folder; a folder it wrote earlier is replaced
        /// atomically.
        #[arg(long)]
        force: bool,
        /// Raise plumb's limits on counts, durations and sizes (stories, samples, motions,
        /// delay samples, time steps) to their hard ceilings; each raise is a warning. A
        /// `[limits]` table in the config raises them one at a time (configs/README.md).
        #[arg(long)]
        allow_large: bool,
    },
    /// Write sbatch scripts for a sharded study on a Slurm cluster: a job array of --tasks
    /// shards and a merge job that runs when all have succeeded (in <out>-slurm/).
    Slurm {
        config: PathBuf,
        /// Number of array tasks (shards).
        #[arg(long)]
        tasks: usize,
        /// Merged output folder (default target/experiments/<name>/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        #[arg(long)]
        partition: Option<String>,
        /// Wall time of each task (e.g. 30, 02:00:00, 1-00).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per task (rayon uses them).
        #[arg(long)]
        cpus_per_task: Option<usize>,
        /// Memory per task (e.g. 2G).
        #[arg(long)]
        mem: Option<String>,
        #[arg(long)]
        account: Option<String>,
        /// Another #SBATCH option, as written after `#SBATCH ` (repeatable).
        #[arg(long = "sbatch", value_name = "OPTION")]
        extra: Vec<String>,
        /// Submit the jobs (run the generated submit.sh).
        #[arg(long)]
        submit: bool,
        /// Raise plumb's limits on counts, durations and sizes (stories, samples, motions,
        /// delay samples, time steps) to their hard ceilings, for the shards and the merge too; each raise is a
        /// warning. A
        /// `[limits]` table in the config raises them one at a time (configs/README.md).
        #[arg(long)]
        allow_large: bool,
    },
    /// Run the benchmarks (criterion) and the peer comparison.
    Bench {
        /// Short measurement times.
        #[arg(long)]
        quick: bool,
        /// Compare against the peer implementations.
        #[arg(long)]
        compare: bool,
    },
}

/// An error on stderr, and failure.
fn fail(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::FAILURE
}

/// Success, or [`xtask::runner::EXIT_FAILED_RUNS`] when some run did not finish.
fn exit(failures: bool) -> ExitCode {
    if failures {
        ExitCode::from(xtask::runner::EXIT_FAILED_RUNS)
    } else {
        ExitCode::SUCCESS
    }
}

/// Within a Slurm task, rayon uses the CPUs it was given (`SLURM_CPUS_PER_TASK`) unless
/// `RAYON_NUM_THREADS` says otherwise.
fn set_threads() {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return;
    }
    let Ok(v) = std::env::var("SLURM_CPUS_PER_TASK") else {
        return;
    };
    // more threads than the machine has CPUs only costs memory: at most its parallelism
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    match v.trim().parse::<usize>() {
        Ok(n) if n > 0 => {
            let n = n.min(cpus.max(1));
            if let Err(e) = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
            {
                eprintln!("warning: SLURM_CPUS_PER_TASK = {v}: cannot start {n} threads ({e}); rayon's default is used");
            }
        }
        _ => eprintln!(
            "warning: SLURM_CPUS_PER_TASK = {v:?} is not a positive whole number; ignored"
        ),
    }
}

/// Runs one shard of one experiment.
fn shard(
    configs: &[PathBuf],
    spec: ShardSpec,
    out: Option<PathBuf>,
    quiet: bool,
    allow_large: bool,
) -> ExitCode {
    let [config] = configs else {
        return fail("--shard runs one experiment file at a time");
    };
    let opts = xtask::RunOptions {
        out: None,
        quiet,
        progress: !quiet,
        force: false,
        allow_large,
    };
    let start = std::time::Instant::now();
    let dir = match out {
        Some(d) => d,
        None => match xtask::shard::plan(config, &opts.load_options()) {
            Ok(p) => xtask::shard::default_dir(&p.name),
            Err(e) => return fail(e),
        },
    };
    match xtask::shard::run_shard(config, spec, &dir, &opts) {
        Ok(r) => {
            if !quiet {
                let _ = writeln!(
                    std::io::stdout().lock(),
                    "shard {spec}: {} units in {:.2} s, written to {}{}",
                    r.units,
                    start.elapsed().as_secs_f64(),
                    r.file.display(),
                    if r.failed > 0 {
                        format!(
                            "; {} of them did not finish (the merge lists them)",
                            r.failed
                        )
                    } else {
                        String::new()
                    }
                );
            }
            // The shard's file carries its units' status; the merge reports them and exits
            // with the study's status (a Slurm merge job runs after the array succeeded).
            ExitCode::SUCCESS
        }
        Err(e) => fail(e),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    set_threads();
    match cli.command {
        Command::Experiment {
            configs,
            out,
            quiet,
            shard: given,
            force,
            allow_large,
        } => {
            let spec = match given.as_deref() {
                Some("none") => Ok(None),
                Some(t) => ShardSpec::parse(t).map(Some),
                None => ShardSpec::from_slurm_env(),
            };
            match spec {
                Err(e) => return fail(format!("--shard: {e}")),
                Ok(Some(s)) => {
                    if given.is_none() && !quiet {
                        eprintln!(
                            "running shard {s} (from SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT; --shard none runs the whole experiment)"
                        );
                    }
                    return shard(&configs, s, out, quiet, allow_large);
                }
                Ok(None) => {}
            }
            let opts = xtask::RunOptions {
                out,
                quiet,
                progress: !quiet,
                force,
                allow_large,
            };
            // general-building experiments (`[building]`) run on their own stages
            let (general, configs): (Vec<PathBuf>, Vec<PathBuf>) = configs
                .into_iter()
                .partition(|p| xtask::general::is_general_file(p));
            let mut general_failed = false;
            for p in &general {
                let one = xtask::RunOptions {
                    out: opts.out.as_ref().map(|d| {
                        if general.len() + configs.len() > 1 {
                            d.join(p.file_stem().unwrap_or_default())
                        } else {
                            d.clone()
                        }
                    }),
                    ..opts.clone()
                };
                match xtask::run_general(p, &one) {
                    Ok(done) => {
                        if !quiet {
                            let _ = writeln!(std::io::stdout().lock(), "{}", done.screen_summary);
                        }
                        general_failed |= done.failed;
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::FAILURE;
                    }
                }
            }
            if configs.is_empty() {
                return exit(general_failed);
            }
            match xtask::run_experiments(&configs, &opts) {
                Ok(done) => {
                    if !quiet {
                        // A closed pipe (`plumb ... | head`) is not an error of the run.
                        let mut out = std::io::stdout().lock();
                        for d in &done {
                            let _ = writeln!(out, "{}", d.screen_summary);
                        }
                    }
                    exit(general_failed || done.iter().any(|d| !d.summary.failures.is_empty()))
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Merge {
            shards,
            out,
            quiet,
            force,
            allow_large,
        } => {
            let opts = xtask::RunOptions {
                out: out.clone(),
                quiet,
                progress: false,
                force,
                allow_large,
            };
            match xtask::shard::merge_any(&shards, out.as_deref(), &opts) {
                Ok(done) => {
                    if !quiet {
                        let _ = writeln!(std::io::stdout().lock(), "{}", done.screen_summary());
                    }
                    exit(done.failed())
                }
                Err(e) => fail(e),
            }
        }
        Command::Slurm {
            config,
            tasks,
            out,
            partition,
            time,
            cpus_per_task,
            mem,
            account,
            extra,
            submit,
            allow_large,
        } => {
            let o = xtask::slurm::SlurmOptions {
                tasks,
                partition,
                time,
                cpus_per_task,
                mem,
                account,
                extra,
                out,
                allow_large,
            };
            let plumb = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("plumb"));
            let (s, units) = match xtask::slurm::write_scripts(&config, &plumb, &o) {
                Ok(x) => x,
                Err(e) => return fail(e),
            };
            println!(
                "{units} units in {tasks} array tasks (about {} each)\n  array job: {}\n  merge job: {} (after the array succeeds)\n  submit:    {}\n  results:   {}",
                units.div_ceil(tasks.max(1)),
                s.array.display(),
                s.merge.display(),
                s.submit.display(),
                s.out.display()
            );
            for f in &s.stale_shards {
                eprintln!(
                    "removed {} (a shard of an earlier array with another --tasks)",
                    f.display()
                );
            }
            if tasks > units {
                eprintln!(
                    "warning: {tasks} tasks for {units} units: some tasks have nothing to do"
                );
            }
            if submit {
                match std::process::Command::new("bash").arg(&s.submit).status() {
                    Ok(st) if st.success() => {}
                    Ok(st) => return fail(format!("{} failed: {st}", s.submit.display())),
                    Err(e) => return fail(format!("cannot run {}: {e}", s.submit.display())),
                }
            }
            ExitCode::SUCCESS
        }
        Command::Bench { quick, compare } => match bench::run(quick, compare) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
    }
}

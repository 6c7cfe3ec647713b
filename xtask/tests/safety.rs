//! Safety with the user's files and the cluster (issue 31): each reproduction of the issue as
//! a test asserting the safe behaviour. `--out` never replaces what plumb did not write, the
//! generated Slurm scripts run no command from data, counts are bounded before the work.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::*;
use xtask::out_dir::{self, OutDirError, MARKER};
use xtask::shard::ShardSpec;
use xtask::slurm::{self, SlurmOptions};

/// A one-story building, no controller, two seconds of a sine: a run of well under a second.
const BASE: &str = r#"name = "base"
[structure]
masses_kg = [2.0e5]
stiffnesses_n_per_m = [8.0e7]
heights_m = [3.0]
[structure.damping]
kind = "modal"
ratios = [0.05]
[sensors]
kind = "absolute_acceleration"
floors = [1]
[[controllers]]
name = "uncontrolled"
kind = "none"
[[excitations]]
name = "sine"
kind = "harmonic"
amplitude_mps2 = 1.0
omega_rad_s = 10.0
duration_s = 2.0
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The plumb binary as a user runs it, from `dir`.
fn plumb(dir: &Path, args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_plumb"))
        .args(args)
        .current_dir(dir)
        .env_remove("CARGO")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn refused(o: &Output, want: &str) {
    let e = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "expected a refusal, got {:?}: {e}",
        o.status
    );
    assert!(e.contains(want), "`{want}` not in: {e}");
}

#[track_caller]
fn ok(o: &Output) {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
}

// ---- item 1: never delete what plumb did not write -------------------------------------------

/// `mkdir precious; echo x > precious/thesis.txt; plumb experiment base.toml --out precious`.
#[test]
fn out_refuses_a_folder_plumb_did_not_write_unless_forced() {
    let dir = tmp_dir("precious");
    write(&dir, "base.toml", BASE);
    write(&dir.join("precious"), "thesis.txt", "x");
    let o = plumb(
        &dir,
        &["experiment", "base.toml", "--out", "precious", "--quiet"],
    );
    refused(&o, "holds files plumb did not write");
    assert_eq!(
        std::fs::read_to_string(dir.join("precious/thesis.txt")).unwrap(),
        "x"
    );
    // --force replaces it, and the result carries the marker
    ok(&plumb(
        &dir,
        &[
            "experiment",
            "base.toml",
            "--out",
            "precious",
            "--quiet",
            "--force",
        ],
    ));
    assert!(dir.join("precious/summary.json").is_file());
    assert!(dir.join("precious").join(MARKER).is_file());
    assert!(!dir.join("precious/thesis.txt").exists());
    // an empty folder holds nothing to lose
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    ok(&plumb(
        &dir,
        &["experiment", "base.toml", "--out", "empty", "--quiet"],
    ));
    let _ = std::fs::remove_dir_all(dir);
}

/// `--out "$(pwd)"` (the config's own folder) and its parents are refused, even with --force.
#[test]
fn out_refuses_the_config_folder_and_its_parents() {
    let dir = tmp_dir("ownfolder");
    let sub = dir.join("study");
    let cfg = write(&sub, "base.toml", BASE);
    write(&sub, "records.txt", "mine");
    for out in [sub.to_str().unwrap(), ".", "..", "../study/"] {
        let o = plumb(
            &sub,
            &[
                "experiment",
                "base.toml",
                "--out",
                out,
                "--quiet",
                "--force",
            ],
        );
        refused(&o, "which this run reads");
    }
    assert!(cfg.is_file() && sub.join("records.txt").is_file());
    let _ = std::fs::remove_dir_all(dir);
}

/// `--out` at a file or a symbolic link is refused; the file and the link survive.
#[test]
fn out_refuses_a_file_and_a_symlink() {
    let dir = tmp_dir("fileout");
    write(&dir, "base.toml", BASE);
    write(&dir, "notes.txt", "keep");
    let o = plumb(
        &dir,
        &[
            "experiment",
            "base.toml",
            "--out",
            "notes.txt",
            "--quiet",
            "--force",
        ],
    );
    refused(&o, "is a file");
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "keep"
    );
    #[cfg(unix)]
    {
        std::fs::create_dir_all(dir.join("real")).unwrap();
        std::os::unix::fs::symlink(dir.join("real"), dir.join("link")).unwrap();
        let o = plumb(
            &dir,
            &[
                "experiment",
                "base.toml",
                "--out",
                "link",
                "--quiet",
                "--force",
            ],
        );
        refused(&o, "symbolic link");
        assert!(std::fs::symlink_metadata(dir.join("link"))
            .unwrap()
            .file_type()
            .is_symlink());
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// `plumb merge shards --out shards` would delete the shards: refused, the shards intact.
#[test]
fn merge_refuses_to_write_over_its_shards() {
    let dir = tmp_dir("mergeover");
    write(&dir, "base.toml", BASE);
    ok(&plumb(
        &dir,
        &[
            "experiment",
            "base.toml",
            "--shard",
            "1/1",
            "--out",
            "shards",
            "--quiet",
        ],
    ));
    for force in [false, true] {
        let mut args = vec!["merge", "shards", "--out", "shards", "--quiet"];
        if force {
            args.push("--force");
        }
        let o = plumb(&dir, &args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    }
    assert!(dir.join("shards/shard-1-of-1.json").is_file());
    ok(&plumb(
        &dir,
        &["merge", "shards", "--out", "merged", "--quiet"],
    ));
    assert!(dir.join("merged").join(MARKER).is_file());
    let _ = std::fs::remove_dir_all(dir);
}

/// Every file of folder `d` (relative paths) but timings.json, with its bytes.
fn files_of(d: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(x) = stack.pop() {
        for e in std::fs::read_dir(&x).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n != "timings.json") {
                out.insert(
                    p.strip_prefix(d).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// Issue 31: `[output] csv = false` with a hysteresis figure ran unsharded, but a shard
/// (`--shard 1/1`) and its merge panicked: the shard had left out the histories the figure
/// draws. The merge now writes what the unsharded run writes, byte for byte (timings.json
/// aside).
#[test]
fn a_hysteresis_figure_without_csv_merges_like_the_unsharded_run() {
    let dir = tmp_dir("hystshard");
    let text = BASE.replace(
        "duration_s = 2.0\n",
        "duration_s = 2.0\nbuilding = \"yielding\"\n",
    ) + r#"[yielding]
yield_drift_m = 0.002
post_yield_ratio = 0.1
free_vibration_s = 1.0
residual_window_s = 0.5
[output]
csv = false
[[figures]]
file = "hysteresis"
kind = "hysteresis"
floor = 1
runs = [{ controller = "uncontrolled", excitation = "sine" }]
"#;
    write(&dir, "base.toml", &text);
    ok(&plumb(
        &dir,
        &["experiment", "base.toml", "--out", "whole", "--quiet"],
    ));
    ok(&plumb(
        &dir,
        &[
            "experiment",
            "base.toml",
            "--shard",
            "1/1",
            "--out",
            "shards",
            "--quiet",
        ],
    ));
    ok(&plumb(
        &dir,
        &["merge", "shards", "--out", "merged", "--quiet"],
    ));
    let (whole, merged) = (files_of(&dir.join("whole")), files_of(&dir.join("merged")));
    assert!(whole.contains_key(Path::new("hysteresis.svg")));
    assert!(!whole.keys().any(|p| p.starts_with("histories")));
    assert_eq!(
        whole.keys().collect::<Vec<_>>(),
        merged.keys().collect::<Vec<_>>()
    );
    for (p, bytes) in &whole {
        assert!(merged[p] == *bytes, "{} differs", p.display());
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A second run replaces an earlier plumb result completely, and leaves no hidden folders.
#[test]
fn a_plumb_result_is_replaced_and_nothing_left_beside_it() {
    let dir = tmp_dir("replace");
    write(&dir, "base.toml", BASE);
    ok(&plumb(
        &dir,
        &["experiment", "base.toml", "--out", "res", "--quiet"],
    ));
    write(&dir.join("res"), "leftover.txt", "from the first run");
    ok(&plumb(
        &dir,
        &["experiment", "base.toml", "--out", "res", "--quiet"],
    ));
    assert!(!dir.join("res/leftover.txt").exists());
    assert!(dir.join("res/summary.json").is_file());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["base.toml", "res"]);
    let _ = std::fs::remove_dir_all(dir);
}

/// An `--out` that cannot be written is found before the work (a folder under a file).
#[test]
fn an_unwritable_out_is_found_before_the_work() {
    let dir = tmp_dir("unwritable");
    write(&dir, "base.toml", BASE);
    write(&dir, "afile", "");
    let o = plumb(
        &dir,
        &["experiment", "base.toml", "--out", "afile/res", "--quiet"],
    );
    refused(&o, "cannot write in");
    // the library check says the same without running anything
    let e = out_dir::check(&dir.join("afile/res"), &[], false).unwrap_err();
    assert!(matches!(e, OutDirError::NotWritable { .. }), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Staging names are unique within a process (and carry the clock and random bits beyond
/// the PID); stale staging folders with the marker are removed, others are left alone.
#[test]
fn staging_names_are_unique_and_stale_ones_cleaned_safely() {
    let dir = empty_dir("staging");
    let dest = dir.join("exp");
    let a = xtask::output::Staging::new(&dest).unwrap();
    let b = xtask::output::Staging::new(&dest).unwrap();
    assert_ne!(a.dir(), b.dir());
    assert!(a.dir().join(MARKER).is_file());
    let pid = std::process::id().to_string();
    let name = a.dir().file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.starts_with(&format!(".exp.partial-{pid}-")) && name.len() > pid.len() + 20);
    drop((a, b));
    // a stale one of plumb's (old, marker) and a user's folder of that shape
    let stale = dir.join(".exp.partial-12345");
    let user = dir.join(".exp.partial-mine");
    write(&stale, MARKER, out_dir::MARKER_TEXT);
    write(&user, "data.txt", "x");
    let old =
        std::time::SystemTime::now() - out_dir::STALE_AFTER - std::time::Duration::from_secs(60);
    for d in [&stale, &user] {
        std::fs::File::open(d).unwrap().set_modified(old).unwrap();
    }
    let s = xtask::output::Staging::new(&dest).unwrap();
    s.commit().unwrap();
    assert!(!stale.exists(), "stale staging of plumb's removed");
    assert!(
        user.join("data.txt").is_file(),
        "a folder without the marker is not plumb's"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Two configs with the same `name` and one `--out D` (or names equal up to case) are refused
/// before any work.
#[test]
fn duplicate_and_case_only_names_across_configs_are_refused() {
    let dir = tmp_dir("dupnames");
    write(&dir, "a.toml", BASE);
    write(&dir, "b.toml", BASE);
    write(
        &dir,
        "c.toml",
        &BASE.replace("name = \"base\"", "name = \"Base\""),
    );
    let o = plumb(
        &dir,
        &["experiment", "a.toml", "b.toml", "--out", "D", "--quiet"],
    );
    refused(&o, "two experiment files are named `base`");
    let o = plumb(
        &dir,
        &["experiment", "a.toml", "c.toml", "--out", "D", "--quiet"],
    );
    refused(&o, "differ only in case");
    assert!(!dir.join("D").exists());
    let _ = std::fs::remove_dir_all(dir);
}

// ---- item 3: no shell from data ---------------------------------------------------------------

fn opts(tasks: usize, out: &Path) -> SlurmOptions {
    SlurmOptions {
        tasks,
        out: Some(out.to_owned()),
        ..Default::default()
    }
}

/// Every hostile value of the issue is refused before anything is written.
#[test]
fn slurm_refuses_values_outside_slurm_grammar() {
    let dir = tmp_dir("slurmbad");
    let cfg = write(&dir, "base.toml", BASE);
    let out = dir.join("res");
    let cases: Vec<(&str, SlurmOptions)> = vec![
        (
            "partition",
            SlurmOptions {
                partition: Some("debug\ntouch X".into()),
                ..opts(2, &out)
            },
        ),
        (
            "partition",
            SlurmOptions {
                partition: Some("a b".into()),
                ..opts(2, &out)
            },
        ),
        (
            "account",
            SlurmOptions {
                account: Some("acct;touch X".into()),
                ..opts(2, &out)
            },
        ),
        (
            "account",
            SlurmOptions {
                account: Some("a,b".into()),
                ..opts(2, &out)
            },
        ),
        (
            "time",
            SlurmOptions {
                time: Some("banana".into()),
                ..opts(2, &out)
            },
        ),
        (
            "time",
            SlurmOptions {
                time: Some("00:10:00\ntouch X".into()),
                ..opts(2, &out)
            },
        ),
        (
            "time",
            SlurmOptions {
                time: Some("1:99:00".into()),
                ..opts(2, &out)
            },
        ),
        (
            "time",
            SlurmOptions {
                time: Some("0".into()),
                ..opts(2, &out)
            },
        ),
        (
            "mem",
            SlurmOptions {
                mem: Some("lots".into()),
                ..opts(2, &out)
            },
        ),
        (
            "mem",
            SlurmOptions {
                mem: Some("2GG".into()),
                ..opts(2, &out)
            },
        ),
        (
            "mem",
            SlurmOptions {
                mem: Some("0".into()),
                ..opts(2, &out)
            },
        ),
        (
            "cpus-per-task",
            SlurmOptions {
                cpus_per_task: Some(0),
                ..opts(2, &out)
            },
        ),
        (
            "sbatch",
            SlurmOptions {
                extra: vec!["--qos=x\ntouch X".into()],
                ..opts(2, &out)
            },
        ),
        (
            "sbatch",
            SlurmOptions {
                extra: vec!["qos".into()],
                ..opts(2, &out)
            },
        ),
        ("tasks", opts(0, &out)),
        ("tasks", opts(usize::MAX, &out)),
        ("line break", opts(2, &dir.join("res\ntouch X"))),
    ];
    for (what, o) in cases {
        let e = slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains(what), "{what}: {e}");
        assert!(!dir.join("res-slurm").exists(), "{what}: nothing written");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn slurm_accepts_its_time_and_memory_formats() {
    for t in [
        "30",
        "30:00",
        "02:00:00",
        "1-12",
        "1-12:30",
        "1-00:00:00",
        "UNLIMITED",
    ] {
        slurm::check_time(t).unwrap_or_else(|e| panic!("{t}: {e}"));
    }
    for m in ["2G", "500M", "1024", "1T", "64k"] {
        slurm::check_mem(m).unwrap_or_else(|e| panic!("{m}: {e}"));
    }
}

/// `--shard 1/18446744073709551615` is refused at once.
#[test]
fn shard_counts_are_bounded() {
    assert!(ShardSpec::parse("1/18446744073709551615").is_err());
    assert!(ShardSpec::parse(&format!("1/{}", slurm::MAX_TASKS)).is_ok());
    assert!(ShardSpec::from_vars(Some("1"), Some("99999999999"), None).is_err());
}

/// `plumb slurm X.toml --out results/`: scripts, logs and shards in `results-slurm/`, beside
/// (never inside) the merge target.
#[test]
fn slurm_out_with_a_trailing_slash_keeps_its_files_beside_the_results() {
    let dir = tmp_dir("slurmslash");
    let cfg = write(&dir, "base.toml", BASE);
    let given = PathBuf::from(format!("{}/results/", dir.display()));
    let (s, _) = slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &opts(2, &given)).unwrap();
    assert_eq!(s.out, dir.join("results"));
    assert_eq!(s.dir, dir.join("results-slurm"));
    assert!(!s.shards.starts_with(&s.out) && !s.dir.starts_with(&s.out));
    let _ = std::fs::remove_dir_all(dir);
}

/// Stale shards of an earlier `--tasks` are cleared (only plumb's shard files); a scripts
/// folder plumb did not write is refused.
#[test]
fn slurm_clears_stale_shards_and_refuses_a_folder_it_did_not_write() {
    let dir = tmp_dir("slurmstale");
    let cfg = write(&dir, "base.toml", BASE);
    let out = dir.join("res");
    let (s, _) = slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &opts(8, &out)).unwrap();
    let head = "{\n  \"format\": \"plumb-shard\",\n  \"format_version\": 2\n}\n";
    write(&s.shards, "shard-1-of-8.json", head);
    write(&s.shards, "shard-2-of-4.json", head);
    write(&s.shards, "shard-3-of-8.json", "{\"mine\": true}");
    write(&s.shards, "notes.txt", "mine");
    let (s, _) = slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &opts(4, &out)).unwrap();
    assert_eq!(s.stale_shards, [s.shards.join("shard-1-of-8.json")]);
    assert!(s.shards.join("shard-2-of-4.json").is_file());
    assert!(s.shards.join("shard-3-of-8.json").is_file(), "not plumb's");
    assert!(s.shards.join("notes.txt").is_file());
    // somebody else's folder where the scripts would go
    let other = dir.join("other");
    write(&dir.join("other-slurm"), "thesis.txt", "x");
    let e = slurm::write_scripts(&cfg, Path::new("/opt/plumb"), &opts(2, &other)).unwrap_err();
    assert!(
        e.to_string().contains("not written by `plumb slurm`"),
        "{e}"
    );
    // and a merge target that the merge would refuse is refused now, before the array runs
    write(&dir.join("precious"), "thesis.txt", "x");
    let e = slurm::write_scripts(
        &cfg,
        Path::new("/opt/plumb"),
        &opts(2, &dir.join("precious")),
    )
    .unwrap_err();
    assert!(e.to_string().contains("plumb did not write"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// The generated scripts, run by bash with shell metacharacters in every path they hold (the
/// config's folder, `--out`, the plumb binary's folder), run the binary with exactly those
/// paths and no other command.
#[cfg(unix)]
#[test]
fn generated_scripts_run_no_command_from_their_values() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tmp_dir("slurmrun");
    let evil = "x'$(touch${IFS}INJECTED)`touch${IFS}INJECTED2`;touch${IFS}INJECTED3";
    let cfg = write(&dir.join(format!("cfg {evil}")), "base.toml", BASE);
    let bin = dir.join(format!("bin {evil}"));
    std::fs::create_dir_all(&bin).unwrap();
    let args = dir.join("args.txt");
    let fake = bin.join("plumb");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/bash\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done >> '{}'\n",
            args.display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    // #SBATCH --output holds the logs path: no quotes or spaces there (refused, not run)
    let out = dir.join(format!("out{}", evil.replace(['\'', ' '], "")));
    let o = SlurmOptions {
        partition: Some("debug".into()),
        time: Some("1-00:00:00".into()),
        mem: Some("2G".into()),
        cpus_per_task: Some(2),
        account: Some("proj_1".into()),
        extra: vec!["--qos=short".into()],
        ..opts(3, &out)
    };
    let (s, _) = slurm::write_scripts(&cfg, &fake, &o).unwrap();
    for script in [&s.array, &s.merge] {
        let st = std::process::Command::new("bash")
            .arg(script)
            .current_dir(&dir)
            .env("SLURM_ARRAY_TASK_ID", "2")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .status()
            .unwrap();
        assert!(st.success());
    }
    let got = std::fs::read_to_string(&args).unwrap();
    let want = [
        "experiment".to_owned(),
        cfg.display().to_string(),
        "--shard".into(),
        "2/3".into(),
        "--out".into(),
        s.shards.display().to_string(),
        "merge".into(),
        s.shards.display().to_string(),
        "--out".into(),
        s.out.display().to_string(),
    ];
    assert_eq!(got.lines().collect::<Vec<_>>(), want);
    let mut injected = Vec::new();
    fn walk(d: &Path, found: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if e.file_name().to_string_lossy().starts_with("INJECTED") {
                found.push(p.clone());
            }
            if p.is_dir() {
                walk(&p, found);
            }
        }
    }
    walk(&dir, &mut injected);
    walk(&std::env::current_dir().unwrap(), &mut injected);
    assert!(injected.is_empty(), "commands ran: {injected:?}");
    let _ = std::fs::remove_dir_all(dir);
}

// ---- bounded by design ------------------------------------------------------------------------

/// Validates experiment text (records resolve from the current folder).
fn parse(text: &str) -> Result<xtask::config::Experiment, String> {
    xtask::config::parse(Path::new("base.toml"), text).map_err(|e| e.to_string())
}

#[track_caller]
fn refused_config(text: &str, field: &str, want: &str) {
    let e = parse(text).expect_err("expected an error");
    assert!(
        e.contains(field) && e.contains(want),
        "`{field}` / `{want}` not in: {e}"
    );
}

/// Every count of the issue that exhausted the machine is refused at validation, naming
/// the file and the field.
#[test]
fn counts_that_drive_memory_or_time_are_bounded_before_the_work() {
    let limit = "beyond plumb's limit";
    refused_config(
        &format!("{BASE}[monte_carlo]\nsamples = 1000000000000\nstiffness = 0.1\nexcitation = \"sine\"\n"),
        "monte_carlo.samples",
        limit,
    );
    refused_config(
        &format!("{BASE}[controller_fragility]\nbuildings = 1000000000000\n"),
        "controller_fragility.buildings",
        limit,
    );
    refused_config(
        &BASE.replace("duration_s = 2.0", "duration_s = 1e12"),
        "excitations[0].duration_s",
        "time steps",
    );
    refused_config(
        &BASE.replace("masses_kg = [2.0e5]", "stories = 5000\nmasses_kg = [2.0e5]"),
        "structure.stories",
        limit,
    );
    let digital = BASE.replace(
        "name = \"uncontrolled\"\nkind = \"none\"",
        "name = \"uncontrolled\"\nkind = \"none\"\n[[controllers]]\nname = \"lqg\"\nkind = \"lqg\"\nsample_time_s = 0.01\ndelay_samples = 1000000000000",
    );
    refused_config(&digital, "controllers[1].delay_samples", limit);
    let fine = BASE
        .replace(
            "name = \"uncontrolled\"\nkind = \"none\"",
            "name = \"uncontrolled\"\nkind = \"none\"\n[[controllers]]\nname = \"lqg\"\nkind = \"lqg\"\nsample_time_s = 1e-7",
        )
        .replace("duration_s = 2.0", "duration_s = 2.0\ndt_s = 0.01");
    refused_config(
        &fine.replace("2.0\ndt_s", "5.0\ndt_s"),
        "controllers[1].sample_time_s",
        "time steps",
    );
    refused_config(
        &BASE.replace(
            "name = \"base\"",
            &format!("name = \"{}\"", "n".repeat(300)),
        ),
        "name",
        "at most 64 characters",
    );
}

/// `ida.suite.seed = 9223372036854775807` overflowed after the work; refused at validation.
#[test]
fn an_ida_seed_that_overflows_is_refused() {
    let text = std::fs::read_to_string(workspace().join("configs/fragility.toml"))
        .unwrap()
        .replace("count = 40", "count = 2")
        .replace(
            "seed = 2026\n\n[fragility]",
            "seed = 9223372036854775807\n\n[fragility]",
        );
    let e = xtask::config::parse(&workspace().join("configs/fragility.toml"), &text).unwrap_err();
    assert!(e.to_string().contains("ida.suite.seed"), "{e}");
}

/// `plumb experiment /dev/zero`, a FIFO and a folder as config or record end with a clear
/// error (no read until memory runs out, no "not found").
#[cfg(unix)]
#[test]
fn non_regular_configs_and_records_are_refused() {
    let e = xtask::config::load(Path::new("/dev/zero"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let dir = tmp_dir("fifo");
    std::fs::create_dir_all(dir.join("rec.AT2")).unwrap();
    let e = xtask::config::load(&dir).unwrap_err().to_string();
    assert!(e.contains("a folder"), "{e}");
    let st = std::process::Command::new("mkfifo")
        .arg(dir.join("pipe.toml"))
        .status()
        .unwrap();
    assert!(st.success());
    let e = xtask::config::load(&dir.join("pipe.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let rec = BASE.replace(
        "kind = \"harmonic\"\namplitude_mps2 = 1.0\nomega_rad_s = 10.0\nduration_s = 2.0",
        "kind = \"record\"\nfile = \"rec.AT2\"",
    );
    let cfg = write(&dir, "rec.toml", &rec);
    let e = xtask::config::load(&cfg).unwrap_err().to_string();
    assert!(e.contains("a folder, not a record file"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A 3-KB AT2 claiming `NPTS= 999999999999` is a truncated file, not an abort.
#[test]
fn an_at2_npts_is_not_trusted_for_allocation() {
    let mut text = String::from("PEER NGA\nEL CENTRO\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 999999999999, DT= .0100 SEC\n");
    for i in 0..300 {
        text.push_str(&format!("{:.6} ", (i as f64 * 0.1).sin() * 0.01));
    }
    let e = plumb_excitation::Record::parse_at2(&text, "big.AT2", None).unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
}

// ---- unit slips: warnings ---------------------------------------------------------------------

fn warnings(text: &str) -> Vec<String> {
    let exp = parse(text).unwrap();
    exp.warnings
        .iter()
        .map(|w| w.display(&exp.source))
        .collect()
}

#[track_caller]
fn warns(text: &str, want: &str) {
    let w = warnings(text);
    assert!(w.iter().any(|w| w.contains(want)), "`{want}` not in {w:#?}");
}

#[test]
fn unit_slips_are_warnings() {
    assert!(warnings(BASE).is_empty(), "{:?}", warnings(BASE));
    warns(
        &BASE.replace("heights_m = [3.0]", "heights_m = [350.0]"),
        "outside 2-10 m",
    );
    warns(
        &BASE.replace("heights_m = [3.0]", "heights_m = [1e300]"),
        "1e300 m",
    );
    let act = format!("{BASE}[actuators]\ncapacity_n = 1.0\n");
    warns(&act, "below 1000 N");
    warns(
        &format!("{BASE}[actuators]\nunit_n = 1.0\n"),
        "control unit is 1 N",
    );
    let digital = BASE.replace(
        "name = \"uncontrolled\"\nkind = \"none\"",
        "name = \"uncontrolled\"\nkind = \"none\"\n[[controllers]]\nname = \"lqg\"\nkind = \"lqg\"\nsample_time_s = 0.5\ndelay_samples = 3",
    );
    warns(&digital, "it never acts on it");
    let yielding = format!("{BASE}[yielding]\nyield_drift_m = 1.5\n");
    warns(&yielding, "above 5 % of its height");
}

#[test]
fn record_slips_are_warnings() {
    let dir = tmp_dir("recslip");
    let rec = |dt: &str, v: f64| {
        let mut t =
            format!("PEER\nX\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS=  200, DT= {dt} SEC\n");
        for i in 0..200 {
            t.push_str(&format!("{:.6}\n", v * (i as f64 * 0.3).sin()));
        }
        t
    };
    write(&dir, "slow.AT2", &rec("10.0", 0.01));
    write(&dir, "zero.AT2", &rec(".01", 0.0));
    let cfg = |file: &str| {
        BASE.replace(
            "kind = \"harmonic\"\namplitude_mps2 = 1.0\nomega_rad_s = 10.0\nduration_s = 2.0",
            &format!("kind = \"record\"\nfile = \"{}\"", dir.join(file).display()),
        )
    };
    warns(&cfg("slow.AT2"), "outside 0.0001-0.1 s");
    warns(&cfg("zero.AT2"), "every sample of the record is zero");
    warns(&format!("{}pga_g = 9.81\n", cfg("slow.AT2")), "pga_g");
    let _ = std::fs::remove_dir_all(dir);
}

/// "3 storys": plurals are words.
#[test]
fn messages_say_stories() {
    let text = format!(
        "{}[[figures]]\nfile = \"h\"\nkind = \"time_history\"\nquantity = \"drift\"\nfloor = 9\nruns = [{{ controller = \"uncontrolled\", excitation = \"sine\" }}]\n",
        BASE.replace("masses_kg = [2.0e5]", "stories = 3\nmasses_kg = 2.0e5")
            .replace("stiffnesses_n_per_m = [8.0e7]", "stiffnesses_n_per_m = 8.0e7")
            .replace("heights_m = [3.0]", "heights_m = 3.0")
            .replace("ratios = [0.05]", "ratios = [0.05, 0.05, 0.05]")
            .replace("floors = [1]", "floors = [1, 2, 3]")
    );
    let e = parse(&text).unwrap_err();
    assert!(e.contains("3 stories") && !e.contains("storys"), "{e}");
}

/// Controllers `a` and `a__b`, excitations `b__c` and `c` gave two runs one history file:
/// such names are refused, and so are names equal up to case.
#[test]
fn history_file_names_cannot_collide() {
    let two = BASE.replace(
        "name = \"uncontrolled\"\nkind = \"none\"",
        "name = \"a__b\"\nkind = \"none\"",
    );
    refused_config(&two, "controllers[0].name", "`__`");
    let case = BASE.replace(
        "name = \"uncontrolled\"\nkind = \"none\"",
        "name = \"A\"\nkind = \"none\"\n[[controllers]]\nname = \"a\"\nkind = \"none\"",
    );
    refused_config(&case, "controllers[1].name", "up to case");
}

// ---- merge verifies ---------------------------------------------------------------------------

/// An edited `peak_drift_m` or controller matrix merged with exit 0; now the shard's hashes
/// are recomputed and the merge refuses it, writing nothing.
#[test]
fn merge_refuses_edited_shards() {
    let dir = tmp_dir("edited");
    let text = BASE.replace(
        "name = \"uncontrolled\"\nkind = \"none\"",
        "name = \"uncontrolled\"\nkind = \"none\"\n[[controllers]]\nname = \"lqg\"\nkind = \"lqg\"",
    );
    write(
        &dir,
        "base.toml",
        &format!("{text}[controller_fragility]\nbuildings = 0\n"),
    );
    ok(&plumb(
        &dir,
        &[
            "experiment",
            "base.toml",
            "--shard",
            "1/1",
            "--out",
            "shards",
            "--quiet",
        ],
    ));
    let file = dir.join("shards/shard-1-of-1.json");
    let good = std::fs::read_to_string(&file).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    // a peak drift of the first run
    let units = v["units"].as_array_mut().unwrap();
    let run = units
        .iter_mut()
        .find_map(|u| u["result"].get_mut("run"))
        .expect("a run unit");
    let drift = run["summary"]["peak_drift_m"].as_array_mut().unwrap();
    drift[0] = serde_json::json!(drift[0].as_f64().unwrap() * 0.5);
    std::fs::write(&file, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let o = plumb(&dir, &["merge", "shards", "--out", "merged", "--quiet"]);
    refused(&o, "unit results do not match the hash");
    assert!(!dir.join("merged").exists());
    // a controller matrix
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    let text = serde_json::to_string(&v["designs"]).unwrap();
    assert!(text.contains("\"a\":[["), "the designs hold matrices");
    fn bump_first_number(x: &mut serde_json::Value) -> bool {
        match x {
            serde_json::Value::Number(n) if n.is_f64() => {
                *x = serde_json::json!(n.as_f64().unwrap() + 1.0);
                true
            }
            serde_json::Value::Array(a) => a.iter_mut().any(bump_first_number),
            serde_json::Value::Object(o) => o
                .iter_mut()
                .filter(|(k, _)| {
                    k.as_str() == "controllers"
                        || k.as_str() == "a"
                        || k.as_str() == "matrices"
                        || k.as_str() == "controller"
                })
                .any(|(_, v)| bump_first_number(v)),
            _ => false,
        }
    }
    assert!(
        bump_first_number(&mut v["designs"]["files"]),
        "no number edited"
    );
    std::fs::write(&file, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let o = plumb(&dir, &["merge", "shards", "--out", "merged", "--quiet"]);
    refused(&o, "designs do not match the hash");
    // the untouched shard merges
    std::fs::write(&file, &good).unwrap();
    ok(&plumb(
        &dir,
        &["merge", "shards", "--out", "merged", "--quiet"],
    ));
    let _ = std::fs::remove_dir_all(dir);
}

// ---- raising the limits -----------------------------------------------------------------------

/// A Monte Carlo study beyond the default sample limit (validation only: no sample runs).
fn many_samples(n: usize) -> String {
    format!("{BASE}[monte_carlo]\nsamples = {n}\nstiffness = 0.1\nexcitation = \"sine\"\n")
}

/// `[limits]` raises one bound, `--allow-large` all of them, each raise a warning first in
/// the list; neither passes the hard ceiling, and a limit of 0 or an unknown limit is an error.
#[test]
fn limits_are_raised_by_the_config_or_allow_large_up_to_their_ceilings() {
    use xtask::config::{Limits, LoadOptions};
    let big = many_samples(2_000_000);
    refused_config(&big, "monte_carlo.samples", "[limits]");
    // [limits] raises it, with a warning naming the field first
    let raised = format!("{big}[limits]\nsamples = 2000000\n");
    let exp = parse(&raised).unwrap();
    assert_eq!(exp.limits.samples, 2_000_000);
    assert_eq!(exp.limits.stories, Limits::DEFAULT.stories);
    let first = exp.warnings[0].display(&exp.source);
    assert!(
        first.contains("limits.samples") && first.contains("limit raised to 2000000"),
        "{first}"
    );
    // a raise below the value asked is still a refusal
    refused_config(
        &format!("{big}[limits]\nsamples = 1500000\n"),
        "monte_carlo.samples",
        "beyond plumb's limit of 1500000",
    );
    // --allow-large: every bound at its ceiling, said first
    let large = LoadOptions { allow_large: true };
    let exp = xtask::config::parse_with(Path::new("base.toml"), &big, &large).unwrap();
    assert_eq!(exp.limits, Limits::CEILING);
    let first = exp.warnings[0].display(&exp.source);
    assert!(first.contains("--allow-large"), "{first}");
    // the ceiling holds against both
    let beyond = Limits::CEILING.samples + 1;
    refused_config(
        &format!("{}[limits]\nsamples = {beyond}\n", many_samples(10)),
        "limits.samples",
        "above the ceiling",
    );
    let e = xtask::config::parse_with(Path::new("base.toml"), &many_samples(beyond), &large)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("base.toml:") && e.contains("monte_carlo.samples") && e.contains("beyond"),
        "{e}"
    );
    refused_config(
        &format!("{BASE}[limits]\nsteps = 0\n"),
        "limits.steps",
        "allows nothing",
    );
    refused_config(
        &format!("{BASE}[limits]\nsample = 5\n"),
        "sample",
        "unknown field",
    );
    // a lowered limit binds
    refused_config(
        &format!("{BASE}[limits]\nsteps = 100\n"),
        "excitations[0].duration_s",
        "beyond plumb's limit of 1e2",
    );
    for (k, v) in Limits::DEFAULT.fields() {
        let ceiling = Limits::CEILING
            .fields()
            .into_iter()
            .find(|(c, _)| *c == k)
            .unwrap()
            .1;
        assert!(ceiling >= v, "{k}");
    }
}

/// On the command line: `--allow-large` is a warning at the top of the terminal output, and
/// the Slurm scripts pass it on to the shards and the merge.
#[test]
fn allow_large_is_said_first_and_reaches_the_slurm_jobs() {
    let dir = tmp_dir("large");
    write(
        &dir,
        "base.toml",
        &format!("{BASE}[limits]\nsteps = 20000000\n"),
    );
    let o = plumb(
        &dir,
        &["experiment", "base.toml", "--out", "res", "--allow-large"],
    );
    ok(&o);
    let e = stderr(&o);
    let lines: Vec<&str> = e.lines().collect();
    assert!(lines[0].contains("--allow-large"), "{e}");
    assert!(
        e.contains("limits.steps") && e.contains("limit raised to 2e7"),
        "{e}"
    );
    let s = slurm::write_scripts(
        &dir.join("base.toml"),
        Path::new("plumb"),
        &SlurmOptions {
            allow_large: true,
            ..opts(2, &dir.join("cluster"))
        },
    )
    .unwrap()
    .0;
    for f in [&s.array, &s.merge] {
        let t = std::fs::read_to_string(f).unwrap();
        let exec = t.lines().find(|l| l.starts_with("exec ")).unwrap();
        assert!(exec.ends_with(" --allow-large"), "{exec}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

// ---- fields without effect --------------------------------------------------------------------

/// An `[evaluation]` table no run uses, and `[controller_fragility]` fields with
/// `buildings = 0`, are errors naming the file, line and field.
#[test]
fn fields_without_effect_are_errors() {
    let text = format!("{BASE}[evaluation]\nrtol = 1e-8\n");
    let e = parse(&text).unwrap_err();
    let line = text.lines().position(|l| l.starts_with("rtol")).unwrap() + 1;
    assert!(
        e.starts_with(&format!("base.toml:{line}:"))
            && e.contains("evaluation.rtol")
            && e.contains("no effect"),
        "{e}"
    );
    // with a yielding building it integrates the runs: accepted
    parse(&format!(
        "{BASE}[yielding]\nyield_drift_m = 0.02\n[evaluation]\nrtol = 1e-8\n"
    ))
    .unwrap();
    // with devices (a capacity) as well
    parse(&format!(
        "{BASE}[actuators]\ncapacity_n = 1e6\n[evaluation]\nmax_steps = 1000\n"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    for field in ["seed = 7", "stiffness = 0.2", "random_points = 3"] {
        let text = format!("{BASE}[controller_fragility]\nbuildings = 0\n{field}\n");
        let key = field.split(' ').next().unwrap();
        let e = parse(&text).unwrap_err();
        let line = text.lines().position(|l| l == field).unwrap() + 1;
        assert!(
            e.starts_with(&format!("base.toml:{line}:"))
                && e.contains(&format!("controller_fragility.{key}"))
                && e.contains("buildings = 0"),
            "{e}"
        );
    }
    parse(&format!("{BASE}[controller_fragility]\nbuildings = 0\n")).unwrap();
    parse(&format!(
        "{BASE}[controller_fragility]\nbuildings = 4\nseed = 7\n"
    ))
    .unwrap();
}

/// An IDA suite `dt_s = 5` (ms meant?) is a warning, as a record's step is.
#[test]
fn an_implausible_suite_step_is_a_warning() {
    let path = workspace().join("configs/fragility.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("count = 40", "count = 2");
    let says = |t: &str| -> Vec<String> {
        let exp = xtask::config::parse(&path, t).unwrap_or_else(|e| panic!("{e}"));
        exp.warnings.iter().map(|w| w.display(&path)).collect()
    };
    assert!(
        !says(&text).iter().any(|w| w.contains("ida.suite.dt_s")),
        "{:?}",
        says(&text)
    );
    let slow = says(
        &text
            .replace("dt_s = 0.01\nseed", "dt_s = 5.0\nseed")
            .replace("duration_s = 20.0", "duration_s = 200.0"),
    );
    assert!(
        slow.iter()
            .any(|w| w.contains("ida.suite.dt_s") && w.contains("outside 0.0001-0.1 s")),
        "{slow:?}"
    );
}

// ---- free space -------------------------------------------------------------------------------

/// The size of the files under `dir` whose path contains `part`.
fn size_under(dir: &Path, part: &str) -> u64 {
    let mut total = 0;
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            total += size_under(&p, part);
        } else if p.to_string_lossy().contains(part) {
            total += p.metadata().unwrap().len();
        }
    }
    total
}

/// An output larger than any disk is refused before any work, naming the folder, the
/// estimate and the free space; the estimate of the histories bounds what is written.
#[test]
fn output_that_cannot_fit_is_refused_before_the_work() {
    let dir = tmp_dir("space");
    std::fs::create_dir_all(&dir).unwrap();
    let e = out_dir::check_space(&dir.join("res"), u64::MAX, "a test").unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, OutDirError::NoSpace { .. }), "{m}");
    assert!(
        m.contains(&dir.join("res").display().to_string())
            && m.contains("18.4 EB")
            && m.contains("free"),
        "{m}"
    );
    // 200 stories and 100 excitations of 2e8 steps: 0.8 PB of histories
    let mut text = BASE
        .replace("masses_kg = [2.0e5]", "stories = 200\nmasses_kg = 2.0e5")
        .replace(
            "stiffnesses_n_per_m = [8.0e7]",
            "stiffnesses_n_per_m = 8.0e7",
        )
        .replace("heights_m = [3.0]", "heights_m = 3.0")
        .replace("duration_s = 2.0", "duration_s = 2e6\ndt_s = 0.01");
    for i in 0..99 {
        text.push_str(&format!(
            "[[excitations]]\nname = \"sine{i}\"\nkind = \"harmonic\"\namplitude_mps2 = 1.0\nomega_rad_s = 10.0\nduration_s = 2e6\ndt_s = 0.01\n"
        ));
    }
    text.push_str("[limits]\nsteps = 200000000\n[controller_fragility]\nbuildings = 0\n");
    write(&dir, "huge.toml", &text);
    let o = plumb(
        &dir,
        &["experiment", "huge.toml", "--out", "res", "--quiet"],
    );
    refused(&o, "the output is estimated at");
    let e = stderr(&o);
    assert!(
        e.contains("res:") && e.contains("801.0 TB") && e.contains("free"),
        "{e}"
    );
    assert!(!dir.join("res").exists());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    // a shard of it too
    let o = plumb(
        &dir,
        &[
            "experiment",
            "huge.toml",
            "--shard",
            "1/2",
            "--out",
            "sh",
            "--quiet",
        ],
    );
    refused(&o, "the output is estimated at");
    // a run that fits: its histories are within the estimate, and of its order
    write(&dir, "base.toml", BASE);
    ok(&plumb(
        &dir,
        &["experiment", "base.toml", "--out", "small", "--quiet"],
    ));
    let exp = xtask::config::load(&dir.join("base.toml")).unwrap();
    let est = out_dir::estimate(&exp);
    let written = size_under(&dir.join("small"), "histories");
    assert!(
        written > 0 && written <= est.histories,
        "{written} > {est:?}"
    );
    assert!(est.histories < 4 * written, "{written} vs {est:?}");
    assert!(size_under(&dir.join("small"), "") <= est.total(), "{est:?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A shard edited by hand with its hashes recomputed (what the hashes cannot catch): each
/// list length, unit and index is checked against the config on its own, and the merge
/// refuses the file by name and field, writing nothing.
#[test]
fn merge_checks_lengths_and_indices_of_shards_with_recomputed_hashes() {
    use xtask::shard::{designs_hash, units_hash, Partial};
    use xtask::units::Outcome;
    let dir = tmp_dir("forged");
    let text = BASE
        .replace("masses_kg = [2.0e5]", "masses_kg = [2.0e5, 2.0e5]")
        .replace("stiffnesses_n_per_m = [8.0e7]", "stiffnesses_n_per_m = [8.0e7, 8.0e7]")
        .replace("heights_m = [3.0]", "heights_m = [3.0, 3.0]")
        .replace("floors = [1]", "floors = [2]")
        .replace(
            "duration_s = 2.0\n",
            "duration_s = 2.0\n[[excitations]]\nname = \"slow\"\nkind = \"harmonic\"\namplitude_mps2 = 1.0\nomega_rad_s = 3.0\nduration_s = 2.0\n",
        );
    write(
        &dir,
        "base.toml",
        &format!("{text}[controller_fragility]\nbuildings = 0\n"),
    );
    ok(&plumb(
        &dir,
        &[
            "experiment",
            "base.toml",
            "--shard",
            "1/1",
            "--out",
            "shards",
            "--quiet",
        ],
    ));
    let file = dir.join("shards/shard-1-of-1.json");
    let good = std::fs::read_to_string(&file).unwrap();
    let forge = |edit: &dyn Fn(&mut Partial), want: &[&str]| {
        let mut p: Partial = serde_json::from_str(&good).unwrap();
        edit(&mut p);
        p.units_hash = units_hash(&p.units).unwrap();
        p.designs_hash = designs_hash(&p.designs).unwrap();
        std::fs::write(&file, serde_json::to_string(&p).unwrap()).unwrap();
        let o = plumb(&dir, &["merge", "shards", "--out", "merged", "--quiet"]);
        refused(&o, "shard-1-of-1.json");
        for w in want {
            refused(&o, w);
        }
        assert!(!dir.join("merged").exists());
    };
    fn run(p: &mut Partial) -> &mut xtask::run::RunResult {
        match &mut p.units[0].result {
            Outcome::Run(r) => r,
            _ => panic!("unit 0 is a run"),
        }
    }
    // a shortened per-story list (was a panic in report.rs)
    forge(
        &|p| {
            run(p).summary.peak_drift_m.pop();
        },
        &[
            "unit run:0",
            "peak_drift_m",
            "1 values, but the building has 2 stories",
        ],
    );
    // a history column cut short
    forge(
        &|p| {
            run(p).history.ground.pop();
        },
        &["result.run.history", "rows"],
    );
    // a run of another excitation
    forge(&|p| run(p).key.excitation = 1, &["result.run.key"]);
    // the designs' per-controller lists (a count left out panicked in criteria.rs; found by
    // the fuzz)
    forge(
        &|p| {
            p.designs.counts.pop();
        },
        &[
            "field `designs.counts`",
            "0 entries, one per controller wanted (1)",
        ],
    );
    // the shard's count of units, its index, a unit left out
    forge(
        &|p| p.units_total += 1,
        &["field `units_total`", "the config has 2"],
    );
    forge(&|p| p.shard = 2, &["field `shard`", "1 <= K <= N"]);
    forge(
        &|p| {
            p.units.pop();
        },
        &["field `units`", "1 units, but shard 1/1 of 2 units has 2"],
    );
    forge(
        &|p| p.units.swap(0, 1),
        &["field `units`", "unit run:1 where shard 1/1 has run:0"],
    );
    // the untouched file merges
    std::fs::write(&file, &good).unwrap();
    ok(&plumb(
        &dir,
        &["merge", "shards", "--out", "merged", "--quiet"],
    ));
    let _ = std::fs::remove_dir_all(dir);
}

/// Found by the fuzz (xtask/tests/fuzz.rs): an AT2 sample of 1e308 g is finite in the file but
/// infinite in m/s^2, and was accepted; now it is refused by line, as a NaN is.
#[test]
fn an_at2_sample_that_overflows_in_mps2_is_refused() {
    let text =
        "PEER\nX\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS=  3, DT= .01 SEC\n0.1 1e308 0.2\n";
    let e = plumb_excitation::Record::parse_at2(text, "big.AT2", None).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("big.AT2, line 5") && m.contains("non-finite"),
        "{m}"
    );
    let csv = "time_s,accel_g\n0.0,0.1\n0.01,1e308\n";
    let e = plumb_excitation::Record::parse_text(csv, "big.csv", None, None).unwrap_err();
    assert!(e.to_string().contains("line 3"), "{e}");
}

/// The base building with `count` harmonic excitations of `duration_s` at a step of 0.01 s.
fn long_excitations(count: usize, duration_s: f64) -> String {
    let mut t = BASE.replace(
        "duration_s = 2.0\n",
        &format!("duration_s = {duration_s:e}\ndt_s = 0.01\n"),
    );
    for i in 1..count {
        t.push_str(&format!(
            "[[excitations]]\nname = \"sine{i}\"\nkind = \"harmonic\"\namplitude_mps2 = 1.0\nomega_rad_s = 10.0\nduration_s = {duration_s:e}\ndt_s = 0.01\n"
        ));
    }
    t
}

/// A study whose histories no machine holds (2000 runs of 1e7 steps, 1.6 TB) is refused before
/// any work, naming the file, `limits.memory_gb`, the estimate, what dominates it and how to
/// raise it; nothing is written at --out. `--allow-large` or `[limits] memory_gb` lets it pass
/// the estimate (checked in the library, not run).
#[test]
fn a_study_beyond_the_memory_is_refused_before_the_work_unless_raised() {
    use xtask::budget;
    use xtask::config::LoadOptions;
    // without CSV output (the histories are still held), so that the disk check passes
    let text = format!("{}[output]\ncsv = false\n", long_excitations(2000, 1e5));
    let dir = empty_dir("budget-memory");
    let cfg = write(&dir, "huge.toml", &text);
    let o = plumb(&dir, &["experiment", "huge.toml", "--out", "res"]);
    let e = stderr(&o);
    assert!(!o.status.success(), "{e}");
    for want in [
        "huge.toml",
        "limits.memory_gb",
        "in memory at once",
        "histories",
        "memory_gb = ...",
        "--allow-large",
    ] {
        assert!(e.contains(want), "`{want}` not in: {e}");
    }
    assert!(!dir.join("res").exists(), "something was written at --out");
    // the library says the same, against any machine (1 TB available)
    let exp = xtask::config::load(&cfg).unwrap();
    let cost = budget::estimate(&exp, 2);
    assert!(cost.memory_bytes > 1.5e12, "{}", cost.memory_bytes);
    assert!(
        cost.memory_dominant().starts_with("histories"),
        "{}",
        cost.memory_dominant()
    );
    let err = budget::check(&exp, &cost, Some(1e12)).unwrap_err();
    assert_eq!(err.field, "limits.memory_gb");
    assert_eq!(err.file, cfg);
    // --allow-large passes the estimate, with its warning first
    let large = xtask::config::load_with(&cfg, &LoadOptions { allow_large: true }).unwrap();
    assert!(budget::check(&large, &budget::estimate(&large, 2), Some(1e12)).is_ok());
    assert!(large.warnings[0]
        .display(&large.source)
        .contains("--allow-large"));
    // so does a [limits] memory_gb above the estimate, said in a warning; one below refuses
    let raised = parse(&format!("{text}[limits]\nmemory_gb = 1e5\n")).unwrap();
    assert!(budget::check(&raised, &budget::estimate(&raised, 2), Some(1e12)).is_ok());
    assert!(raised.warnings[0]
        .display(&raised.source)
        .contains("limits.memory_gb"));
    let low = parse(&format!("{text}[limits]\nmemory_gb = 100\n")).unwrap();
    let err = budget::check(&low, &budget::estimate(&low, 2), None).unwrap_err();
    assert!(
        err.to_string().contains("`[limits] memory_gb` of 100 GB"),
        "{err}"
    );
    refused_config(
        &format!("{text}[limits]\nmemory_gb = 0\n"),
        "limits.memory_gb",
        "positive",
    );
}

/// A study over the time ceiling (a million Monte Carlo samples of a 1e7-step record: ~70
/// single-core hours) is refused naming `limits.hours`, and raised by `[limits] hours` or
/// `--allow-large`.
#[test]
fn a_study_beyond_the_time_ceiling_is_refused_unless_raised() {
    use xtask::budget;
    use xtask::config::LoadOptions;
    let text = format!(
        "{}[monte_carlo]\nsamples = 1000000\nstiffness = 0.1\nexcitation = \"sine\"\n[limits]\nmemory_gb = 1000\n",
        long_excitations(1, 1e5)
    );
    let exp = parse(&text).unwrap();
    let cost = budget::estimate(&exp, 2);
    assert!(
        cost.seconds() > budget::MAX_HOURS * 3600.0,
        "{}",
        cost.seconds()
    );
    let err = budget::check(&exp, &cost, None).unwrap_err();
    let msg = err.to_string();
    assert_eq!(err.field, "limits.hours");
    for want in [
        "single-core",
        "Monte Carlo",
        "48 h",
        "hours = ...",
        "--allow-large",
    ] {
        assert!(msg.contains(want), "`{want}` not in: {msg}");
    }
    let raised =
        parse(&text.replace("memory_gb = 1000\n", "memory_gb = 1000\nhours = 1e4\n")).unwrap();
    assert!(budget::check(&raised, &budget::estimate(&raised, 2), None).is_ok());
    let large = xtask::config::parse_with(
        Path::new("base.toml"),
        &text,
        &LoadOptions { allow_large: true },
    )
    .unwrap();
    assert!(budget::check(&large, &budget::estimate(&large, 2), None).is_ok());
}

/// Every shipped config passes both estimates on a machine of 8 GB, and their estimates are
/// printed (`--nocapture`) for configs/README.md.
#[test]
fn every_shipped_config_passes_the_memory_and_time_estimates() {
    use xtask::budget;
    let configs = workspace().join("configs");
    let mut names: Vec<_> = std::fs::read_dir(&configs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        // a general-building config (`[building]`, configs/benchmark20.toml) has its own
        // stages and bounds, without these estimates
        .filter(|p| !xtask::general::is_general_file(p))
        .collect();
    names.sort();
    assert!(names.len() >= 5);
    for p in names {
        let exp = xtask::config::load(&p).unwrap_or_else(|e| panic!("{e}"));
        let cost = budget::estimate(&exp, 2);
        println!(
            "{}: memory {} (mostly {}), time {} (mostly {})",
            p.file_name().unwrap().to_string_lossy(),
            budget::gb(cost.memory_bytes),
            cost.memory_dominant(),
            budget::duration(cost.seconds()),
            cost.time_dominant()
        );
        budget::check(&exp, &cost, Some(8e9)).unwrap_or_else(|e| panic!("{e}"));
    }
}

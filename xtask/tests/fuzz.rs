//! A seeded fuzz of plumb's loaders (issue 31): mutated experiment files (fields deleted,
//! values of another type, extreme numbers), truncated and garbled AT2 records, and corrupted
//! shards (bytes changed, cut short, numbers and lists edited with the hashes recomputed). Each
//! case must end in a typed error or a valid load, never a panic, and a valid load holds no
//! NaN. The generator is ChaCha8 with fixed seeds, so a failure reproduces; the case counts
//! keep the whole file to a few seconds (a `cargo fuzz` target is not needed by CI).

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};

use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Values a mutated field takes: extreme and non-finite numbers, other types, huge counts.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "1e12",
    "\"\"",
    "\"x\"",
    "\"__\"",
    "[]",
    "[0]",
    "[1e308, -1]",
    "[[1.0]]",
    "true",
    "{}",
    "{ a = 1 }",
    "2026-01-01",
];

/// One mutation of an experiment file's text: a line deleted, a value replaced, a line
/// duplicated, or the text cut at a random place.
fn mutate_config(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    if lines.is_empty() {
        return String::new();
    }
    for _ in 0..rng.random_range(1..=3) {
        let i = rng.random_range(0..lines.len());
        match rng.random_range(0..10) {
            0..=1 => {
                lines.remove(i);
                if lines.is_empty() {
                    break;
                }
            }
            2..=7 => {
                // a `key = value` line takes another value
                let Some(j) = (0..lines.len())
                    .map(|k| (i + k) % lines.len())
                    .find(|&k| lines[k].contains(" = ") && !lines[k].trim_start().starts_with('#'))
                else {
                    continue;
                };
                let key = lines[j].split(" = ").next().unwrap().to_owned();
                let v = VALUES[rng.random_range(0..VALUES.len())];
                lines[j] = format!("{key} = {v}");
            }
            8 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            _ => {
                let cut = rng.random_range(0..lines.len());
                lines.truncate(cut.max(1));
            }
        }
    }
    lines.join("\n") + "\n"
}

/// No NaN or infinity in what validation accepted (the numbers every run starts from).
fn assert_finite(exp: &xtask::config::Experiment, text: &str) {
    let s = &exp.structure;
    let nums = s
        .masses_kg
        .iter()
        .chain(&s.stiffnesses_n_per_m)
        .chain(&s.heights_m)
        .chain(&s.modal.frequencies_rad_s);
    for x in nums {
        assert!(
            x.is_finite(),
            "a non-finite structure value accepted:\n{text}"
        );
    }
    for e in &exp.excitations {
        if let xtask::config::Motion::Record { record: r, .. } = &e.motion {
            assert!(
                r.dt.is_finite() && r.dt > 0.0,
                "record step {}:\n{text}",
                r.dt
            );
            assert!(r.accel_mps2.iter().all(|a| a.is_finite()), "{text}");
        }
    }
}

/// `n` cases, times `PLUMB_FUZZ_SCALE` when set (a longer local fuzz: `PLUMB_FUZZ_SCALE=50`),
/// and the seed offset `PLUMB_FUZZ_SEED` (default 0).
fn cases(n: usize) -> (std::ops::Range<usize>, u64) {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let scale = var("PLUMB_FUZZ_SCALE").unwrap_or(1).max(1) as usize;
    (0..n * scale, var("PLUMB_FUZZ_SEED").unwrap_or(0))
}

/// The panic message of a caught panic.
fn message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

/// Small configs (the test buildings and short shipped ones), each mutated many times.
#[test]
fn mutated_configs_give_a_typed_error_or_a_valid_load() {
    let root = workspace();
    let mut sources: Vec<(std::path::PathBuf, String)> = Vec::new();
    for f in [
        "paper.toml",
        "devices.toml",
        "fragility.toml",
        "eight_story.toml",
    ] {
        let p = root.join("configs").join(f);
        if let Ok(t) = std::fs::read_to_string(&p) {
            // short records and few motions: the validation, not the reading, is fuzzed
            let t = t.replace("count = 40", "count = 2");
            sources.push((p, t));
        }
    }
    assert!(sources.len() >= 3, "shipped configs not found");
    let (range, seed) = cases(600);
    let mut rng = ChaCha8Rng::seed_from_u64(31 + seed);
    let mut outcomes = (0usize, 0usize);
    for case in range {
        let (path, text) = &sources[case % sources.len()];
        let mutated = mutate_config(text, &mut rng);
        let r = catch_unwind(AssertUnwindSafe(|| xtask::config::parse(path, &mutated)));
        match r {
            Err(p) => panic!(
                "case {case}: validation panicked ({}) on:\n{mutated}",
                message(p)
            ),
            Ok(Ok(exp)) => {
                assert_finite(&exp, &mutated);
                outcomes.0 += 1;
            }
            Ok(Err(e)) => {
                let m = e.to_string();
                assert!(
                    m.contains(&path.display().to_string()) && !m.is_empty(),
                    "case {case}: an error that names no file: {m}"
                );
                outcomes.1 += 1;
            }
        }
    }
    eprintln!("configs: {} loaded, {} refused", outcomes.0, outcomes.1);
    // both kinds of outcome occur, so the mutations reach past the parser
    assert!(outcomes.0 > 10 && outcomes.1 > 10, "{outcomes:?}");
}

/// AT2 records cut short, with bytes changed, and with header fields (NPTS, DT) replaced.
#[test]
fn garbled_records_give_a_typed_error_or_a_finite_record() {
    let text = std::fs::read_to_string(workspace().join("records/RSN1690_NORTH_SYL360.AT2"))
        .expect("a shipped record");
    let (range, seed) = cases(1000);
    let mut rng = ChaCha8Rng::seed_from_u64(2026 + seed);
    let fields = [
        "NPTS=",
        "DT=",
        "0",
        "-5",
        "1e308",
        "nan",
        "inf",
        "999999999999",
        "1e-320",
        "x",
        ",",
    ];
    for case in range {
        let mut b = text.clone().into_bytes();
        match case % 4 {
            0 => b.truncate(rng.random_range(0..b.len())),
            1 => {
                for _ in 0..rng.random_range(1..20) {
                    let i = rng.random_range(0..b.len());
                    b[i] = b" .-+eE0123456789,\nDNPTS=x"[rng.random_range(0..25)];
                }
            }
            2 => {
                // a token of the header replaced
                let head = b.len().min(400);
                let i = rng.random_range(0..head);
                let f = fields[rng.random_range(0..fields.len())].as_bytes();
                let end = (i + rng.random_range(0..8)).min(b.len());
                b.splice(i..end, f.iter().copied());
            }
            _ => {
                // a line of samples replaced by an extreme value
                let s = String::from_utf8_lossy(&b).into_owned();
                let mut lines: Vec<&str> = s.lines().collect();
                let i = rng.random_range(0..lines.len());
                lines[i] = fields[rng.random_range(2..fields.len())];
                b = lines.join("\n").into_bytes();
            }
        }
        let t = String::from_utf8_lossy(&b).into_owned();
        let r = catch_unwind(AssertUnwindSafe(|| {
            plumb_excitation::Record::parse_at2(&t, "fuzz.AT2", None)
        }));
        match r {
            Err(p) => panic!("case {case}: the AT2 reader panicked ({})", message(p)),
            Ok(Ok(rec)) => {
                assert!(
                    rec.dt.is_finite() && rec.dt > 0.0,
                    "case {case}: dt {}",
                    rec.dt
                );
                assert!(
                    rec.accel_mps2.iter().all(|a| a.is_finite()),
                    "case {case}: a non-finite sample accepted"
                );
            }
            Ok(Err(e)) => assert!(e.to_string().contains("fuzz.AT2"), "case {case}: {e}"),
        }
    }
}

/// A JSON value with one random leaf changed: an extreme number, another type, a list
/// shortened or lengthened.
fn mutate_json(v: &mut serde_json::Value, rng: &mut ChaCha8Rng, depth: usize) {
    use serde_json::Value as V;
    let leaf = |rng: &mut ChaCha8Rng| -> V {
        match rng.random_range(0..9) {
            0 => V::from(1e308),
            1 => V::from(-1.0),
            2 => V::from(u64::MAX),
            3 => V::from(99),
            4 => V::Null,
            5 => V::from("x"),
            6 => V::Array(vec![]),
            7 => V::from(true),
            _ => V::from(0),
        }
    };
    match v {
        V::Array(a) if !a.is_empty() && depth < 12 => match rng.random_range(0..6) {
            0 => {
                a.pop();
            }
            1 => {
                let x = a[0].clone();
                a.push(x);
            }
            _ => {
                let i = rng.random_range(0..a.len());
                mutate_json(&mut a[i], rng, depth + 1);
            }
        },
        V::Object(o) if !o.is_empty() && depth < 12 => {
            let keys: Vec<String> = o.keys().cloned().collect();
            let k = &keys[rng.random_range(0..keys.len())];
            if rng.random_range(0..8) == 0 {
                o.remove(k);
            } else {
                mutate_json(o.get_mut(k).unwrap(), rng, depth + 1);
            }
        }
        _ => *v = leaf(rng),
    }
}

/// Corrupted shards of a small study: bytes changed or cut (caught by the parser or the
/// hashes), and values edited with the hashes recomputed (caught by the content checks, or a
/// valid merge). No case panics; a merge that succeeds writes a summary without NaN.
#[test]
fn corrupted_shards_give_a_typed_error_or_a_valid_merge() {
    use xtask::shard::{designs_hash, units_hash, Partial};
    let dir = tmp_dir("fuzzshard");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("base.toml");
    std::fs::write(
        &cfg,
        "name = \"base\"\n[structure]\nmasses_kg = [2.0e5, 2.0e5]\nstiffnesses_n_per_m = [8.0e7, 8.0e7]\nheights_m = [3.0, 3.0]\n[structure.damping]\nkind = \"modal\"\nratios = [0.05]\n[sensors]\nkind = \"absolute_acceleration\"\nfloors = [2]\n[controller_fragility]\nbuildings = 0\n[[controllers]]\nname = \"uncontrolled\"\nkind = \"none\"\n[[controllers]]\nname = \"lqg\"\nkind = \"lqg\"\n[[excitations]]\nname = \"sine\"\nkind = \"harmonic\"\namplitude_mps2 = 1.0\nomega_rad_s = 10.0\nduration_s = 1.0\n[[figures]]\nfile = \"drift\"\nkind = \"time_history\"\nquantity = \"drift\"\nfloor = 1\nruns = [{ controller = \"lqg\", excitation = \"sine\" }]\n",
    )
    .unwrap();
    let shards = dir.join("shards");
    let opts = quiet(&dir.join("unused"));
    xtask::shard::run_shard(&cfg, xtask::shard::ShardSpec { k: 1, n: 1 }, &shards, &opts).unwrap();
    let file = shards.join("shard-1-of-1.json");
    let good = std::fs::read_to_string(&file).unwrap();
    let (range, seed) = cases(150);
    let mut rng = ChaCha8Rng::seed_from_u64(7 + seed);
    let mut outcomes = (0usize, 0usize);
    for case in range {
        let text = match case % 3 {
            0 => {
                let mut b = good.clone().into_bytes();
                if rng.random_range(0..2) == 0 {
                    b.truncate(rng.random_range(0..b.len()));
                } else {
                    let i = rng.random_range(0..b.len());
                    b[i] = b"0123456789-.e,]}\"x"[rng.random_range(0..18)];
                }
                String::from_utf8_lossy(&b).into_owned()
            }
            _ => {
                // an edit the hashes cannot see: recomputed after it
                let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
                let part = if case % 3 == 1 { "units" } else { "designs" };
                mutate_json(&mut v[part], &mut rng, 0);
                match serde_json::from_value::<Partial>(v.clone()) {
                    Ok(mut p) => {
                        p.units_hash = units_hash(&p.units).unwrap();
                        p.designs_hash = designs_hash(&p.designs).unwrap();
                        serde_json::to_string(&p).unwrap()
                    }
                    Err(_) => serde_json::to_string(&v).unwrap(),
                }
            }
        };
        std::fs::write(&file, &text).unwrap();
        let out = dir.join(format!("merged-{case}"));
        let r = catch_unwind(AssertUnwindSafe(|| {
            xtask::shard::merge(std::slice::from_ref(&shards), Some(&out), &quiet(&out))
        }));
        match r {
            Err(p) => panic!(
                "case {case}: the merge panicked ({}) on (its first 3000 bytes):\n{}",
                message(p),
                &text[..text.floor_char_boundary(3000)]
            ),
            Ok(Ok(done)) => {
                let s = std::fs::read_to_string(done.out_dir.join("summary.json")).unwrap();
                let v: serde_json::Value = serde_json::from_str(&s).unwrap();
                fn finite(v: &serde_json::Value) -> bool {
                    match v {
                        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
                        serde_json::Value::Array(a) => a.iter().all(finite),
                        serde_json::Value::Object(o) => o.values().all(finite),
                        _ => true,
                    }
                }
                assert!(
                    finite(&v),
                    "case {case}: a non-finite number in summary.json"
                );
                outcomes.0 += 1;
            }
            Ok(Err(e)) => {
                if std::env::var_os("PLUMB_FUZZ_SHOW").is_some() {
                    eprintln!("case {case}: {e}");
                }
                assert!(
                    !out.exists(),
                    "case {case}: {e}, yet {} written",
                    out.display()
                );
                outcomes.1 += 1;
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    eprintln!("shards: {} merged, {} refused", outcomes.0, outcomes.1);
    assert!(outcomes.1 > 50, "{outcomes:?}");
    // the untouched shard merges
    std::fs::write(&file, &good).unwrap();
    let out = dir.join("merged");
    xtask::shard::merge(std::slice::from_ref(&shards), Some(&out), &quiet(&out)).unwrap();
    let _ = std::fs::remove_dir_all(dir);
}

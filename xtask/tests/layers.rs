//! The application's modules import each other without a circle (issue 27): the graph of
//! `crate::<module>` paths in xtask/src (code, not comments; one node per top-level module,
//! a folder's files counted as its module) has no strongly connected component of more than
//! one module. A failure prints the circle. The same holds inside every library crate
//! (crates/*/src), where an item reached through the crate root's `pub use` counts as an
//! import of the module that defines it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// `src` without its comments.
fn code_of(src: &str) -> String {
    src.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The modules named after `crate::` in `src` (a `crate::{a, b::c}` group gives a and b).
fn imports(src: &str) -> BTreeSet<String> {
    let code = code_of(src);
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = BTreeSet::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // the names at depth 1 of the group
            let (mut depth, mut start) = (1usize, 0usize);
            for (j, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 1 => {
                        out.insert(ident(group[start..j].trim()));
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 1 => {
                        out.insert(ident(group[start..j].trim()));
                        start = j + 1;
                    }
                    _ => {}
                }
            }
        } else {
            out.insert(ident(rest));
        }
    }
    out
}

/// The items the crate root re-exports from its own modules (`pub use m::{A, B};`,
/// `pub use m::A;`), each with the module `m` that defines it.
fn reexports(lib: &str) -> BTreeMap<String, String> {
    let code = code_of(lib);
    let mut out = BTreeMap::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("pub use ") {
        rest = &rest[i + "pub use ".len()..];
        let stmt = &rest[..rest.find(';').unwrap_or(rest.len())];
        let Some((module, items)) = stmt.split_once("::") else {
            continue;
        };
        let items = items.trim().trim_start_matches('{').trim_end_matches('}');
        for item in items.split(',') {
            // `a::B` names B; `B as C` names C
            let item = item.rsplit("::").next().unwrap_or("").trim();
            let name = item
                .rsplit(" as ")
                .next()
                .unwrap_or("")
                .trim_matches(|c: char| c == '{' || c == '}' || c.is_whitespace());
            if !name.is_empty() {
                out.insert(name.to_string(), module.trim().to_string());
            }
        }
    }
    out
}

/// Top-level module -> the modules it imports.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    let root = ["lib.rs", "main.rs"]
        .iter()
        .find_map(|r| std::fs::read_to_string(src.join(r)).ok())
        .unwrap_or_default();
    let through_root = reexports(&root);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let top = first.trim_end_matches(".rs").to_string();
        if top == "lib" || top == "main" {
            continue; // the crate root declares and re-exports every module
        }
        let deps = imports(&std::fs::read_to_string(f).unwrap())
            .into_iter()
            .map(|d| through_root.get(&d).cloned().unwrap_or(d));
        g.entry(top.clone())
            .or_default()
            .extend(deps.filter(|d| *d != top));
    }
    let names: BTreeSet<String> = g.keys().cloned().collect();
    for deps in g.values_mut() {
        deps.retain(|d| names.contains(d));
    }
    g
}

/// The strongly connected components of more than one node (Tarjan).
fn circles(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        for w in &t.g[v] {
            let w = w.as_str();
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut c = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on.remove(w);
                c.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if c.len() > 1 {
                c.sort();
                t.out.push(c);
            }
        }
    }
    let mut t = T {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

#[test]
fn the_parser_reads_groups_and_paths() {
    let src = "use crate::{a, b::{C, D}, e::F};\nlet x = crate::g::h(); // crate::comment\n";
    let got: Vec<String> = imports(src).into_iter().collect();
    assert_eq!(got, ["a", "b", "e", "g"]);
}

#[test]
fn the_detector_finds_a_circle() {
    let mut g = BTreeMap::new();
    let set = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    g.insert("a".to_string(), set(&["b"]));
    g.insert("b".to_string(), set(&["c"]));
    g.insert("c".to_string(), set(&["a"]));
    g.insert("d".to_string(), set(&["a"]));
    assert_eq!(circles(&g), vec![vec!["a", "b", "c"]]);
}

#[test]
fn xtask_has_no_import_circle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let g = graph(&src);
    assert!(g.len() > 20, "the modules of xtask/src were not found");
    let c = circles(&g);
    assert!(
        c.is_empty(),
        "import circles in xtask/src: {:#?}",
        show(&g, &c)
    );
}

/// Each circle as `a -> b, c; b -> a; ...` (the imports inside it).
fn show(g: &BTreeMap<String, BTreeSet<String>>, c: &[Vec<String>]) -> Vec<String> {
    c.iter()
        .map(|m| {
            m.iter()
                .map(|v| {
                    let inside: Vec<&str> = g[v]
                        .iter()
                        .filter(|w| m.contains(w))
                        .map(String::as_str)
                        .collect();
                    format!("{v} -> {}", inside.join(", "))
                })
                .collect::<Vec<_>>()
                .join("; ")
        })
        .collect()
}

#[test]
fn the_root_reexports_name_their_modules() {
    let lib = "mod a;\npub use a::{f, G as H};\npub use b::c::D;\npub use faer::Par; // x\n";
    let r = reexports(lib);
    assert_eq!(r["f"], "a");
    assert_eq!(r["H"], "a");
    assert_eq!(r["D"], "b");
    assert_eq!(r["Par"], "faer"); // not a module of the crate: left out of the graph
    assert!(!r.contains_key("G"));
}

/// The library crates' modules import each other without a circle either (issue 27: the
/// care <-> care_schur, lsim <-> modal and hinf <-> conditioning circles, and those found by
/// following the root's re-exports, were resolved by moving the shared piece below both).
#[test]
fn no_library_crate_has_an_import_circle() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates");
    let mut seen = 0;
    let mut found = Vec::new();
    for e in std::fs::read_dir(&crates).unwrap() {
        let src = e.unwrap().path().join("src");
        if !src.join("lib.rs").is_file() {
            continue;
        }
        seen += 1;
        let g = graph(&src);
        let c = circles(&g);
        if !c.is_empty() {
            found.push(format!("{}: {:#?}", src.display(), show(&g, &c)));
        }
    }
    assert!(
        seen >= 10,
        "only {seen} library crates found under {crates:?}"
    );
    assert!(found.is_empty(), "import circles: {found:#?}");
}

/// The modules that drive a whole experiment and so may call the output layer: the
/// orchestration of a run ([`xtask::runner`]), of shards and their merge, and of the Slurm
/// scripts (their folder is an output folder).
const CALLERS_OF_OUTPUT: [&str; 3] = ["runner", "shard", "slurm"];

/// Only the output layer (xtask/src/output/) writes files and knows report.md and the
/// figures: no module of the stages (model, signals, designs, assessments, runs, studies)
/// imports it, only the orchestration ([`CALLERS_OF_OUTPUT`]).
#[test]
fn only_the_orchestration_imports_the_output_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let g = graph(&src);
    assert!(g.contains_key("output"), "xtask/src/output/ was not found");
    let climbing: Vec<&String> = g
        .iter()
        .filter(|(m, deps)| {
            deps.contains("output") && *m != "output" && !CALLERS_OF_OUTPUT.contains(&m.as_str())
        })
        .map(|(m, _)| m)
        .collect();
    assert!(
        climbing.is_empty(),
        "modules below the output layer import it: {climbing:?}"
    );
    // and the output layer does not call the orchestration back
    let back: Vec<&&str> = CALLERS_OF_OUTPUT
        .iter()
        .filter(|c| g["output"].contains(**c))
        .collect();
    assert!(back.is_empty(), "the output layer imports {back:?}");
}

//! The architecture's invariants (ARCHITECTURE.md), read off the sources: which crate may
//! depend on which, that no library touches files or the terminal, and that no crate's modules
//! import each other in a circle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn crates_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The crate directories of the workspace.
fn crates() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(crates_dir())
        .expect("crates/")
        .filter_map(|e| {
            let p = e.ok()?.path();
            p.join("Cargo.toml")
                .is_file()
                .then(|| p.file_name()?.to_str().map(str::to_string))?
        })
        .collect();
    v.sort();
    v
}

/// The names of a crate's normal dependencies (its `[dependencies]` and target-specific
/// `[target.*.dependencies]` tables, not its dev-dependencies).
fn dependencies(krate: &str) -> BTreeSet<String> {
    let text = std::fs::read_to_string(crates_dir().join(krate).join("Cargo.toml")).unwrap();
    let mut out = BTreeSet::new();
    let mut normal = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            normal = l == "[dependencies]"
                || (l.starts_with("[target.") && l.ends_with(".dependencies]"));
            continue;
        }
        if normal && let Some((name, _)) = l.split_once(['=', '.']) {
            let name = name.trim();
            if !name.is_empty() && !name.starts_with('#') {
                out.insert(name.to_string());
            }
        }
    }
    out
}

const LIBRARIES: [&str; 10] = [
    "aru-params",
    "aru-radio",
    "aru-rl",
    "aru-scene",
    "aru-mimo",
    "aru-uav",
    "aru-report",
    "aru-config",
    "aru-experiment",
    "aru-study",
];

#[test]
fn crates_depend_only_downwards() {
    let aru = |k: &str| -> BTreeSet<String> {
        dependencies(k)
            .into_iter()
            .filter(|d| d.starts_with("aru-"))
            .collect()
    };
    let set = |xs: &[&str]| -> BTreeSet<String> { xs.iter().map(|x| x.to_string()).collect() };
    // The lower floors: each knows only its own domain.
    assert_eq!(aru("aru-params"), set(&[]));
    assert_eq!(aru("aru-rl"), set(&[]), "aru-rl knows nothing of radios");
    assert_eq!(aru("aru-radio"), set(&[]));
    assert_eq!(
        aru("aru-report"),
        set(&[]),
        "aru-report draws, knowing no scenario"
    );
    assert_eq!(aru("aru-scene"), set(&["aru-params"]));
    assert_eq!(aru("aru-mimo"), set(&["aru-params", "aru-radio"]));
    // The scenario crate never imports the MIMO crate (nor candle through it).
    assert_eq!(
        aru("aru-uav"),
        set(&["aru-params", "aru-radio", "aru-rl", "aru-scene"])
    );
    // The upper floors: configuration, engine, study, front end; never upwards.
    for (k, never) in [
        (
            "aru-config",
            &[
                "aru-experiment",
                "aru-study",
                "aru-front",
                "aru-cli",
                "aru-py",
            ][..],
        ),
        (
            "aru-experiment",
            &["aru-study", "aru-front", "aru-cli", "aru-py", "aru-report"][..],
        ),
        ("aru-study", &["aru-front", "aru-cli", "aru-py"][..]),
        ("aru-front", &["aru-cli", "aru-py"][..]),
    ] {
        for n in never {
            assert!(!aru(k).contains(*n), "{k} depends on {n}");
        }
    }
}

#[test]
fn only_the_front_ends_know_their_frameworks() {
    for k in crates() {
        let deps = dependencies(&k);
        for (dep, owner) in [
            ("clap", "aru-cli"),
            ("indicatif", "aru-cli"),
            ("pyo3", "aru-py"),
            ("numpy", "aru-py"),
        ] {
            assert!(
                k == owner || !deps.contains(dep),
                "{k} depends on {dep}, which only {owner} may"
            );
        }
    }
}

/// The code of a source file without its `#[cfg(test)] mod tests` and without comments.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => &text[..],
    };
    text.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `(module path, file)` of every source file of a crate.
fn modules(krate: &str) -> Vec<(String, PathBuf)> {
    fn walk(dir: &Path, src: &Path, out: &mut Vec<(String, PathBuf)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, src, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(src).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if matches!(
                    parts.last().map(String::as_str),
                    Some("mod" | "lib" | "main")
                ) {
                    parts.pop();
                }
                out.push((parts.join("::"), p));
            }
        }
    }
    let src = crates_dir().join(krate).join("src");
    let mut out = Vec::new();
    walk(&src, &src, &mut out);
    out
}

#[test]
fn libraries_do_no_file_or_terminal_io() {
    for k in LIBRARIES {
        for (m, p) in modules(k) {
            let c = code(&p);
            for what in [
                "std::fs",
                "println!",
                "eprintln!",
                "print!(",
                "std::io::stdin",
            ] {
                assert!(!c.contains(what), "{k}::{m} uses {what}");
            }
        }
    }
}

#[test]
fn no_crate_has_a_circle_of_module_imports() {
    for k in crates() {
        let mods = modules(&k);
        let names: BTreeSet<&str> = mods.iter().map(|(m, _)| m.as_str()).collect();
        let mut graph: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
        for (m, p) in &mods {
            let c = code(p);
            let mut rest = c.as_str();
            while let Some(i) = rest.find("crate::") {
                rest = &rest[i + "crate::".len()..];
                let path: String = rest
                    .chars()
                    .take_while(|ch| ch.is_alphanumeric() || *ch == '_' || *ch == ':')
                    .collect();
                // The longest module path named, e.g. `sweep::plan` before `sweep`.
                let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
                let target = (1..=segs.len())
                    .rev()
                    .map(|n| segs[..n].join("::"))
                    .find(|t| names.contains(t.as_str()));
                if let Some(t) = target {
                    let t = *names.get(t.as_str()).unwrap();
                    // A parent module re-exporting its children is not an import circle.
                    if t != m && !t.starts_with(&format!("{m}::")) && !m.is_empty() {
                        graph.entry(m.as_str()).or_default().insert(t);
                    }
                }
            }
        }
        // Depth-first search for a back edge.
        fn visit<'a>(
            v: &'a str,
            g: &BTreeMap<&'a str, BTreeSet<&'a str>>,
            state: &mut BTreeMap<&'a str, u8>,
            stack: &mut Vec<&'a str>,
        ) -> Option<Vec<&'a str>> {
            state.insert(v, 1);
            stack.push(v);
            for &w in g.get(v).into_iter().flatten() {
                match state.get(w) {
                    Some(1) => {
                        let i = stack.iter().position(|x| *x == w).unwrap();
                        let mut cycle = stack[i..].to_vec();
                        cycle.push(w);
                        return Some(cycle);
                    }
                    Some(_) => {}
                    None => {
                        if let Some(c) = visit(w, g, state, stack) {
                            return Some(c);
                        }
                    }
                }
            }
            stack.pop();
            state.insert(v, 2);
            None
        }
        let mut state = BTreeMap::new();
        for &v in graph.keys() {
            if !state.contains_key(v) {
                let found = visit(v, &graph, &mut state, &mut Vec::new());
                assert!(
                    found.is_none(),
                    "{k}: modules import each other in a circle: {}",
                    found.unwrap_or_default().join(" -> ")
                );
            }
        }
    }
}

//! The core's top-level modules depend on each other without a cycle (the
//! paper's parts below, the planner above them, the jobs on top): every
//! `crate::<module>` a module's code names, outside comments and tests, is
//! an edge, and the graph must be acyclic.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The Rust files of a top-level module (`name.rs`, or every file under `name/`).
fn files(root: &Path, name: &str) -> Vec<PathBuf> {
    let dir = root.join(name);
    if dir.is_dir() {
        let mut out = Vec::new();
        let mut todo = vec![dir];
        while let Some(d) = todo.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    todo.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    out.push(p);
                }
            }
        }
        out
    } else {
        vec![root.join(format!("{name}.rs"))]
    }
}

/// The code of a file: comments dropped, and nothing from the first
/// `#[cfg(test)]` on (test modules sit at the end of a file); `tests.rs`
/// files are tests.
fn code(path: &Path) -> String {
    if path.file_name().is_some_and(|f| f == "tests.rs") {
        return String::new();
    }
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap();
    text.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_top_level_modules_form_no_cycle() {
    let root = src();
    let lib = std::fs::read_to_string(root.join("lib.rs")).unwrap();
    let modules: Vec<String> = lib
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let l = l.strip_prefix("pub ").unwrap_or(l);
            let l = l.strip_prefix("pub(crate) ").unwrap_or(l);
            l.strip_prefix("mod ")?.strip_suffix(';').map(str::to_owned)
        })
        .collect();
    assert!(modules.len() > 15, "{modules:?}");
    for m in ["world", "plan", "uncertainty", "cost", "report", "scenario"] {
        assert!(modules.iter().any(|x| x == m), "{m} in {modules:?}");
    }
    let mut deps: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for m in &modules {
        let text: String = files(&root, m).iter().map(|f| code(f)).collect();
        let uses = modules
            .iter()
            .filter(|o| *o != m)
            .filter(|o| {
                text.match_indices(&format!("crate::{o}")).any(|(i, s)| {
                    let next = text[i + s.len()..].chars().next();
                    !next.is_some_and(|c| c.is_alphanumeric() || c == '_')
                })
            })
            .map(String::as_str)
            .collect();
        deps.insert(m, uses);
    }
    // The modules the issue named: the planner uses the world and the
    // perturbed worlds, and neither uses the planner.
    assert!(deps["plan"].contains("world") && deps["plan"].contains("uncertainty"));
    assert!(deps["uncertainty"].contains("world"));
    for m in ["world", "uncertainty", "cost"] {
        assert!(!deps[m].contains("plan"), "{m} uses plan: {:?}", deps[m]);
    }
    // The jobs' layer: `export` has errors of its own and reads plans
    // itself, so it and `pipeline` use neither each other.
    assert!(!deps["export"].contains("pipeline") && !deps["pipeline"].contains("export"));
    // Depth-first search for a cycle.
    fn visit<'a>(
        m: &'a str,
        deps: &BTreeMap<&'a str, BTreeSet<&'a str>>,
        state: &mut BTreeMap<&'a str, u8>,
        path: &mut Vec<&'a str>,
    ) {
        match state.get(m) {
            Some(2) => return,
            Some(1) => panic!("a cycle: {} -> {m}", path.join(" -> ")),
            _ => {}
        }
        state.insert(m, 1);
        path.push(m);
        for d in &deps[m] {
            visit(d, deps, state, path);
        }
        path.pop();
        state.insert(m, 2);
    }
    let mut state = BTreeMap::new();
    for m in deps.keys() {
        visit(m, &deps, &mut state, &mut Vec::new());
    }
}

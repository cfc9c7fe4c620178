//! The module layering: every `crate::` path in the library's code (comments aside) points to
//! a module at the same layer or below, so no two modules import each other.
//!
//! The layers, bottom up, as the method reads: math, vehicle, disturbance, estimation,
//! planning, world, repulsion, perception, safety, control, sim, replan, scene, experiment,
//! record, output, generate, campaign, swarm, report. (The binary's `src/cli/` sits above them
//! all and is not part of the library.)

use std::collections::BTreeMap;
use std::path::Path;

const LAYERS: [&str; 20] = [
    "math",
    "vehicle",
    "disturbance",
    "estimation",
    "planning",
    "world",
    "repulsion",
    "perception",
    "safety",
    "control",
    "sim",
    "replan",
    "scene",
    "experiment",
    "record",
    "output",
    "generate",
    "campaign",
    "swarm",
    "report",
];

/// The library's top-level module of a file under `src/` (`None` for lib.rs and the binary).
fn module_of(rel: &Path) -> Option<String> {
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.trim_end_matches(".rs").to_string();
    match name.as_str() {
        "lib" | "main" | "cli" => None,
        _ => Some(name),
    }
}

/// Every `crate::NAME` in `text`'s code lines (line comments and doc comments skipped).
fn crate_paths(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let tail = &rest[i + 7..];
            let name: String = tail
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.push((n + 1, name));
            }
            rest = tail;
        }
    }
    out
}

fn visit(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            visit(&p, files);
        } else if p.extension().is_some_and(|x| x == "rs") {
            files.push(p);
        }
    }
}

#[test]
fn every_import_points_down_the_layers_and_no_module_imports_another_that_imports_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    visit(&src, &mut files);
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut edges: BTreeMap<(String, String), String> = BTreeMap::new();
    let mut upward = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let Some(from) = module_of(rel) else { continue };
        let from_rank = rank(&from)
            .unwrap_or_else(|| panic!("src/{}: module `{from}` is in no layer", rel.display()));
        let text = std::fs::read_to_string(f).unwrap();
        for (line, to) in crate_paths(&text) {
            if to == from {
                continue;
            }
            let Some(to_rank) = rank(&to) else {
                // `crate::prelude`, `crate::guide`: re-exports and docs only.
                continue;
            };
            let at = format!("src/{}:{line}", rel.display());
            if to_rank > from_rank {
                upward.push(format!("{at}: `{from}` imports `{to}`, a layer above it"));
            }
            edges.entry((from.clone(), to)).or_insert(at);
        }
    }
    let cycles: Vec<String> = edges
        .iter()
        .filter(|((a, b), _)| edges.contains_key(&(b.clone(), a.clone())))
        .map(|((a, b), at)| format!("{a} ⇄ {b} (at {at})"))
        .collect();
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
    // The check sees the library: every layer has code.
    for l in LAYERS {
        assert!(
            edges.keys().any(|(a, b)| a == l || b == l),
            "no import from or to `{l}`: is the layer list current?"
        );
    }
}

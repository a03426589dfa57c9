//! The crate's layers (docs/design.md): imports point down only. Reads every
//! file under `src/` as text, finds the top-level modules it names through
//! `crate::…` (comments left out), and checks that each such import goes to
//! a module of a lower layer, or of the same layer without a way back, and
//! that nothing outside the CLI names the CLI.
//!
//! Run alone with `cargo test --test layers`; a failure names the file and
//! the import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers from the bottom, as docs/design.md draws them.
const LAYERS: &[&[&str]] = &[
    &["model", "error", "interrupt", "io", "stats", "adam"],
    &["mjcf", "dynamics", "trajectory"],
    &["scene", "recording", "ik", "dtw", "heuristics"],
    &["gpu", "value"],
    &["planner", "bench", "batch"],
    &["synth", "train"],
    &["inference"],
    &["experiment", "stream", "fit"],
    &["report", "cli"],
    &["main"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ reads") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level module a file of `src/` belongs to (`lib` for lib.rs).
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).expect("under src");
    let first = rel.components().next().expect("a component");
    let name = first.as_os_str().to_string_lossy();
    name.trim_end_matches(".rs").to_string()
}

/// The code of a file without its comments (line comments and doc comments;
/// the crate has no block comments).
fn code(text: &str) -> String {
    text.lines()
        .map(|line| {
            // A `//` inside a string literal would cut the line short; the
            // crate's strings hold no `crate::` after one.
            match line.find("//") {
                Some(i) => &line[..i],
                None => line,
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every top-level module `text` names through `crate::` (also inside
/// `use crate::{a, b::c}` groups).
fn imports(text: &str) -> BTreeSet<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // Top-level names of the group: after `{` or a `,` at depth 0.
            let mut depth = 0;
            let mut start = true;
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if c.is_whitespace() => {}
                    _ if start && depth == 0 => {
                        out.insert(ident(&group[k..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            out.insert(ident(rest));
        }
    }
    out.remove("");
    out
}

/// A circle of imports, as the modules along it (the first again at the end).
fn find_circle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn walk(
        at: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == at) {
            let mut circle = path[i..].to_vec();
            circle.push(at.to_string());
            return Some(circle);
        }
        if done.contains(at) {
            return None;
        }
        path.push(at.to_string());
        for next in edges.get(at).into_iter().flatten() {
            if let Some(c) = walk(next, edges, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(at.to_string());
        None
    }
    let mut done = BTreeSet::new();
    edges
        .keys()
        .find_map(|m| walk(m, edges, &mut Vec::new(), &mut done))
}

#[test]
fn imports_point_down_only_and_only_the_cli_names_the_cli() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut wrong = Vec::new();
    for file in &files {
        let from = module_of(&src, file);
        if from == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(file).expect("reads");
        let Some(from_layer) = layer_of(&from) else {
            wrong.push(format!(
                "{}: module `{from}` is in no layer of this test (add it where docs/design.md puts it)",
                file.display()
            ));
            continue;
        };
        for to in imports(&code(&text)) {
            if to == from {
                continue;
            }
            if to == "cli" && from != "main" {
                wrong.push(format!(
                    "{}: names `crate::cli`; only main.rs may (library code goes below the CLI)",
                    file.display()
                ));
            }
            match layer_of(&to) {
                None => wrong.push(format!(
                    "{}: imports `crate::{to}`, a module in no layer",
                    file.display()
                )),
                Some(to_layer) if to_layer > from_layer => wrong.push(format!(
                    "{}: `{from}` (layer {}) imports `crate::{to}` (layer {}), above it",
                    file.display(),
                    from_layer + 1,
                    to_layer + 1
                )),
                Some(_) => {
                    edges.entry(from.clone()).or_default().insert(to);
                }
            }
        }
    }
    // Imports across layers point down, so a circle could only close within
    // a layer: look for one from every module.
    if let Some(circle) = find_circle(&edges) {
        wrong.push(format!("modules import each other: {}", circle.join(" → ")));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn a_circle_within_a_layer_is_found() {
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, b) in [("ik", "recording"), ("recording", "dtw"), ("dtw", "ik")] {
        edges.entry(a.into()).or_default().insert(b.into());
    }
    assert_eq!(
        find_circle(&edges).expect("a circle"),
        ["dtw", "ik", "recording", "dtw"]
    );
    edges.get_mut("dtw").expect("dtw").clear();
    assert_eq!(find_circle(&edges), None);
}

#[test]
fn the_import_reader_sees_groups_and_skips_comments() {
    let text = "use crate::{error::Error, gpu::{context, layout}, io};\n\
                // crate::cli is only named here\n\
                let x = crate::stats::mean(&v); /// [`crate::report`]\n";
    let got: Vec<String> = imports(&code(text)).into_iter().collect();
    assert_eq!(got, ["error", "gpu", "io", "stats"]);
}

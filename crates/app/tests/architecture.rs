//! The shape of `nbar-app`'s code, checked from its source: the modules import each other in one
//! direction only (no circles, parent and child included: a `mod.rs` that uses its children is not
//! used by them), every file starts with a module doc saying what it owns, and no file of the
//! sketcher exceeds the size the architecture asks for.
#![allow(clippy::unwrap_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The most lines of code (docs included, its test module not) a file of the crate may have.
const MAX_LINES: usize = 600;

/// The most lines a function may have.
const MAX_FN_LINES: usize = 100;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// `src/ui/panels/menu.rs` → `["ui", "panels", "menu"]`; `mod.rs` and `lib.rs` name their folder.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
        parts.pop();
    }
    parts
}

/// The code of a file without its comments and strings' doc links (line comments only: the crate
/// writes no block comments).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(k) => &l[..k],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The modules a file's code refers to: `crate::a::b`, `super::x`, and in `use` items paths that
/// start at a child module; each resolved to the deepest module that exists.
fn references(module: &[String], text: &str, modules: &BTreeSet<Vec<String>>) -> BTreeSet<Vec<String>> {
    let code = code(text);
    let mut out = BTreeSet::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut k = 0;
    while k < bytes.len() {
        let at_word =
            k == 0 || !(bytes[k - 1].is_alphanumeric() || bytes[k - 1] == '_' || bytes[k - 1] == ':');
        if !at_word {
            k += 1;
            continue;
        }
        let mut end = k;
        while end < bytes.len() && (bytes[end].is_alphanumeric() || bytes[end] == '_' || bytes[end] == ':') {
            end += 1;
        }
        let path: String = bytes[k..end].iter().collect();
        k = end.max(k + 1);
        let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
        if segs.len() < 2 {
            continue;
        }
        let (mut base, rest): (Vec<String>, &[&str]) = match segs[0] {
            "crate" => (Vec::new(), &segs[1..]),
            "super" => {
                let mut b = module.to_vec();
                let mut i = 0;
                while segs.get(i) == Some(&"super") {
                    b.pop();
                    i += 1;
                }
                (b, &segs[i..])
            }
            "self" => (module.to_vec(), &segs[1..]),
            first => {
                let mut child = module.to_vec();
                child.push(first.to_string());
                if modules.contains(&child) {
                    (module.to_vec(), &segs[..])
                } else {
                    continue;
                }
            }
        };
        for s in rest {
            let mut next = base.clone();
            next.push((*s).to_string());
            if modules.contains(&next) {
                base = next;
            } else {
                break;
            }
        }
        // The crate root only declares and re-exports (`crate::solver` is the solver crate).
        if base != module && !base.is_empty() {
            out.insert(base);
        }
    }
    out
}

#[test]
fn the_modules_import_each_other_in_one_direction() {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut graph: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let m = module_of(&src, f);
        let text = std::fs::read_to_string(f).unwrap();
        graph.insert(m.clone(), references(&m, &text, &modules));
    }
    assert!(
        graph[&vec!["ui".to_string(), "state".into()]].contains(&vec!["ui".to_string(), "command".into()]),
        "the scan sees `use super::command::…`: {:?}",
        graph[&vec!["ui".to_string(), "state".into()]]
    );
    // Depth-first search for a cycle.
    fn visit(
        m: &Vec<String>,
        graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        on_path: &mut Vec<Vec<String>>,
        done: &mut BTreeSet<Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        if let Some(k) = on_path.iter().position(|x| x == m) {
            let mut cycle = on_path[k..].to_vec();
            cycle.push(m.clone());
            return Some(cycle);
        }
        if done.contains(m) {
            return None;
        }
        on_path.push(m.clone());
        for n in graph.get(m).into_iter().flatten() {
            if let Some(c) = visit(n, graph, on_path, done) {
                return Some(c);
            }
        }
        on_path.pop();
        done.insert(m.clone());
        None
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        if let Some(cycle) = visit(m, &graph, &mut Vec::new(), &mut done) {
            let names: Vec<String> = cycle.iter().map(|c| format!("crate::{}", c.join("::"))).collect();
            panic!("an import circle: {}", names.join(" → "));
        }
    }
}

#[test]
fn every_file_says_what_it_owns_and_files_and_functions_stay_small() {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut too_long = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        assert!(first.starts_with("//!"), "{} has no module doc", f.display());
        let lines: Vec<&str> = text.lines().collect();
        let code = lines
            .iter()
            .position(|l| l.starts_with("#[cfg(test)]"))
            .unwrap_or(lines.len());
        if code > MAX_LINES {
            too_long.push(format!("{}: {code} lines of code", f.display()));
        }
        // A function runs from its `fn` line to the closing brace at the same indentation.
        for (i, l) in lines[..code].iter().enumerate() {
            let body = l.trim_start();
            let indent = &l[..l.len() - body.len()];
            let is_fn = ["fn ", "pub fn ", "pub(crate) fn ", "pub(super) fn "]
                .iter()
                .any(|p| body.starts_with(p));
            if !is_fn || body.ends_with(';') {
                continue;
            }
            let close = format!("{indent}}}");
            if let Some(n) = lines[i + 1..code].iter().position(|x| *x == close)
                && n + 1 > MAX_FN_LINES
            {
                too_long.push(format!(
                    "{}:{}: a function of {} lines",
                    f.display(),
                    i + 1,
                    n + 2
                ));
            }
        }
    }
    assert!(too_long.is_empty(), "too long:\n{}", too_long.join("\n"));
}

/// The checker finds a circle where there is one.
#[test]
fn the_scan_sees_a_circle() {
    let modules: BTreeSet<Vec<String>> = [vec!["a".to_string()], vec!["b".to_string()]].into();
    let a = references(
        &["a".into()],
        "use crate::b::Thing;\n// crate::a in a comment\n",
        &modules,
    );
    let b = references(&["b".into()], "fn f() { super::a::g() }", &modules);
    assert_eq!(a, [vec!["b".to_string()]].into());
    assert_eq!(b, [vec!["a".to_string()]].into());
}

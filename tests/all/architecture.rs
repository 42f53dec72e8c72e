//! The shape of the workspace's code, checked from its source in all four crates (`nbar-solver`,
//! `nbar-app`, the `nbar` command line, `nbar-python`): each crate's modules import each other in one direction
//! only (no circles, parent and child included: a `mod.rs` that uses its children is not used by
//! them; a name re-exported at the crate root counts as its module), every file starts with a module
//! doc saying what it owns, files stay under [`MAX_LINES`] lines of code and functions under
//! [`MAX_FN_LINES`] (tests beside the code not counted). The checks are tried on planted faults too:
//! a circle, an over-long function and a file without a module doc each fail them.
#![allow(clippy::unwrap_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The most lines of code (docs included, its test module not) a file may have.
const MAX_LINES: usize = 600;

/// The most lines a function may have.
const MAX_FN_LINES: usize = 100;

/// The source folders of the workspace's crates.
const CRATES: [&str; 4] = ["crates/solver/src", "crates/app/src", "src", "python/src"];

type Module = Vec<String>;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") && p.file_name().is_some_and(|n| n != "tests.rs") {
            // A `tests.rs` is a module of tests beside the code (`#[cfg(test)] mod tests;`).
            out.push(p);
        }
    }
}

/// `src/ui/panels/menu.rs` → `["ui", "panels", "menu"]`; `mod.rs` and `lib.rs` name their folder.
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if parts
        .last()
        .is_some_and(|l| l == "mod" || l == "lib" || l == "main")
    {
        parts.pop();
    }
    parts
}

/// The code of a file before its test module, without line comments (the workspace writes no block
/// comments).
fn code(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[..code_end(&lines)]
        .iter()
        .map(|l| match l.find("//") {
            Some(k) => &l[..k],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Where a file's code ends: at its inline test module (`#[cfg(test)]` then `mod … {`), else at
/// its end. (A `#[cfg(test)] mod tests;` declaring a file of tests ends nothing.)
fn code_end(lines: &[&str]) -> usize {
    (0..lines.len())
        .find(|&i| {
            lines[i].starts_with("#[cfg(test)]")
                && lines[i + 1..]
                    .iter()
                    .find(|n| !n.starts_with("#["))
                    .is_some_and(|n| n.starts_with("mod ") && n.trim_end().ends_with('{'))
        })
        .unwrap_or(lines.len())
}

/// The paths of a piece of code (`a::b::c`, `crate::{x, y::z}` unfolded into `crate::x`,
/// `crate::y::z`), each as its segments.
fn paths(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut k = 0;
    let word = |c: char| c.is_alphanumeric() || c == '_';
    while k < chars.len() {
        if !word(chars[k]) || (k > 0 && (word(chars[k - 1]) || chars[k - 1] == ':')) {
            k += 1;
            continue;
        }
        let (segs, end) = path_at(&chars, k);
        out.extend(segs);
        k = end.max(k + 1);
    }
    out
}

/// The path starting at `k`, with a trailing `{…}` group unfolded; returns the paths and where
/// scanning goes on.
fn path_at(chars: &[char], mut k: usize) -> (Vec<Vec<String>>, usize) {
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let mut segs = Vec::new();
    loop {
        let start = k;
        while k < chars.len() && word(chars[k]) {
            k += 1;
        }
        if k > start {
            segs.push(chars[start..k].iter().collect::<String>());
        } else if k < chars.len() && chars[k] == '*' && !segs.is_empty() {
            // A glob (`use super::*`) refers to the module itself.
            segs.push("*".into());
            k += 1;
            break;
        }
        if k + 1 < chars.len() && chars[k] == ':' && chars[k + 1] == ':' {
            k += 2;
            if k < chars.len() && chars[k] == '{' {
                // A group: each comma-separated item at depth one is a path under `segs`.
                let mut depth = 0;
                let mut item = String::new();
                let mut out = Vec::new();
                let mut j = k;
                while j < chars.len() {
                    let c = chars[j];
                    match c {
                        '{' => {
                            depth += 1;
                            if depth > 1 {
                                item.push(c);
                            }
                        }
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                j += 1;
                                break;
                            }
                            item.push(c);
                        }
                        ',' if depth == 1 => {
                            out.push(std::mem::take(&mut item));
                        }
                        _ => item.push(c),
                    }
                    j += 1;
                }
                out.push(item);
                let mut all = Vec::new();
                for it in out {
                    let inner: Vec<char> = it.trim().chars().collect();
                    if inner.is_empty() {
                        continue;
                    }
                    let (sub, _) = path_at(&inner, 0);
                    for s in sub {
                        let mut p = segs.clone();
                        p.extend(s);
                        all.push(p);
                    }
                    if inner.iter().all(|c| word(*c)) {
                        // `self` and plain names are covered above.
                    }
                }
                return (all, j);
            }
            continue;
        }
        break;
    }
    (vec![segs], k)
}

/// Whether a line opens a re-export (`pub use`, `pub(crate) use`, `pub(super) use`).
fn is_reexport(line: &str) -> bool {
    ["pub use ", "pub(crate) use ", "pub(super) use "]
        .iter()
        .any(|p| line.starts_with(p))
}

/// A module's code split into its re-export items (a name's alias, not a use) and the rest.
fn split_reexports(code: &str) -> (String, String) {
    let (mut reexports, mut rest) = (String::new(), String::new());
    let mut inside = false;
    for line in code.lines() {
        inside = inside || is_reexport(line);
        if inside {
            reexports.push_str(line);
            reexports.push('\n');
            inside = !line.contains(';');
        } else {
            rest.push_str(line);
            rest.push('\n');
        }
    }
    (reexports, rest)
}

/// A path's segments resolved from `module`: the module the path starts at and the segments after
/// it; `None` for a path outside the crate.
fn start_of<'a>(
    module: &[String],
    segs: &'a [String],
    modules: &BTreeSet<Module>,
) -> Option<(Module, &'a [String])> {
    match segs.first()?.as_str() {
        "crate" => Some((Vec::new(), &segs[1..])),
        "super" => {
            let mut b = module.to_vec();
            let mut i = 0;
            while segs.get(i).is_some_and(|s| s == "super") {
                b.pop();
                i += 1;
            }
            Some((b, &segs[i..]))
        }
        "self" => Some((module.to_vec(), &segs[1..])),
        first => {
            let mut child = module.to_vec();
            child.push(first.to_string());
            modules.contains(&child).then(|| (module.to_vec(), segs))
        }
    }
}

/// Re-exports: per module, a name it re-exports → the module that name comes from.
type Reexports = BTreeMap<Module, BTreeMap<String, Module>>;

/// The deepest module a path reaches, through the modules' re-exports.
fn resolve(mut base: Module, rest: &[String], modules: &BTreeSet<Module>, reexports: &Reexports) -> Module {
    for s in rest {
        let mut next = base.clone();
        next.push(s.clone());
        if modules.contains(&next) {
            base = next;
            continue;
        }
        // A name re-exported here stands for its own module (followed through chains of them).
        for _ in 0..8 {
            match reexports.get(&base).and_then(|r| r.get(s)) {
                Some(m) if *m != base => base = m.clone(),
                _ => break,
            }
        }
        break;
    }
    base
}

/// Each module's re-exported names and where they come from.
fn reexports_of(texts: &[(Module, String)], modules: &BTreeSet<Module>) -> Reexports {
    let mut out: Reexports = BTreeMap::new();
    // Two passes follow re-exports of re-exports in either order of the files.
    for _ in 0..2 {
        for (m, t) in texts {
            let (items, _) = split_reexports(&code(t));
            for p in paths(&items) {
                if p.first().is_some_and(|s| s == "pub") {
                    continue;
                }
                let Some((base, rest)) = start_of(m, &p, modules) else {
                    continue;
                };
                let Some(name) = rest.last() else { continue };
                let target = resolve(base, &rest[..rest.len() - 1], modules, &out);
                let target = resolve(target, std::slice::from_ref(name), modules, &out);
                if target != *m {
                    out.entry(m.clone()).or_default().insert(name.clone(), target);
                }
            }
        }
    }
    out
}

/// The modules a file's code refers to: `crate::a::b`, `super::x`, `self::x`, paths that start at a
/// child module, and names re-exported by a module (`crate::Name`, `super::Name`) as the module they
/// come from; each resolved to the deepest module that exists. Its own re-exports are not uses.
fn references(
    module: &[String],
    text: &str,
    modules: &BTreeSet<Module>,
    reexports: &Reexports,
) -> BTreeSet<Module> {
    let mut out = BTreeSet::new();
    let (_, code) = split_reexports(&code(text));
    for segs in paths(&code) {
        if segs.len() < 2 {
            continue;
        }
        let Some((base, rest)) = start_of(module, &segs, modules) else {
            continue;
        };
        let base = resolve(base, rest, modules, reexports);
        if base != module && !base.is_empty() {
            out.insert(base);
        }
    }
    out
}

/// The import graph of one crate's source folder.
fn graph_of(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = Vec::new();
    sources(src, &mut files);
    let texts: Vec<(Module, String)> = files
        .iter()
        .map(|f| (module_of(src, f), std::fs::read_to_string(f).unwrap()))
        .collect();
    graph_of_texts(&texts)
}

fn graph_of_texts(texts: &[(Module, String)]) -> BTreeMap<Module, BTreeSet<Module>> {
    let modules: BTreeSet<Module> = texts.iter().map(|(m, _)| m.clone()).collect();
    let reexports = reexports_of(texts, &modules);
    texts
        .iter()
        .map(|(m, t)| (m.clone(), references(m, t, &modules, &reexports)))
        .collect()
}

/// A circle of the graph, if there is one (depth-first search).
fn circle(graph: &BTreeMap<Module, BTreeSet<Module>>) -> Option<Vec<Module>> {
    fn visit(
        m: &Module,
        graph: &BTreeMap<Module, BTreeSet<Module>>,
        on_path: &mut Vec<Module>,
        done: &mut BTreeSet<Module>,
    ) -> Option<Vec<Module>> {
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
    graph
        .keys()
        .find_map(|m| visit(m, graph, &mut Vec::new(), &mut done))
}

/// What is wrong with one file's shape: no module doc, too many lines, functions too long.
fn shape_faults(name: &str, text: &str) -> Vec<String> {
    let mut faults = Vec::new();
    let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    if !first.starts_with("//!") {
        faults.push(format!("{name}: no module doc"));
    }
    let lines: Vec<&str> = text.lines().collect();
    let code = code_end(&lines);
    if code > MAX_LINES {
        faults.push(format!("{name}: {code} lines of code"));
    }
    // A function runs from its `fn` line to the closing brace at the same indentation.
    for (i, l) in lines[..code].iter().enumerate() {
        let body = l.trim_start();
        let indent = &l[..l.len() - body.len()];
        let body = body.strip_prefix("const ").unwrap_or(body);
        let is_fn = [
            "fn ",
            "pub fn ",
            "pub(crate) fn ",
            "pub(super) fn ",
            "pub const fn ",
            "pub(crate) const fn ",
        ]
        .iter()
        .any(|p| body.starts_with(p));
        if !is_fn || body.ends_with(';') {
            continue;
        }
        let close = format!("{indent}}}");
        if let Some(n) = lines[i + 1..code].iter().position(|x| *x == close)
            && n + 1 > MAX_FN_LINES
        {
            faults.push(format!("{name}:{}: a function of {} lines", i + 1, n + 2));
        }
    }
    faults
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_crate_s_modules_import_each_other_in_one_direction() {
    for krate in CRATES {
        let graph = graph_of(&workspace().join(krate));
        assert!(graph.len() > 2, "{krate}: the scan found {} modules", graph.len());
        if let Some(cycle) = circle(&graph) {
            let names: Vec<String> = cycle.iter().map(|c| format!("crate::{}", c.join("::"))).collect();
            panic!("{krate}: an import circle: {}", names.join(" → "));
        }
    }
    // The scan sees `use super::command::…` in the sketcher's state.
    let app = graph_of(&workspace().join("crates/app/src"));
    let state = vec!["ui".to_string(), "state".into()];
    assert!(
        app[&state].contains(&vec!["ui".to_string(), "command".into()]),
        "{:?}",
        app[&state]
    );
}

#[test]
fn every_file_says_what_it_owns_and_files_and_functions_stay_small() {
    let mut faults = Vec::new();
    for krate in CRATES {
        let mut files = Vec::new();
        sources(&workspace().join(krate), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let name = f.strip_prefix(workspace()).unwrap().display().to_string();
            faults.extend(shape_faults(&name, &text));
        }
    }
    assert!(
        faults.is_empty(),
        "{} faults:\n{}",
        faults.len(),
        faults.join("\n")
    );
}

fn m(s: &str) -> Module {
    s.split("::").map(str::to_string).collect()
}

/// A planted circle is found: directly, through a `use` group, and through a root re-export.
#[test]
fn the_scan_sees_a_planted_circle() {
    let direct = [
        (vec![], "mod a;\nmod b;\n".to_string()),
        (
            m("a"),
            "use crate::b::Thing;\n// crate::a in a comment\n".to_string(),
        ),
        (m("b"), "fn f() { super::a::g() }".to_string()),
    ];
    let g = graph_of_texts(&direct);
    assert_eq!(g[&m("a")], [m("b")].into());
    assert_eq!(g[&m("b")], [m("a")].into());
    assert!(circle(&g).is_some());
    let grouped = [
        (vec![], "mod a;\nmod b;\nmod c;\npub use c::Cee;\n".to_string()),
        (m("a"), "use crate::{b::{self, Bee}, x};\n".to_string()),
        (m("b"), "use crate::Cee;\n".to_string()),
        (m("c"), "use crate::{a::Ay};\n".to_string()),
    ];
    let g = graph_of_texts(&grouped);
    assert_eq!(g[&m("a")], [m("b")].into());
    assert_eq!(g[&m("b")], [m("c")].into());
    assert_eq!(circle(&g).map(|c| c.len()), Some(4));
    // The same without the closing import has no circle.
    let mut open = grouped.clone();
    open[3].1 = "use std::fmt;\n".into();
    assert!(circle(&graph_of_texts(&open)).is_none());
    // The real solver with one planted import closing a circle: the file form's checks using the
    // sketch compiler (which reads them).
    let src = workspace().join("crates/solver/src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut texts: Vec<(Module, String)> = files
        .iter()
        .map(|f| (module_of(&src, f), std::fs::read_to_string(f).unwrap()))
        .collect();
    assert!(
        circle(&graph_of_texts(&texts)).is_none(),
        "the solver has a circle already"
    );
    let check = texts
        .iter()
        .position(|(module, _)| *module == m("format::check"))
        .unwrap();
    texts[check]
        .1
        .insert_str(0, "//! planted\nuse crate::compile::sketch::Compiler;\n");
    assert!(
        circle(&graph_of_texts(&texts)).is_some(),
        "a planted circle goes unseen"
    );
}

/// A planted over-long function, an over-long file and a missing module doc are found.
#[test]
fn the_shape_check_sees_planted_faults() {
    let good = "//! A module.\nfn f() {\n    let x = 1;\n}\n";
    assert!(shape_faults("good.rs", good).is_empty());
    let long_fn = format!(
        "//! A module.\npub(crate) fn f() {{\n{}}}\n",
        "    g();\n".repeat(MAX_FN_LINES)
    );
    assert_eq!(
        shape_faults("f.rs", &long_fn).len(),
        1,
        "{:?}",
        shape_faults("f.rs", &long_fn)
    );
    let method = format!(
        "//! A module.\nimpl X {{\n    fn f() {{\n{}    }}\n}}\n",
        "        g();\n".repeat(MAX_FN_LINES)
    );
    assert_eq!(shape_faults("m.rs", &method).len(), 1);
    let long_file = format!("//! A module.\n{}", "const A: u8 = 1;\n".repeat(MAX_LINES));
    assert_eq!(shape_faults("l.rs", &long_file).len(), 1);
    // Lines of a test module at the end do not count.
    let tested = format!(
        "//! A module.\n#[cfg(test)]\nmod tests {{\n{}}}\n",
        "    fn t() {}\n".repeat(MAX_LINES)
    );
    assert!(shape_faults("t.rs", &tested).is_empty());
    assert_eq!(shape_faults("n.rs", "fn f() {}\n").len(), 1);
}

/// The solver's face: the nouns its root re-exports and the modules it opens are exactly these, so
/// that a name joins the public face by a decision (made here and in the crate's docs), not by a
/// `pub use` in passing.
#[test]
fn the_solver_s_root_exports_the_curated_set_and_nothing_else() {
    let lib = std::fs::read_to_string(workspace().join("crates/solver/src/lib.rs")).unwrap();
    let code = code(&lib);
    let (reexports, rest) = split_reexports(&code);
    let mut names: Vec<String> = paths(&reexports)
        .into_iter()
        .filter(|p| p.len() > 1)
        .filter_map(|p| p.last().cloned())
        .collect();
    names.sort();
    let mut want: Vec<&str> =
        "AtChangePoint Body Branching Centres Configuration Dimension Driver DriverSpec DriverTarget \
        DriverValue Error Event FourBar Grashof GrueblerKutzbach InstantCentre Inversion JointState LoopFile \
        LoopSystem Mechanism MechanismFile ModelError OnLimit PlanError RunSettings Schedule ScheduleError \
        Sensitivity SensitivityError Simulation SimulationOptions Sketch SolveError SolveOptions SolvePlan State Step Sweep TracePoint \
        Unknown VectorState trace"
            .split_whitespace()
            .collect();
    want.sort_unstable();
    assert_eq!(names, want, "the root's re-exports");
    let mut modules: Vec<&str> = rest
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    modules.sort_unstable();
    assert_eq!(
        modules,
        [
            "centres",
            "contour",
            "error",
            "forces",
            "format",
            "interference",
            "open",
            "plan",
            "sensitivity",
            "simulate",
            "spline",
            "synthesis",
            "system",
            "tolerance"
        ],
        "the public modules"
    );
}

//! The crate's import graph: read from the sources of `sim/src`, every module (a file) with
//! an edge to each module it names (`use crate::..`, `super::..`, inline `crate::a::b`
//! paths and relative `use child::..`), a module's own submodules counting as part of it.
//! The graph must have no circle, between files or between the crate's top-level folders
//! (numerics, state, models, scenes, output, simulation, ...), and no model may name the
//! simulation: models act on the state they are handed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

/// Every `.rs` file under `dir`, by module path (`film/mod.rs` is `["film"]`).
fn modules(dir: &Path) -> BTreeMap<Module, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(dir).unwrap().with_extension("");
                let mut m: Module = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
                if matches!(m.last().map(String::as_str), Some("mod" | "lib")) {
                    m.pop();
                }
                out.insert(m, p);
            }
        }
    }
    out
}

/// The source without its comments (doc comments name paths in prose) and without its unit
/// tests (a `#[cfg(test)]` module at the end of the file, whose `super` is the file itself).
fn code(src: &str) -> String {
    let src = src.find("#[cfg(test)]").map_or(src, |i| &src[..i]);
    src.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

/// The paths a `use` tree names: `a::{b, c::{d, e}}` is `a::b`, `a::c::d`, `a::c::e`.
fn expand(tree: &str) -> Vec<String> {
    fn split(t: &str) -> Vec<&str> {
        let (mut out, mut depth, mut start) = (Vec::new(), 0, 0);
        for (i, ch) in t.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    out.push(&t[start..i]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        out.push(&t[start..]);
        out.into_iter().filter(|s| !s.is_empty()).collect()
    }
    fn walk(prefix: &str, t: &str, out: &mut Vec<String>) {
        for part in split(t) {
            match part.find('{') {
                None => out.push(format!("{prefix}{part}")),
                Some(j) => walk(&format!("{prefix}{}", &part[..j]), &part[j + 1..part.len() - 1], out),
            }
        }
    }
    let t: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let mut out = Vec::new();
    walk("", &t, &mut out);
    out
}

/// Every path the source names through `crate`, `super` or `self`, and the relative `use`s.
fn named_paths(src: &str) -> Vec<String> {
    let mut paths = Vec::new();
    let mut rest = src;
    while let Some(i) = rest.find("use ") {
        let before = rest[..i].chars().last();
        let tail = &rest[i + 4..];
        rest = tail;
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(end) = tail.find(';') {
            paths.extend(expand(&tail[..end]));
        }
    }
    for root in ["crate::", "super::", "self::"] {
        let mut at = 0;
        while let Some(i) = src[at..].find(root) {
            let start = at + i;
            let prev = src[..start].chars().last();
            let end = src[start..].find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).map_or(src.len(), |e| start + e);
            if !prev.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                paths.push(src[start..end].trim_end_matches(':').to_string());
            }
            at = end.max(start + root.len());
        }
    }
    paths
}

/// The module graph of the crate under `dir`.
fn graph(dir: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mods = modules(dir);
    let known: BTreeSet<Module> = mods.keys().cloned().collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, file) in &mods {
        let is_dir = matches!(file.file_stem().and_then(|s| s.to_str()), Some("mod" | "lib"));
        let src = code(&std::fs::read_to_string(file).unwrap());
        let out = edges.entry(m.clone()).or_default();
        for path in named_paths(&src) {
            let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            let Some(first) = segs.first() else { continue };
            let (mut base, mut rest): (Module, &[&str]) = match *first {
                "crate" => (Vec::new(), &segs[1..]),
                "self" => (m.clone(), &segs[1..]),
                "super" => (m.clone(), &segs[..]),
                child if is_dir && known.contains(&[m.clone(), vec![child.to_string()]].concat()) => (m.clone(), &segs[..]),
                _ => continue,
            };
            while rest.first() == Some(&"super") {
                base.pop();
                rest = &rest[1..];
            }
            for s in rest {
                let next = [base.clone(), vec![s.to_string()]].concat();
                if !known.contains(&next) {
                    break;
                }
                base = next;
            }
            // A module's own submodules are part of it.
            if !base.starts_with(m) {
                out.insert(base);
            }
        }
    }
    edges
}

/// The graph's strongly connected components of more than one node (its circles).
fn circles<T: Ord + Clone>(edges: &BTreeMap<T, BTreeSet<T>>) -> Vec<Vec<T>> {
    // Kosaraju: finishing order on the graph, then components on the reversed graph.
    let nodes: BTreeSet<T> = edges.keys().cloned().chain(edges.values().flatten().cloned()).collect();
    let mut seen = BTreeSet::new();
    let mut order = Vec::new();
    for n in &nodes {
        if seen.contains(n) {
            continue;
        }
        let mut stack = vec![(n.clone(), false)];
        while let Some((v, done)) = stack.pop() {
            if done {
                order.push(v);
                continue;
            }
            if !seen.insert(v.clone()) {
                continue;
            }
            stack.push((v.clone(), true));
            for w in edges.get(&v).into_iter().flatten() {
                if !seen.contains(w) {
                    stack.push((w.clone(), false));
                }
            }
        }
    }
    let mut reverse: BTreeMap<T, BTreeSet<T>> = BTreeMap::new();
    for (v, ws) in edges {
        for w in ws {
            reverse.entry(w.clone()).or_default().insert(v.clone());
        }
    }
    let mut assigned = BTreeSet::new();
    let mut out = Vec::new();
    for v in order.iter().rev() {
        if assigned.contains(v) {
            continue;
        }
        let mut comp = Vec::new();
        let mut stack = vec![v.clone()];
        while let Some(x) = stack.pop() {
            if !assigned.insert(x.clone()) {
                continue;
            }
            comp.push(x.clone());
            stack.extend(reverse.get(&x).into_iter().flatten().filter(|y| !assigned.contains(*y)).cloned());
        }
        if comp.len() > 1 {
            comp.sort();
            out.push(comp);
        }
    }
    out
}

/// The crate's sources, or another tree's: `MODULE_GRAPH_SRC=DIR` checks DIR instead (an
/// older checkout, say).
fn src_dir() -> PathBuf {
    std::env::var_os("MODULE_GRAPH_SRC").map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), PathBuf::from)
}

fn show(m: &Module) -> String {
    if m.is_empty() { "lib".into() } else { m.join("/") }
}

/// No two files of `sim/src` import each other, directly or through others.
#[test]
fn no_module_imports_itself_through_others() {
    let found = circles(&graph(&src_dir()));
    let text: Vec<String> = found.iter().map(|c| c.iter().map(show).collect::<Vec<_>>().join(" -> ")).collect();
    assert!(found.is_empty(), "import circles in sim/src: {text:#?}");
}

/// Nor do the crate's top-level folders: each role (numerics, state, models, scenes,
/// output) builds on the ones below it only.
#[test]
fn no_folder_imports_itself_through_others() {
    let mut folders: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, ws) in graph(&src_dir()) {
        let Some(top) = m.first() else { continue };
        for w in ws.iter().filter_map(|w| w.first()).filter(|w| *w != top) {
            folders.entry(top.clone()).or_default().insert(w.clone());
        }
    }
    let found = circles(&folders);
    assert!(found.is_empty(), "circles between the folders of sim/src: {found:?} (edges {folders:?})");
}

/// The checker sees a circle where there is one: `a` uses `b` and `b` uses `a` (through
/// `super`), while a child's use of its parent alone is no circle.
#[test]
fn the_checker_finds_a_planted_circle() {
    let dir = std::env::temp_dir().join(format!("module_graph_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(dir.join("a/mod.rs"), "pub mod inner;\npub use inner::X;\nuse crate::b::Y;\n").unwrap();
    std::fs::write(dir.join("a/inner.rs"), "use super::Z; // a child naming its parent\n").unwrap();
    std::fs::write(dir.join("b.rs"), "use crate::{a::{inner::X}, c};\n").unwrap();
    let found = circles(&graph(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
    let names: Vec<Vec<String>> = found.iter().map(|c| c.iter().map(show).collect()).collect();
    assert_eq!(names, vec![vec!["a".to_string(), "a/inner".to_string(), "b".to_string()]]);
}

/// No model's source names the simulation: every model acts on what the step hands it.
#[test]
fn no_model_names_the_simulation() {
    let models = src_dir().join("models");
    let files = modules(&models);
    assert!(files.len() > 5, "no models folder at {}", models.display());
    let offenders: Vec<String> = files
        .values()
        .filter(|f| {
            let src = code(&std::fs::read_to_string(f).unwrap());
            src.contains("Simulation") || src.contains("crate::simulation")
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(offenders.is_empty(), "models that name the simulation: {offenders:?}");
}

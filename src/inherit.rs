//! Scene inheritance: a scene table that says `inherits = "bubble"` is the named scene with
//! its own tables merged over it, the way Cargo's `[profile.NAME] inherits = "release"` does.
//!
//! ```toml
//! [scenes.bubble_coarse]
//! inherits = "bubble"
//! geometry.film_thickness = 0.0036   # m
//! numerics.l0 = 0.002                # m
//! ```
//!
//! is `bubble` with those two keys replaced. The merge is deep for tables (a key of the child
//! replaces that key only, a table merges into the parent's table) and shallow for
//! everything else (an array or a value replaces the parent's whole). Chains are allowed
//! (`bubble_real_film_coarse` inherits `bubble_real_film`, which inherits `bubble`); a cycle
//! or a parent that is not a scene is refused, naming the scene.
//!
//! The merge works on `toml_edit` items, which keep the byte span of each key and value in
//! the file they were read from, so that an error found when the merged scene is read (an
//! unknown key, a wrong type) still points at the line the user wrote: the child's line for
//! what it set, the parent's for what it inherited.

use std::collections::BTreeMap;
use std::ops::Range;

use toml_edit::{Item, Table, Value};

/// The key that names a scene's parent.
pub const INHERITS: &str = "inherits";

/// Why a scene could not be resolved; `span` is the byte range of the offending
/// `inherits` value in its file.
#[derive(Debug, Clone, PartialEq)]
pub enum InheritError {
    /// `inherits` names no scene.
    Unknown { scene: String, parent: String, span: Option<Range<usize>> },
    /// The chain of parents comes back to a scene already in it (`chain` in order).
    Cycle { chain: Vec<String>, span: Option<Range<usize>> },
    /// `inherits` is not a string, or the scene is not a table.
    NotAName { scene: String, span: Option<Range<usize>> },
}

impl InheritError {
    /// The message, naming the scene; `known` lists the scenes that exist.
    pub fn message(&self, known: &[String]) -> String {
        match self {
            InheritError::Unknown { scene, parent, .. } => {
                format!("scenes.{scene}: inherits `{parent}`, which is not a scene; the scenes are: {}", known.join(", "))
            }
            InheritError::Cycle { chain, .. } => {
                format!("scenes.{}: the scenes inherit in a cycle: {}", chain[0], chain.join(" -> "))
            }
            InheritError::NotAName { scene, .. } => {
                format!("scenes.{scene}: `{INHERITS}` must be the name of another scene, as a string, and the scene a table")
            }
        }
    }

    pub fn span(&self) -> Option<Range<usize>> {
        match self {
            InheritError::Unknown { span, .. } | InheritError::Cycle { span, .. } | InheritError::NotAName { span, .. } => span.clone(),
        }
    }
}

/// The table of an item: a `[table]` or an inline `{ ... }` one (as a table).
pub fn table_of(item: &Item) -> Option<Table> {
    match item {
        Item::Table(t) => Some(t.clone()),
        Item::Value(Value::InlineTable(t)) => Some(t.clone().into_table()),
        _ => None,
    }
}

/// Every inline table under `t` turned into a table, recursively (arrays left as they are),
/// so that a merge meets one kind of table; the items keep their spans.
fn normalise(t: &mut Table) {
    let keys: Vec<String> = t.iter().map(|(k, _)| k.to_string()).collect();
    for k in keys {
        let Some(item) = t.get_mut(&k) else { continue };
        if let Item::Value(Value::InlineTable(inline)) = item {
            *item = Item::Table(inline.clone().into_table());
        }
        if let Item::Table(sub) = item {
            normalise(sub);
        }
    }
}

/// Merges `over` into `base`: a table into a table key by key, anything else replacing
/// what `base` had under that key.
pub fn merge(base: &mut Table, over: &Table) {
    let mut over = over.clone();
    normalise(&mut over);
    normalise(base);
    for (k, _) in over.iter() {
        let (key, item) = over.get_key_value(k).expect("a key of the table");
        match (base.get_mut(k), item) {
            (Some(Item::Table(b)), Item::Table(o)) => merge(b, o),
            _ => {
                base.insert_formatted(key, item.clone());
            }
        }
    }
}

/// The parents of `name`, nearest first, each looked up by `get`; `name` itself first.
fn chain<'a>(name: &str, get: &dyn Fn(&str) -> Option<&'a Item>) -> Result<Vec<(String, Table)>, InheritError> {
    let mut out: Vec<(String, Table)> = Vec::new();
    let mut at = name.to_string();
    loop {
        let item = get(&at).ok_or_else(|| InheritError::NotAName { scene: at.clone(), span: None })?;
        let table = table_of(item).ok_or_else(|| InheritError::NotAName { scene: at.clone(), span: item.span() })?;
        let parent = table.get(INHERITS).map(|p| (p.as_str().map(str::to_string), p.span()));
        out.push((at.clone(), table));
        let Some((parent, span)) = parent else { return Ok(out) };
        let parent = parent.ok_or_else(|| InheritError::NotAName { scene: at.clone(), span: span.clone() })?;
        if out.iter().any(|(n, _)| *n == parent) {
            let mut names: Vec<String> = out.into_iter().map(|(n, _)| n).collect();
            names.push(parent);
            return Err(InheritError::Cycle { chain: names, span });
        }
        if get(&parent).is_none() {
            return Err(InheritError::Unknown { scene: at, parent, span });
        }
        at = parent;
    }
}

/// Scene `name` with its parents merged in, oldest first, without the `inherits` keys.
pub fn resolve<'a>(name: &str, get: &dyn Fn(&str) -> Option<&'a Item>) -> Result<Table, InheritError> {
    let mut parts = chain(name, get)?;
    let (_, mut merged) = parts.pop().expect("a chain holds its scene");
    while let Some((_, child)) = parts.pop() {
        merge(&mut merged, &child);
    }
    merged.remove(INHERITS);
    normalise(&mut merged);
    Ok(merged)
}

/// Every scene of the `scenes` table resolved, in the table's order.
pub fn resolve_all(scenes: &Table) -> Result<Table, InheritError> {
    let get = |n: &str| scenes.get(n);
    let mut out = Table::new();
    for (name, _) in scenes.iter() {
        let (key, _) = scenes.get_key_value(name).expect("a key of the table");
        out.insert_formatted(key, Item::Table(resolve(name, &get)?));
    }
    Ok(out)
}

/// The line (1-based) of byte `offset` in `text`.
pub fn line_at(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The line of every key under `t` (tables and values alike), by dotted path from `prefix`:
/// where the key, or else its value, was written. Keys made by the merge keep the line of
/// the file they came from.
pub fn key_lines(t: &Table, prefix: &str, text: &str, out: &mut BTreeMap<String, usize>) {
    for (k, item) in t.iter() {
        let path = if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
        let span = t.key(k).and_then(|key| key.span()).or_else(|| item.span()).or_else(|| item.as_table().and_then(Table::span));
        if let Some(s) = span {
            out.insert(path.clone(), line_at(text, s.start));
        }
        if let Some(sub) = item.as_table() {
            key_lines(sub, &path, text, out);
        }
    }
}

/// A TOML-style pointer at `span` of `text`: `line L, column C`, the line and a caret.
pub fn snippet(text: &str, span: &Range<usize>) -> String {
    let start = span.start.min(text.len());
    let line = line_at(text, start);
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_text = text[line_start..].lines().next().unwrap_or("");
    let column = text[line_start..start].chars().count() + 1;
    let width = text[start..span.end.min(text.len()).max(start)].lines().next().map_or(1, |s| s.chars().count().max(1));
    let pad = " ".repeat(line.to_string().len());
    format!("line {line}, column {column}\n{pad} |\n{line} | {line_text}\n{pad} | {}{}", " ".repeat(column - 1), "^".repeat(width))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenes(text: &str) -> Table {
        let doc = toml_edit::ImDocument::parse(text.to_string()).unwrap();
        doc.as_table().get("scenes").and_then(table_of).unwrap()
    }

    #[test]
    fn tables_merge_deeply_and_values_replace() {
        let s = scenes(
            "[scenes.a]\nx = 1\nv = [1, 2]\n[scenes.a.t]\np = 1\nq = 2\n[scenes.b]\ninherits = \"a\"\nv = [3]\nt = { q = 5, r = 6 }\n",
        );
        let b = resolve("b", &|n| s.get(n)).unwrap();
        assert_eq!(b.get("x").and_then(Item::as_integer), Some(1));
        assert_eq!(b.get("v").and_then(Item::as_array).map(|a| a.len()), Some(1));
        let t = b.get("t").and_then(Item::as_table).unwrap();
        let got: Vec<(String, i64)> = t.iter().map(|(k, v)| (k.to_string(), v.as_integer().unwrap())).collect();
        assert_eq!(got, vec![("p".into(), 1), ("q".into(), 5), ("r".into(), 6)]);
        assert!(b.get(INHERITS).is_none());
    }

    #[test]
    fn chains_resolve_oldest_first() {
        let s = scenes("[scenes.a]\nx = 1\ny = 1\n[scenes.b]\ninherits = \"a\"\ny = 2\n[scenes.c]\ninherits = \"b\"\nx = 3\n");
        let c = resolve("c", &|n| s.get(n)).unwrap();
        assert_eq!((c.get("x").and_then(Item::as_integer), c.get("y").and_then(Item::as_integer)), (Some(3), Some(2)));
    }

    #[test]
    fn cycles_and_unknown_parents_are_refused_naming_the_scene() {
        let s = scenes("[scenes.a]\ninherits = \"b\"\n[scenes.b]\ninherits = \"a\"\n[scenes.c]\ninherits = \"nope\"\n");
        let known = vec!["a".to_string(), "b".into(), "c".into()];
        let e = resolve("a", &|n| s.get(n)).unwrap_err();
        assert!(matches!(e, InheritError::Cycle { .. }), "{e:?}");
        assert!(e.message(&known).contains("a -> b -> a"), "{}", e.message(&known));
        let e = resolve("c", &|n| s.get(n)).unwrap_err();
        assert!(e.message(&known).contains("scenes.c: inherits `nope`"), "{}", e.message(&known));
        let s = scenes("[scenes.a]\ninherits = 3\n");
        assert!(matches!(resolve("a", &|n| s.get(n)).unwrap_err(), InheritError::NotAName { .. }));
    }

    #[test]
    fn merged_keys_keep_the_line_they_were_written_on() {
        let text = "[scenes.a]\nx = 1\n[scenes.a.t]\np = 1\n[scenes.b]\ninherits = \"a\"\nt.q = 2\n";
        let s = scenes(text);
        let all = resolve_all(&s).unwrap();
        let mut lines = BTreeMap::new();
        key_lines(&all, "scenes", text, &mut lines);
        assert_eq!(lines.get("scenes.b.x"), Some(&2));
        assert_eq!(lines.get("scenes.b.t.p"), Some(&4));
        assert_eq!(lines.get("scenes.b.t.q"), Some(&7));
    }
}

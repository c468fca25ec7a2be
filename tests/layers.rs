//! The library's folders are layers and its dependencies point one way: this test reads every
//! `crate::…` and `super::…` path in `src/` (use lines, and paths written inline), resolves each
//! to the module file it names, and checks that
//! - a module uses only modules of its own layer or of a layer below it (`LAYERS`, bottom first);
//! - there is no cycle between module files (a → b → … → a), inside a layer either;
//! - the library never names the binary's `cli`.
//!
//! It is a parser of the few path shapes this code base writes, not of all Rust: a path hidden in
//! a macro string would be missed, which is why the shapes it does see are tested below too.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Bottom first: a module may use its own layer and those before it.
const LAYERS: [&str; 6] = ["dem", "scene", "lab_test", "io", "studies", "app"];

/// Every `.rs` file under `src/` as its module path (`lab_test/loading.rs` → `lab_test::loading`,
/// `studies/gap/mod.rs` → `studies::gap`), with its text.
fn modules(root: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(root).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if parts.last().is_some_and(|l| l == "mod") {
                    parts.pop();
                }
                out.insert(parts.join("::"), std::fs::read_to_string(&p).unwrap());
            }
        }
    }
    out
}

/// Removes `//` comments (doc comments too: an intra-doc link is not a dependency) and string
/// literals' contents.
fn code_only(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let mut in_str = false;
        let mut prev = ' ';
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            if !in_str && c == '/' && chars.peek() == Some(&'/') {
                break;
            }
            if c == '"' && prev != '\\' {
                in_str = !in_str;
                out.push(c);
            } else if !in_str {
                out.push(c);
            }
            prev = c;
        }
        out.push('\n');
    }
    out
}

/// Expands `a::{b, c::{d, e}}`-shaped text (the part after `crate::`) into its paths.
fn expand(text: &str) -> Vec<Vec<String>> {
    let text = text.trim();
    if let Some(inner) = text.strip_prefix('{').and_then(|t| t.strip_suffix('}')) {
        let mut items = Vec::new();
        let (mut depth, mut cur) = (0, String::new());
        for c in inner.chars() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if c == ',' && depth == 0 {
                items.push(std::mem::take(&mut cur));
            } else {
                cur.push(c);
            }
        }
        items.push(cur);
        return items
            .iter()
            .filter(|i| !i.trim().is_empty())
            .flat_map(|i| expand(i))
            .collect();
    }
    match text.split_once("::") {
        Some((head, rest)) => expand(rest)
            .into_iter()
            .map(|mut p| {
                p.insert(0, head.trim().to_string());
                p
            })
            .collect(),
        None => vec![vec![text
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_string()]],
    }
}

/// The path texts following `prefix` in `code`: a brace group taken whole, else identifiers and
/// `::` up to the first other character.
fn paths_after(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut from = 0;
    while let Some(k) = code[from..].find(prefix) {
        let start = from + k;
        let before = start.checked_sub(1).map(|i| bytes[i] as char);
        from = start + prefix.len();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let mut end = from;
        let mut depth = 0;
        while end < bytes.len() {
            let c = bytes[end] as char;
            match c {
                '{' => depth += 1,
                '}' if depth > 0 => depth -= 1,
                _ if depth > 0 => {}
                c if c.is_alphanumeric() || c == '_' || c == ':' => {}
                _ => break,
            }
            end += 1;
            if depth == 0 && c == '}' {
                break;
            }
        }
        out.push(code[from..end].trim_end_matches(':').to_string());
    }
    out
}

/// The module files `module` depends on: every path resolved to the longest module it names.
fn dependencies(module: &str, text: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    let code = code_only(text);
    let parent: Vec<&str> = module.split("::").collect();
    let mut deps = BTreeSet::new();
    let mut resolve = |segments: Vec<String>| {
        let mut best = None;
        for n in 1..=segments.len() {
            let cand = segments[..n].join("::");
            if known.contains(&cand) {
                best = Some(cand);
            }
        }
        if let Some(b) = best {
            if b != module && !module.starts_with(&format!("{b}::")) {
                deps.insert(b);
            }
        }
    };
    for p in paths_after(&code, "crate::") {
        for segs in expand(&p) {
            resolve(segs);
        }
    }
    // `super::` names the parent of the module file (`use super::*` is an inline test module's
    // glob of its own file, not a dependency).
    let base: Vec<String> = parent[..parent.len() - 1]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for p in paths_after(&code, "super::") {
        if p.trim() == "*" {
            continue;
        }
        for segs in expand(&p) {
            let mut full = base.clone();
            full.extend(segs);
            resolve(full);
        }
    }
    deps
}

fn layer_of(module: &str) -> Option<usize> {
    let top = module.split("::").next()?;
    LAYERS.iter().position(|l| *l == top)
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&src);
    let known: BTreeSet<String> = mods.keys().cloned().collect();
    mods.iter()
        .filter(|(m, _)| *m != "main" && !m.starts_with("cli") && *m != "lib")
        .map(|(m, t)| (m.clone(), dependencies(m, t, &known)))
        .collect()
}

#[test]
fn the_parser_reads_the_shapes_the_code_writes() {
    let known: BTreeSet<String> = ["dem", "dem::bonds", "dem::particles", "io", "io::plot"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let text = "use crate::dem::{bonds::CrackKind, particles};\n\
                // crate::io::plot in a comment\n\
                let s = \"crate::io::plot\";\n\
                let f = crate::io::plot::err(x);\n";
    let deps = dependencies("lab_test::x", text, &known);
    let want: BTreeSet<String> = ["dem::bonds", "dem::particles", "io::plot"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(deps, want);
    let deps = dependencies("io::x", "use super::plot::{a, b};", &known);
    assert_eq!(deps, ["io::plot".to_string()].into_iter().collect());
}

#[test]
fn every_module_belongs_to_a_layer_and_uses_only_its_own_or_lower_ones() {
    let g = graph();
    let mut bad = Vec::new();
    for (m, deps) in &g {
        let Some(lm) = layer_of(m) else {
            bad.push(format!("{m}: not in a layer ({LAYERS:?})"));
            continue;
        };
        for d in deps {
            if d.starts_with("cli") {
                bad.push(format!("{m} → {d}: the library names the binary"));
            }
            match layer_of(d) {
                Some(ld) if ld <= lm => {}
                _ => bad.push(format!("{m} → {d}: points up")),
            }
        }
    }
    assert!(bad.is_empty(), "layer violations:\n{}", bad.join("\n"));
}

#[test]
fn there_are_no_import_cycles_between_module_files() {
    let g = graph();
    // Depth-first search with colours; a grey node reached again closes a cycle.
    fn visit<'a>(
        m: &'a str,
        g: &'a BTreeMap<String, BTreeSet<String>>,
        colour: &mut BTreeMap<&'a str, u8>,
        stack: &mut Vec<&'a str>,
        cycles: &mut Vec<String>,
    ) {
        colour.insert(m, 1);
        stack.push(m);
        for d in g.get(m).into_iter().flatten() {
            match colour.get(d.as_str()).copied().unwrap_or(0) {
                0 => visit(d, g, colour, stack, cycles),
                1 => {
                    let from = stack.iter().position(|s| s == d).unwrap();
                    cycles.push(format!("{} → {d}", stack[from..].join(" → ")));
                }
                _ => {}
            }
        }
        stack.pop();
        colour.insert(m, 2);
    }
    let mut colour = BTreeMap::new();
    let mut cycles = Vec::new();
    for m in g.keys() {
        if colour.get(m.as_str()).copied().unwrap_or(0) == 0 {
            visit(m, &g, &mut colour, &mut Vec::new(), &mut cycles);
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

/// The library's errors are typed (thiserror), each naming what failed and where; `anyhow`,
/// which erases the type, is for the binary's `cli` alone.
#[test]
fn anyhow_is_only_in_the_binary() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let users: Vec<String> = modules(&src)
        .into_iter()
        .filter(|(m, t)| *m != "main" && !m.starts_with("cli") && code_only(t).contains("anyhow"))
        .map(|(m, _)| m)
        .collect();
    assert!(users.is_empty(), "library modules using anyhow: {users:?}");
}

//! The house rules of the source tree, checked on the code itself: every `crate::…`, `super::…` and
//! child-relative path in `src/` and `systems/` is resolved to the file that defines the item (through
//! `pub use` re-exports), and
//! - no two files depend on each other, directly or through others (no import cycle);
//! - the top-level folders depend one way, on folders of a lower layer only (see [`LAYERS`]);
//! - `crate::systems` is used only by `schedule` and `app` (and the benches, outside the crate).
//!
//! Comments (doc links included), string literals and inline `#[cfg(test)]` modules are ignored.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom up. A module may use its own folder and folders of lower layers only.
const LAYERS: &[&[&str]] = &[
    &["util", "error"],
    &["config", "io"],
    &["eye"],
    &["dynamics", "aperture", "spectral", "camera"],
    &["psf"],
    &["glare"],
    &["systems"],
    &["schedule"],
    &["export"],
    &["app"],
];

/// One module: its path below the crate root and its source with comments and strings blanked.
struct Module {
    path: Vec<String>,
    file: PathBuf,
    code: String,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file: `src/a/b.rs` → [a, b], `src/a/mod.rs` → [a], `systems/x.rs` → [systems, x].
fn module_path(file: &Path) -> Option<Vec<String>> {
    let rel = file.strip_prefix(root()).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    match parts[0].as_str() {
        "src" => {
            parts.remove(0);
        }
        "systems" => {}
        _ => return None,
    }
    let last = parts.pop().unwrap();
    match last.as_str() {
        "lib.rs" | "main.rs" if parts.is_empty() => return None,
        "mod.rs" => {}
        name => parts.push(name.trim_end_matches(".rs").to_string()),
    }
    Some(parts)
}

/// The source with comments, string and char literals replaced by spaces (so paths in them do not count).
fn strip(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == '/' && b.get(i + 1) == Some(&'/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if b[i] == '/' && b.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                i += if b[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push(' ');
        } else if b[i] == '\'' && b.get(i + 2) == Some(&'\'') {
            i += 3;
            out.push(' ');
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    out
}

/// The code without its inline `#[cfg(test)] mod … { … }` blocks: their `super` is the module itself, and
/// what tests use is not a dependency of the library.
fn without_test_modules(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(k) = rest.find("#[cfg(test)]") {
        let after = rest[k + "#[cfg(test)]".len()..].trim_start();
        if !after.starts_with("mod ") {
            out.push_str(&rest[..k + 1]);
            rest = &rest[k + 1..];
            continue;
        }
        out.push_str(&rest[..k]);
        let open = k + rest[k..].find('{').unwrap();
        let mut depth = 0;
        let mut end = rest.len();
        for (i, ch) in rest[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// Expands a use tree (`a::{b, c::{d, e}}`, `a::*`, `a as b`) into its paths.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let prefix = tree[..open].trim_end_matches("::").trim();
        let inner = &tree[open + 1..tree.rfind('}').unwrap()];
        let (mut depth, mut start, mut items) = (0, 0, Vec::new());
        for (k, ch) in inner.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(&inner[start..k]);
                    start = k + 1;
                }
                _ => {}
            }
        }
        items.push(&inner[start..]);
        items
            .into_iter()
            .filter(|s| !s.trim().is_empty())
            .flat_map(expand)
            .map(|p| {
                if prefix.is_empty() {
                    p
                } else if p == "self" {
                    prefix.to_string()
                } else {
                    format!("{prefix}::{p}")
                }
            })
            .collect()
    } else {
        vec![tree.split(" as ").next().unwrap().trim().to_string()]
    }
}

/// The `use` statements of a module: (is `pub`, path) for each leaf.
fn uses(code: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = find_word(rest, "use") {
        let before = rest[..k].trim_end();
        let public = before.ends_with("pub") || before.ends_with("pub(crate)");
        let end = k + rest[k..].find(';').unwrap();
        for p in expand(&rest[k + 3..end]) {
            out.push((public, p));
        }
        rest = &rest[end + 1..];
    }
    out
}

/// The first `word` in `text` that stands alone (not part of a longer identifier).
fn find_word(text: &str, word: &str) -> Option<usize> {
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut from = 0;
    while let Some(k) = text[from..].find(word) {
        let at = from + k;
        let before = text[..at].chars().next_back();
        let after = text[at + word.len()..].chars().next();
        if !before.is_some_and(is_ident) && !after.is_some_and(is_ident) {
            return Some(at);
        }
        from = at + word.len();
    }
    None
}

/// Paths written inline in code: `crate::a::b` and `super::a` (outside `use` statements too).
fn inline_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    for head in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(k) = code[from..].find(head) {
            let at = from + k;
            let tail: String = code[at..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            out.push(tail.trim_end_matches(':').to_string());
            from = at + head.len();
        }
    }
    out
}

struct Crate {
    modules: Vec<Module>,
    by_path: BTreeMap<Vec<String>, usize>,
}

impl Crate {
    fn load() -> Self {
        let mut files = Vec::new();
        rust_files(&root().join("src"), &mut files);
        rust_files(&root().join("systems"), &mut files);
        let modules: Vec<Module> = files
            .into_iter()
            .filter_map(|f| {
                let path = module_path(&f)?;
                let code = without_test_modules(&strip(&std::fs::read_to_string(&f).unwrap()));
                Some(Module {
                    path,
                    file: f,
                    code,
                })
            })
            .collect();
        let by_path = modules
            .iter()
            .enumerate()
            .map(|(i, m)| (m.path.clone(), i))
            .collect();
        Self { modules, by_path }
    }

    /// `path` (as written in module `from`) as segments from the crate root.
    fn absolute(&self, from: &[String], path: &str) -> Option<Vec<String>> {
        let segs: Vec<&str> = path.split("::").collect();
        let (mut base, mut rest) = match segs[0] {
            "crate" => (Vec::new(), &segs[1..]),
            "self" => (from.to_vec(), &segs[1..]),
            // Each leading `super` pops one level below.
            "super" => (from.to_vec(), &segs[..]),
            child => {
                // A path relative to the module: only its child modules count.
                let mut p = from.to_vec();
                p.push(child.to_string());
                if !self.by_path.contains_key(&p) {
                    return None;
                }
                (from.to_vec(), &segs[..])
            }
        };
        while rest.first() == Some(&"super") {
            base.pop();
            rest = &rest[1..];
        }
        base.extend(rest.iter().map(|s| s.to_string()));
        Some(base)
    }

    /// The longest prefix of `path` that is a module, and what follows it.
    fn longest_module<'p>(&self, path: &'p [String]) -> Option<(usize, &'p [String])> {
        (0..=path.len())
            .rev()
            .find_map(|k| self.by_path.get(&path[..k]).map(|&m| (m, &path[k..])))
    }

    /// The module whose file defines the item at `path`, following `pub use` re-exports; where none
    /// defines or re-exports it, the longest module prefix of the path.
    fn defining(&self, path: &[String], depth: usize) -> Option<usize> {
        self.find(path, depth)
            .or_else(|| self.longest_module(path).map(|(m, _)| m))
    }

    /// The module that defines (or is) the item at `path`, or `None` where no module on the way defines
    /// or re-exports it.
    fn find(&self, path: &[String], depth: usize) -> Option<usize> {
        let (module, rest) = self.longest_module(path)?;
        let m = &self.modules[module];
        let Some(name) = rest.first() else {
            return Some(module);
        };
        if defines(&m.code, name) {
            return Some(module);
        }
        if depth > 8 {
            return None;
        }
        for (_, target) in uses(&m.code).into_iter().filter(|(public, _)| *public) {
            let Some(mut abs) = self.absolute(&m.path, &target) else {
                continue;
            };
            match abs.last().map(String::as_str) {
                Some(last) if last == name.as_str() => return self.defining(&abs, depth + 1),
                Some("*") => {
                    abs.pop();
                    abs.push(name.clone());
                    if let Some(found) = self.find(&abs, depth + 1) {
                        return Some(found);
                    }
                }
                _ => {}
            }
        }
        None
    }

    /// File-level edges: module → modules whose items it uses.
    fn edges(&self) -> Vec<BTreeSet<usize>> {
        self.modules
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let paths = uses(&m.code)
                    .into_iter()
                    .map(|(_, p)| p)
                    .chain(inline_paths(&m.code));
                paths
                    .filter_map(|p| self.absolute(&m.path, &p))
                    .filter_map(|abs| self.defining(&abs, 0))
                    .filter(|&j| j != i)
                    .collect()
            })
            .collect()
    }

    fn name(&self, i: usize) -> String {
        let m = &self.modules[i];
        m.file.strip_prefix(root()).unwrap().display().to_string()
    }
}

/// Whether `code` defines an item called `name` at any level.
fn defines(code: &str, name: &str) -> bool {
    [
        "struct", "enum", "fn", "const", "static", "type", "trait", "mod",
    ]
    .iter()
    .any(|kw| {
        let pattern = format!("{kw} {name}");
        let mut from = 0;
        while let Some(k) = code[from..].find(&pattern) {
            let end = from + k + pattern.len();
            let after = code[end..].chars().next();
            if !after.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                return true;
            }
            from = end;
        }
        false
    })
}

fn layer(group: &str) -> usize {
    LAYERS
        .iter()
        .position(|l| l.contains(&group))
        .unwrap_or_else(|| panic!("folder {group} is in no layer of LAYERS"))
}

#[test]
fn no_file_depends_on_itself_through_others() {
    let krate = Crate::load();
    let edges = krate.edges();
    // Depth-first search with colours; a grey node reached again closes a cycle.
    let n = krate.modules.len();
    let mut colour = vec![0u8; n];
    let mut stack: Vec<usize> = Vec::new();
    let mut cycles = Vec::new();
    fn visit(
        i: usize,
        edges: &[BTreeSet<usize>],
        colour: &mut [u8],
        stack: &mut Vec<usize>,
        cycles: &mut Vec<Vec<usize>>,
    ) {
        colour[i] = 1;
        stack.push(i);
        for &j in &edges[i] {
            if colour[j] == 1 {
                let from = stack.iter().position(|&s| s == j).unwrap();
                cycles.push(stack[from..].to_vec());
            } else if colour[j] == 0 {
                visit(j, edges, colour, stack, cycles);
            }
        }
        stack.pop();
        colour[i] = 2;
    }
    for i in 0..n {
        if colour[i] == 0 {
            visit(i, &edges, &mut colour, &mut stack, &mut cycles);
        }
    }
    let described: Vec<String> = cycles
        .iter()
        .map(|c| {
            c.iter()
                .chain(c.first())
                .map(|&i| krate.name(i))
                .collect::<Vec<_>>()
                .join(" -> ")
        })
        .collect();
    assert!(
        described.is_empty(),
        "import cycles:\n{}",
        described.join("\n")
    );
    // The check sees the crate: it found the modules and the uses between them.
    assert!(n > 40, "only {n} modules found");
    assert!(edges.iter().map(BTreeSet::len).sum::<usize>() > 150);
}

#[test]
fn folders_depend_on_lower_layers_only() {
    let krate = Crate::load();
    let edges = krate.edges();
    let group = |i: usize| krate.modules[i].path[0].clone();
    let mut wrong = BTreeSet::new();
    let mut seen = BTreeSet::new();
    for (i, targets) in edges.iter().enumerate() {
        for &j in targets {
            let (a, b) = (group(i), group(j));
            if a == b {
                continue;
            }
            seen.insert((a.clone(), b.clone()));
            let allowed = layer(&b) < layer(&a);
            let systems_ok = b != "systems" || matches!(a.as_str(), "schedule" | "app");
            if !allowed || !systems_ok {
                wrong.insert(format!("{} -> {}", krate.name(i), krate.name(j)));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "dependencies against the layers (util/error → config/io → eye → stages → systems → schedule → \
         export → app):\n{}",
        wrong.into_iter().collect::<Vec<_>>().join("\n")
    );
    // Known edges, so that the check cannot pass by finding nothing.
    for (a, b) in [
        ("systems", "eye"),
        ("export", "schedule"),
        ("app", "export"),
        ("psf", "spectral"),
    ] {
        assert!(
            seen.contains(&(a.to_string(), b.to_string())),
            "expected a use of {b} in {a}"
        );
    }
}

#[test]
fn the_checker_sees_a_cycle_and_a_backward_use() {
    // The parser on a made-up pair of modules: a → b through a use tree, b → a through an inline path.
    let a = strip("use crate::b::{Thing, other::More}; // crate::c::Ignored\nfn f() {}");
    let b = strip("fn g() { let _ = crate::a::f(); let s = \"crate::d::InString\"; }");
    let ua: Vec<String> = uses(&a).into_iter().map(|(_, p)| p).collect();
    assert_eq!(ua, ["crate::b::Thing", "crate::b::other::More"]);
    assert_eq!(inline_paths(&b), ["crate::a::f"]);
    assert!(inline_paths(&a).iter().all(|p| !p.contains("Ignored")));
    let kept = without_test_modules(
        "fn a() {}\n#[cfg(test)]\nmod tests {\n    use super::*;\n    fn b() { {} }\n}\nfn c() {}",
    );
    assert_eq!(kept.replace(char::is_whitespace, ""), "fna(){}fnc(){}");
    assert_eq!(layer("app"), LAYERS.len() - 1);
    assert!(layer("eye") < layer("glare"));
}

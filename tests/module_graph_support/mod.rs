//! The module graph of a crate, read from its sources, and the two rules `tests/module_graph.rs`
//! checks on it: no import cycle, no import up a layer.
//!
//! - A module of the graph is a module one level below the crate root (`pipeline`,
//!   `recording`) and, inside a module with children, each child (`recording::c3d`): cycles
//!   between siblings of a folder count as much as cycles between folders.
//! - An edge is a `use` or a `crate::`/`super::` path anywhere in the code (not in comments or
//!   strings), followed through re-exports (`pub use` and imports the parent module holds) to
//!   the module that defines the name. Re-exports of the crate root count as the module they
//!   re-export, so `crate::ChainConfig` is an edge to `chain`.
//! - A folder's own file (`recording/mod.rs`) is its interface: its edges to its children, and
//!   its children's uses of what it defines itself, are not edges between siblings.
//! - Test code is left out: items under `#[cfg(test)]` (the `mod tests` of each file) and
//!   `tests.rs` files. So are the crate root (`lib.rs`, which only declares and re-exports) and
//!   the binaries beside a library (`main.rs`, `src/bin/`), which use it by its crate name.

pub mod scan;

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

use scan::{Anchor, RawPath};

/// Where an edge is written.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Site {
    pub file: String,
    pub line: u32,
}

impl fmt::Display for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file, self.line)
    }
}

/// Module graph: for each module, the modules it imports and where.
#[derive(Debug, Default)]
pub struct Graph {
    pub edges: BTreeMap<String, BTreeMap<String, Vec<Site>>>,
}

impl Graph {
    fn add(&mut self, from: String, to: String, site: Site) {
        self.edges
            .entry(from)
            .or_default()
            .entry(to)
            .or_default()
            .push(site);
    }

    fn sites(&self, from: &str, to: &str) -> &[Site] {
        &self.edges[from][to]
    }
}

#[derive(Debug, Default)]
struct Module {
    children: BTreeSet<String>,
    /// Names `use` brings into the module at module level.
    imports: BTreeMap<String, RawPath>,
}

/// One crate's modules (test code left out) and every path they write.
#[derive(Debug, Default)]
pub struct ModuleTree {
    modules: BTreeMap<Vec<String>, Module>,
    references: Vec<(RawPath, Site)>,
    /// Modules declared without a file.
    pub missing_files: Vec<String>,
}

impl ModuleTree {
    /// Reads the tree from `root` (`src/lib.rs`) through `read`, which gives a file's text;
    /// sites are named `display_prefix` + the path below `root`'s folder.
    pub fn load(root: &Path, display_prefix: &str, read: &dyn Fn(&Path) -> Option<String>) -> Self {
        let src_dir = root.parent().expect("a crate root inside a folder");
        let mut tree = ModuleTree::default();
        tree.modules.insert(Vec::new(), Module::default());
        let mut files = vec![(root.to_path_buf(), Vec::new(), src_dir.to_path_buf())];
        while let Some((file, path, child_dir)) = files.pop() {
            let display = format!(
                "{display_prefix}{}",
                file.strip_prefix(src_dir).unwrap_or(&file).display()
            );
            let Some(text) = read(&file) else {
                tree.missing_files
                    .push(format!("{display} (module {})", path.join("::")));
                continue;
            };
            let items = scan::scan(&scan::tokenize(&text), &path);
            for inline in &items.inline_modules {
                tree.declare(inline);
            }
            for declared in &items.file_modules {
                let name = declared.last().expect("a declared module has a name");
                if name == "tests" {
                    continue;
                }
                tree.declare(declared);
                let mut dir = child_dir.clone();
                dir.extend(&declared[path.len()..declared.len() - 1]);
                // `name.rs` with its children in `name/`, or `name/mod.rs`.
                let children_dir = dir.join(name);
                let flat = dir.join(format!("{name}.rs"));
                let file = if read(&flat).is_some() {
                    flat
                } else {
                    children_dir.join("mod.rs")
                };
                files.push((file, declared.clone(), children_dir));
            }
            for used in items.uses {
                let site = Site {
                    file: display.clone(),
                    line: used.line,
                };
                if let (true, Some(name)) = (used.module_level, &used.name) {
                    let scope = tree.modules.entry(used.path.scope.clone()).or_default();
                    scope.imports.insert(name.clone(), used.path.clone());
                }
                tree.references.push((used.path, site));
            }
            for (path, line) in items.paths {
                let site = Site {
                    file: display.clone(),
                    line,
                };
                tree.references.push((path, site));
            }
        }
        tree
    }

    fn declare(&mut self, path: &[String]) {
        let (name, parent) = path.split_last().expect("a declared module has a name");
        self.modules
            .entry(parent.to_vec())
            .or_default()
            .children
            .insert(name.clone());
        self.modules.entry(path.to_vec()).or_default();
    }

    /// Every module below the root, written `a::b`.
    pub fn all_modules(&self) -> BTreeSet<String> {
        self.modules
            .keys()
            .filter(|path| !path.is_empty())
            .map(|path| path.join("::"))
            .collect()
    }

    /// The modules one level below the root.
    pub fn top_level(&self) -> BTreeSet<String> {
        self.modules[&Vec::new()].children.clone()
    }

    fn is_child(&self, parent: &[String], name: &str) -> bool {
        self.modules
            .get(parent)
            .is_some_and(|m| m.children.contains(name))
    }

    /// The path from the crate root, or `None` for a path into another crate.
    fn absolute(&self, path: &RawPath, depth: usize) -> Option<Vec<String>> {
        let scope = &path.scope;
        let mut start = match path.anchor {
            Anchor::Crate => Vec::new(),
            Anchor::SelfModule => scope.clone(),
            Anchor::Super(n) => scope.get(..scope.len().checked_sub(n)?)?.to_vec(),
            Anchor::Relative => {
                let first = path.segments.first()?;
                if self.is_child(scope, first) {
                    scope.clone()
                } else {
                    let import = self.modules.get(scope)?.imports.get(first)?;
                    if depth > 16 || import == path {
                        return None;
                    }
                    let mut target = self.absolute(import, depth + 1)?;
                    target.extend(path.segments[1..].iter().cloned());
                    return Some(target);
                }
            }
        };
        start.extend(path.segments.iter().cloned());
        Some(start)
    }

    /// The module that defines what `path` names, following re-exports.
    fn defining_module(&self, path: &[String], depth: usize) -> Vec<String> {
        let mut module = Vec::new();
        for (k, segment) in path.iter().enumerate() {
            if self.is_child(&module, segment) {
                module.push(segment.clone());
                continue;
            }
            let import = self
                .modules
                .get(&module)
                .and_then(|m| m.imports.get(segment));
            if let Some(import) = import.filter(|_| depth < 16) {
                if let Some(mut target) = self.absolute(import, 0) {
                    target.extend(path[k + 1..].iter().cloned());
                    return self.defining_module(&target, depth + 1);
                }
            }
            break;
        }
        module
    }

    /// The graph of the top-level modules and the graph of siblings inside each folder
    /// (nodes named `folder::child`).
    pub fn graphs(&self) -> (Graph, Graph) {
        let (mut top, mut inner) = (Graph::default(), Graph::default());
        for (path, site) in &self.references {
            let from = &path.scope;
            let Some(target) = self.absolute(path, 0) else {
                continue;
            };
            let to = self.defining_module(&target, 0);
            if let (Some(a), Some(b)) = (from.first(), to.first()) {
                if a != b {
                    top.add(a.clone(), b.clone(), site.clone());
                } else if from.len() >= 2 && to.len() >= 2 && from[1] != to[1] {
                    inner.add(from[..2].join("::"), to[..2].join("::"), site.clone());
                }
            }
        }
        for graph in [&mut top, &mut inner] {
            for sites in graph.edges.values_mut().flat_map(|e| e.values_mut()) {
                sites.sort();
                sites.dedup();
            }
        }
        (top, inner)
    }
}

/// Longest list of cycles reported for one graph: past it, fixing the first ones comes first.
const MAX_CYCLES: usize = 100;

/// Every elementary cycle of `graph` (up to [`MAX_CYCLES`]), each starting at its smallest node.
pub fn cycles(graph: &Graph) -> Vec<Vec<String>> {
    fn walk<'g>(
        graph: &'g Graph,
        start: &str,
        path: &mut Vec<&'g str>,
        found: &mut Vec<Vec<String>>,
    ) {
        let last = *path.last().expect("the walk starts at a node");
        for next in graph.edges.get(last).into_iter().flat_map(|e| e.keys()) {
            if found.len() >= MAX_CYCLES {
                return;
            }
            if next == start {
                found.push(path.iter().map(|s| (*s).to_owned()).collect());
            } else if next.as_str() > start && !path.contains(&next.as_str()) {
                path.push(next);
                walk(graph, start, path, found);
                path.pop();
            }
        }
    }
    let mut found = Vec::new();
    for start in graph.edges.keys() {
        walk(graph, start, &mut vec![start], &mut found);
    }
    found
}

/// `site (N more: a, b, ...)`: where an edge is written, all of it if short.
fn sites_text(sites: &[Site]) -> String {
    const SHOWN: usize = 6;
    let mut text = sites[0].to_string();
    if sites.len() > 1 {
        let more: Vec<String> = sites[1..].iter().take(SHOWN).map(Site::to_string).collect();
        let rest = sites.len() - 1 - more.len();
        text += &format!(" ({} more: {}", sites.len() - 1, more.join(", "));
        text += if rest > 0 { ", ...)" } else { ")" };
    }
    text
}

/// One message per cycle of `graph`, naming each edge and where it is written.
pub fn cycle_messages(krate: &str, graph: &Graph) -> Vec<String> {
    cycles(graph)
        .iter()
        .map(|cycle| {
            let mut text = format!(
                "{krate}: import cycle {} -> {}",
                cycle.join(" -> "),
                cycle[0]
            );
            for (k, from) in cycle.iter().enumerate() {
                let to = &cycle[(k + 1) % cycle.len()];
                text += &format!(
                    "\n      {from} -> {to} at {}",
                    sites_text(graph.sites(from, to))
                );
            }
            text
        })
        .collect()
}

/// The layers of a crate's top-level modules, bottom first: a module may import its own layer
/// and the layers below.
pub fn layer_messages(
    krate: &str,
    graph: &Graph,
    modules: &BTreeSet<String>,
    layers: &[&[&str]],
) -> Vec<String> {
    let mut messages = Vec::new();
    let mut layer_of = BTreeMap::new();
    for (k, layer) in layers.iter().enumerate() {
        for &module in *layer {
            if layer_of.insert(module, k).is_some() {
                messages.push(format!("{krate}: the layer table names `{module}` twice"));
            }
            if !modules.contains(module) {
                messages.push(format!(
                    "{krate}: the layer table names `{module}`, which is no top-level module"
                ));
            }
        }
    }
    for module in modules {
        if !layer_of.contains_key(module.as_str()) {
            messages.push(format!(
                "{krate}: top-level module `{module}` is in no layer of the table"
            ));
        }
    }
    for (from, targets) in &graph.edges {
        for (to, sites) in targets {
            let (Some(&low), Some(&high)) =
                (layer_of.get(from.as_str()), layer_of.get(to.as_str()))
            else {
                continue;
            };
            if high > low {
                let all: Vec<String> = sites.iter().map(Site::to_string).collect();
                messages.push(format!(
                    "{krate}: upward import {from} (layer {}) -> {to} (layer {}) at {}",
                    low + 1,
                    high + 1,
                    all.join(", ")
                ));
            }
        }
    }
    messages
}

/// The workspace crates (from `names`) that a Cargo.toml lists in any of its dependency tables,
/// each with its line.
pub fn workspace_dependencies(manifest: &str, names: &BTreeSet<String>) -> Vec<(String, u32)> {
    let mut found = Vec::new();
    let mut in_dependencies = false;
    for (k, raw) in manifest.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(header) = line.strip_prefix('[') {
            let header = header.trim_end_matches(']');
            let table = header
                .rsplit('.')
                .find(|part| part.ends_with("dependencies"));
            in_dependencies = table.is_some();
            // `[dependencies.name]`
            if let Some(name) = header.rsplit('.').next().filter(|n| names.contains(*n)) {
                if header.contains("dependencies.") {
                    found.push((name.to_owned(), k as u32 + 1));
                }
            }
            continue;
        }
        if in_dependencies {
            let key = line
                .split(['=', '.'])
                .next()
                .unwrap_or("")
                .trim()
                .trim_matches('"');
            if names.contains(key) {
                found.push((key.to_owned(), k as u32 + 1));
            }
        }
    }
    found
}

/// A workspace member under `crates/`: its package name and folder.
pub struct Member {
    pub name: String,
    pub dir: PathBuf,
}

/// Every folder of `crates/` with a Cargo.toml, by package name.
pub fn members(crates_dir: &Path) -> Vec<Member> {
    let mut members: Vec<Member> = std::fs::read_dir(crates_dir)
        .expect("the crates folder")
        .flatten()
        .map(|entry| entry.path())
        .filter_map(|dir| {
            let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).ok()?;
            let name = manifest
                .lines()
                .find_map(|l| l.trim().strip_prefix("name"))?
                .trim_start_matches([' ', '='])
                .trim()
                .trim_matches('"')
                .to_owned();
            Some(Member { name, dir })
        })
        .collect();
    members.sort_by(|a, b| a.name.cmp(&b.name));
    members
}

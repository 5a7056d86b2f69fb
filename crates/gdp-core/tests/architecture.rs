//! ARCHITECTURE.md's module table holds: every top-level module of gdp-core has a row, imports
//! (`crate::…` paths anywhere outside comments and test code) only what its row allows, and no
//! source file of gdp-core, gdp-cli or gdp-viewer reaches itself again through what it imports.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Shared by every module, as ARCHITECTURE.md says.
const SHARED: [&str; 2] = ["error", "atomic"];

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file's code: comments removed, cut where its test module starts.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .take_while(|l| l.trim() != "#[cfg(test)]")
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `.rs` file under `dir`, less the modules declared test-only (`#[cfg(test)] mod x;`).
fn source_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
        for entry in entries {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let test_only: BTreeSet<PathBuf> = out
        .iter()
        .flat_map(|f| {
            let text = std::fs::read_to_string(f).expect("readable");
            let lines: Vec<&str> = text.lines().map(str::trim).collect();
            let dir = f.parent().expect("in a folder").to_path_buf();
            lines
                .windows(2)
                .filter(|w| {
                    w[0] == "#[cfg(test)]" && w[1].starts_with("mod ") && w[1].ends_with(';')
                })
                .map(|w| dir.join(format!("{}.rs", &w[1][4..w[1].len() - 1])))
                .collect::<Vec<_>>()
        })
        .collect();
    out.retain(|f| !test_only.contains(f));
    out.sort();
    out
}

/// `::`-joined paths starting at `crate` or `super` in `code`, e.g. `crate::nn::panels::max_rows`.
fn paths(code: &str, roots: &[&str]) -> Vec<Vec<String>> {
    let bytes = code.as_bytes();
    let is_ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut out = Vec::new();
    for root in roots {
        let needle = format!("{root}::");
        let mut from = 0;
        while let Some(at) = code[from..].find(&needle) {
            let start = from + at;
            from = start + needle.len();
            if start > 0 && (is_ident(bytes[start - 1]) || bytes[start - 1] == b':') {
                continue;
            }
            let mut end = start;
            while end < bytes.len() && (is_ident(bytes[end]) || bytes[end] == b':') {
                end += 1;
            }
            out.push(
                code[start..end]
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect(),
            );
        }
    }
    out
}

/// The module folder a file's `super::` and child names resolve in: its own folder for `mod.rs`,
/// `lib.rs` and `main.rs`, else a folder named after it.
fn module_dir(file: &Path) -> PathBuf {
    let name = file.file_stem().expect("a name").to_string_lossy();
    let parent = file.parent().expect("in a folder");
    if ["mod", "lib", "main"].contains(&name.as_ref()) {
        parent.to_path_buf()
    } else {
        parent.join(name.as_ref())
    }
}

/// The deepest file a module path names from `dir` (`a::b::Thing` → `dir/a/b.rs`), if any.
fn file_of(mut dir: PathBuf, path: &[String]) -> Option<PathBuf> {
    let mut found = None;
    for part in path {
        let (flat, nested) = (
            dir.join(format!("{part}.rs")),
            dir.join(part).join("mod.rs"),
        );
        found = Some(if flat.exists() {
            flat
        } else if nested.exists() {
            nested
        } else {
            break;
        });
        dir = dir.join(part);
    }
    found
}

/// Which files each file imports: through `crate::`, `super::`, and a parent module's own children.
fn file_graph(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let files = source_files(src);
    files
        .iter()
        .map(|file| {
            let text = code(file);
            let own = module_dir(file);
            let mut deps = BTreeSet::new();
            for path in paths(&text, &["crate", "super"]) {
                let (mut dir, mut rest) = match path[0].as_str() {
                    "crate" => (src.to_path_buf(), &path[1..]),
                    _ => (own.parent().expect("in a folder").to_path_buf(), &path[1..]),
                };
                while rest.first().is_some_and(|p| p == "super") {
                    dir = dir.parent().expect("inside the crate").to_path_buf();
                    rest = &rest[1..];
                }
                deps.extend(file_of(dir, rest));
            }
            if own.is_dir() {
                for child in files
                    .iter()
                    .filter(|f| module_dir(f).parent() == Some(own.as_path()))
                {
                    let stem = child
                        .file_stem()
                        .expect("a name")
                        .to_string_lossy()
                        .to_string();
                    let name = if stem == "mod" {
                        child
                            .parent()
                            .and_then(Path::file_name)
                            .expect("a folder")
                            .to_string_lossy()
                            .to_string()
                    } else {
                        stem
                    };
                    let used = paths(&text, &[name.as_str()]).iter().any(|p| p.len() > 1)
                        || text.contains(&format!("use {name}::"));
                    if used {
                        deps.insert(child.clone());
                    }
                }
            }
            deps.remove(file);
            (file.clone(), deps)
        })
        .collect()
}

/// Each circle of imports, as the files along it.
fn circles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<String> {
    let mut out = BTreeSet::new();
    for start in graph.keys() {
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        let mut seen = BTreeSet::new();
        while let Some((node, trail)) = stack.pop() {
            for dep in graph.get(&node).into_iter().flatten() {
                if dep == start {
                    let mut names: Vec<String> =
                        trail.iter().map(|p| p.display().to_string()).collect();
                    let first = names
                        .iter()
                        .enumerate()
                        .min_by_key(|(_, n)| n.to_string())
                        .map_or(0, |(i, _)| i);
                    names.rotate_left(first);
                    out.insert(names.join(" -> "));
                } else if seen.insert(dep.clone()) {
                    let mut next = trail.clone();
                    next.push(dep.clone());
                    stack.push((dep.clone(), next));
                }
            }
        }
    }
    out.into_iter().collect()
}

/// {module: modules it may import} from ARCHITECTURE.md's "may import" table (gdp-core rows).
fn allowed_imports() -> BTreeMap<String, BTreeSet<String>> {
    let text =
        std::fs::read_to_string(workspace().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let start = text.find("| crate / module |").expect("the module table");
    let mut out = BTreeMap::new();
    for row in text[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
    {
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        let modules: Vec<String> = cells[0]
            .split('`')
            .skip(1)
            .step_by(2)
            .filter_map(|m| {
                m.strip_prefix("gdp-core::")
                    .or(Some(m))
                    .filter(|m| !m.starts_with("gdp-"))
            })
            .map(String::from)
            .collect();
        let may: BTreeSet<String> = if cells[2] == "—" {
            BTreeSet::new()
        } else {
            cells[2]
                .split(',')
                .filter_map(|c| c.split_whitespace().next())
                .filter(|w| w.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
                .map(String::from)
                .collect()
        };
        for m in modules {
            out.insert(m, may.clone());
        }
    }
    out
}

fn core_modules(src: &Path) -> Vec<String> {
    code(&src.join("lib.rs"))
        .lines()
        .filter_map(|l| {
            l.trim()
                .strip_prefix("pub mod ")
                .and_then(|m| m.strip_suffix(';'))
        })
        .map(String::from)
        .collect()
}

#[test]
fn every_module_has_a_row_and_imports_only_what_it_allows() {
    let src = workspace().join("crates/gdp-core/src");
    let allowed = allowed_imports();
    let modules = core_modules(&src);
    assert!(
        modules.len() >= 15,
        "read {} modules from lib.rs",
        modules.len()
    );
    let unlisted: Vec<&String> = modules
        .iter()
        .filter(|m| !allowed.contains_key(*m) && !SHARED.contains(&m.as_str()))
        .collect();
    assert!(
        unlisted.is_empty(),
        "modules without a row in ARCHITECTURE.md: {unlisted:?}"
    );
    let mut wrong = Vec::new();
    for file in source_files(&src) {
        let rel = file.strip_prefix(&src).expect("under src").to_path_buf();
        let module = rel
            .components()
            .next()
            .expect("a name")
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        let Some(may) = allowed.get(&module) else {
            continue;
        };
        for path in paths(&code(&file), &["crate"]) {
            let Some(target) = path.get(1) else { continue };
            let ok = target == &module
                || !modules.contains(target)
                || SHARED.contains(&target.as_str())
                || may.contains(target);
            if !ok {
                wrong.push(format!(
                    "{}: crate::{}",
                    rel.display(),
                    path[1..].join("::")
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports ARCHITECTURE.md's table does not allow:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn no_file_reaches_itself_through_its_imports() {
    for krate in ["gdp-core", "gdp-cli", "gdp-viewer"] {
        let src = workspace().join("crates").join(krate).join("src");
        let graph: BTreeMap<PathBuf, BTreeSet<PathBuf>> = file_graph(&src)
            .into_iter()
            .map(|(f, deps)| {
                let rel = |p: &PathBuf| p.strip_prefix(&src).expect("under src").to_path_buf();
                (rel(&f), deps.iter().map(rel).collect())
            })
            .collect();
        let found = circles(&graph);
        assert!(
            found.is_empty(),
            "{krate}: import circles\n{}",
            found.join("\n")
        );
    }
}

#[test]
fn the_graph_reader_resolves_crate_super_and_child_paths() {
    let dir = gdp_core::testing::Scratch::new("architecture");
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(
        dir.join("a/mod.rs"),
        "pub mod x;\npub mod y;\npub use x::X;\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("a/x.rs"),
        "use super::y::f; // crate::b in a comment\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("a/y.rs"),
        "fn g() { crate::b::h() }\n#[cfg(test)]\nmod tests { use crate::a::x; }\n",
    )
    .unwrap();
    std::fs::write(dir.join("b.rs"), "fn h() { crate::a::x::X }\n").unwrap();
    let graph = file_graph(&dir);
    let deps = |f: &str| {
        graph[&dir.join(f)]
            .iter()
            .map(|p| p.strip_prefix(&dir).unwrap().display().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(deps("a/x.rs"), ["a/y.rs"]);
    assert_eq!(
        deps("a/y.rs"),
        ["b.rs"],
        "test code and comments are not imports"
    );
    assert_eq!(deps("a/mod.rs"), ["a/x.rs"]);
    assert_eq!(deps("b.rs"), ["a/x.rs"]);
    let found = circles(&graph);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(
        found[0].contains("a/x.rs") && found[0].contains("a/y.rs") && found[0].contains("b.rs")
    );
}

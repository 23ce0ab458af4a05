//! The shape of the source tree, checked (README, "The pipeline"): modules import only modules
//! that stand earlier in the pipeline, only `mission` and `cli` see the YAML DSL, no two files
//! import each other, no file is longer than 600 lines, `mod.rs` files hold no logic, and the
//! library's errors are types, not strings.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::common::at;

/// The pipeline order of the top-level modules: each may import only those before it.
const ORDER: [&str; 23] = [
    "settings",
    "robot",
    "dsl",
    "platform",
    "segment",
    "observe",
    "collision",
    "mission",
    "perceive",
    "graph",
    "search",
    "refine",
    "ik",
    "plan",
    "dispatch",
    "sim",
    "piper",
    "verify",
    "read",
    "report",
    "pipeline",
    "bench",
    "cli",
];

/// Every `.rs` file under `src/`, with its text stripped of comments.
fn sources() -> Vec<(PathBuf, String, usize)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("src is readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&at("src"), &mut files);
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("readable");
            let lines = text.lines().count();
            let code: Vec<&str> = text
                .lines()
                .map(|l| l.split("//").next().unwrap_or(""))
                .collect();
            (path, code.join("\n"), lines)
        })
        .collect()
}

/// The top-level module a file belongs to (`src/search/sweep.rs` → `search`).
fn module_of(path: &Path) -> String {
    let rel = path.strip_prefix(at("src")).expect("under src");
    let first = rel.components().next().expect("a component");
    first
        .as_os_str()
        .to_string_lossy()
        .trim_end_matches(".rs")
        .to_owned()
}

/// The top-level modules a file names as `crate::<module>`.
fn imports(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices("crate::") {
        let name: String = code[i + 7..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

#[test]
fn every_module_imports_only_modules_earlier_in_the_pipeline() {
    let rank: BTreeMap<&str, usize> = ORDER.iter().enumerate().map(|(i, m)| (*m, i)).collect();
    let mut wrong = Vec::new();
    for (path, code, _) in sources() {
        let module = module_of(&path);
        let Some(&own) = rank.get(module.as_str()) else {
            assert!(
                ["lib", "main"].contains(&module.as_str()),
                "{} is in no pipeline stage: add `{module}` to ORDER",
                path.display()
            );
            continue;
        };
        for import in imports(&code) {
            match rank.get(import.as_str()) {
                Some(&theirs) if theirs > own => {
                    wrong.push(format!("{} imports `{import}`", path.display()));
                }
                Some(_) => {}
                None => wrong.push(format!("{}: unknown module `{import}`", path.display())),
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the pipeline:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn only_mission_and_cli_see_the_dsl() {
    let leaks: Vec<String> = sources()
        .into_iter()
        .filter(|(path, code, _)| {
            !["dsl", "mission", "cli"].contains(&module_of(path).as_str())
                && imports(code).contains("dsl")
        })
        .map(|(path, _, _)| path.display().to_string())
        .collect();
    assert!(leaks.is_empty(), "the DSL leaks into: {leaks:?}");
}

#[test]
fn no_two_files_import_each_other() {
    // Within a folder, `use super::<file>::` (or `<file>::` from mod.rs) names a sibling file.
    let mut edges = BTreeSet::new();
    for (path, code, _) in sources() {
        let dir = path.parent().expect("a folder").to_owned();
        let stem = path
            .file_stem()
            .expect("a name")
            .to_string_lossy()
            .into_owned();
        if stem == "mod" {
            continue; // mod.rs only declares and re-exports its children
        }
        for (i, _) in code.match_indices("super::") {
            let name: String = code[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if dir.join(format!("{name}.rs")).exists()
                && code[i + 7 + name.len()..].starts_with("::")
            {
                edges.insert((dir.join(&stem), dir.join(&name)));
            }
        }
    }
    let cycles: Vec<String> = edges
        .iter()
        .filter(|(a, b)| a < b && edges.contains(&(b.clone(), a.clone())))
        .map(|(a, b)| format!("{} ↔ {}", a.display(), b.display()))
        .collect();
    assert!(cycles.is_empty(), "two-file import cycles: {cycles:?}");
}

#[test]
fn no_file_is_longer_than_600_lines() {
    let long: Vec<String> = sources()
        .into_iter()
        .filter(|(_, _, lines)| *lines > 600)
        .map(|(path, _, lines)| format!("{} ({lines} lines)", path.display()))
        .collect();
    assert!(long.is_empty(), "split these: {long:?}");
}

#[test]
fn mod_files_only_declare_and_re_export() {
    let mut logic = Vec::new();
    for (path, code, _) in sources() {
        if path.file_name().is_none_or(|n| n != "mod.rs") {
            continue;
        }
        let mut in_use = false;
        for line in code.lines().map(str::trim).filter(|l| !l.is_empty()) {
            let declares = line.starts_with("mod ") || line.starts_with("pub mod ");
            if in_use || line.starts_with("pub use ") || line.starts_with("use ") {
                in_use = !line.ends_with(';');
            } else if !declares && !line.starts_with("#[") {
                logic.push(format!("{}: {line}", path.display()));
            }
        }
    }
    assert!(logic.is_empty(), "logic in mod.rs:\n{}", logic.join("\n"));
}

#[test]
fn library_errors_are_types_not_strings() {
    let stringly: Vec<String> = sources()
        .into_iter()
        .filter(|(_, code, _)| {
            code.replace(char::is_whitespace, "")
                .split("Result<")
                .skip(1)
                .any(result_error_is_string)
        })
        .map(|(path, _, _)| path.display().to_string())
        .collect();
    assert!(stringly.is_empty(), "Result<_, String> in: {stringly:?}");
}

/// Whether the text after `Result<` closes with `, String>` at its own nesting level.
fn result_error_is_string(rest: &str) -> bool {
    let mut depth = 0usize;
    for (i, c) in rest.char_indices() {
        match c {
            '<' | '(' | '[' => depth += 1,
            '>' | ')' | ']' if depth == 0 => return false,
            '>' | ')' | ']' => depth -= 1,
            ',' if depth == 0 => return rest[i + 1..].starts_with("String>"),
            _ => {}
        }
    }
    false
}

//! The reference docs name files that exist: every repository path that README, ARCHITECTURE,
//! DEVELOPERS, CONTRIBUTING, BENCHMARKS, RELIABILITY and `docs/*.md` quote in backticks (or
//! link to) is a file or folder of the working tree, so a renamed or removed file cannot leave
//! a doc pointing at nothing. CHANGELOG.md is history and may name files that are gone.

use std::path::{Path, PathBuf};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Top-level folders of the repository: a quoted path starting with one of these is a
/// repository path (others, such as `~/.local/share/imulab`, are not checked).
const TOP_LEVEL: &[&str] = &[
    "core/",
    "app/",
    "web/",
    "tests/",
    "benches/",
    "scripts/",
    "docs/",
    "firmware/",
    "assets/",
    ".ci/",
];

/// Paths the build or a run makes, absent from a fresh clone.
const GENERATED: &[&str] = &["web/dist", "core/fuzz/artifacts", "core/fuzz/target"];

/// The docs checked: the reference docs at the root and every `docs/*.md`.
fn docs(root: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = [
        "README.md",
        "ARCHITECTURE.md",
        "DEVELOPERS.md",
        "CONTRIBUTING.md",
        "BENCHMARKS.md",
        "RELIABILITY.md",
    ]
    .iter()
    .map(|name| root.join(name))
    .collect();
    let entries = std::fs::read_dir(root.join("docs")).expect("docs/ is readable");
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "md") {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// The quoted path with what follows a path taken off: trailing punctuation, a `::item` or a
/// `:line` suffix, a `#anchor`.
fn trim(token: &str) -> &str {
    let token = token.split("::").next().unwrap_or(token);
    let token = token.split('#').next().unwrap_or(token);
    let token = token.trim_end_matches(|c: char| ",.;)".contains(c));
    match token.rsplit_once(':') {
        Some((path, line)) if !line.is_empty() && line.chars().all(|c| c.is_ascii_digit()) => path,
        _ => token,
    }
}

/// Whether `path` (relative to the root) exists; `dir/**` asks for the folder `dir`,
/// `dir/prefix*` for an entry of `dir` whose name starts with `prefix`.
fn exists(root: &Path, path: &str) -> bool {
    if let Some(dir) = path.strip_suffix("/**") {
        return root.join(dir).is_dir();
    }
    let Some(glob) = path.strip_suffix('*') else {
        return root.join(path).exists();
    };
    let (dir, prefix) = glob.rsplit_once('/').unwrap_or(("", glob));
    std::fs::read_dir(root.join(dir)).is_ok_and(|entries| {
        entries
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(prefix))
    })
}

/// A placeholder or pattern rather than a path (`core/src/filter/NAME.rs`,
/// `core/fuzz/corpus/<target>/`, `benches/fusion/{a,b}.py`).
fn is_placeholder(path: &str) -> bool {
    path.chars().any(|c| "<>{}$|…=".contains(c))
        || path.contains("NAME")
        || path.contains("FILE")
        || path.contains('*') && !path.ends_with('*')
}

/// Every repository path `text` quotes in backticks, and every relative link target (resolved
/// against `doc_dir`, relative to the root).
fn quoted_paths(text: &str, doc_dir: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (k, span) in text.split('`').enumerate() {
        if k % 2 == 1 && !span.chars().any(char::is_whitespace) {
            let path = trim(span);
            if TOP_LEVEL.iter().any(|top| path.starts_with(top)) && !is_placeholder(path) {
                out.push(path.trim_end_matches('/').to_owned());
            }
        }
    }
    for piece in text.split("](").skip(1) {
        let target = piece.split(')').next().unwrap_or("");
        let target = trim(target);
        if target.is_empty()
            || target.contains("://")
            || target.starts_with("mailto:")
            || target.contains(char::is_whitespace)
            || is_placeholder(target)
        {
            continue;
        }
        let joined = if doc_dir.is_empty() {
            target.to_owned()
        } else {
            format!("{doc_dir}/{target}")
        };
        out.push(normalise(&joined));
    }
    out
}

/// `a/b/../c` → `a/c`, `./a` → `a`.
fn normalise(path: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            _ => parts.push(part),
        }
    }
    parts.join("/")
}

#[test]
fn every_path_the_docs_quote_exists() {
    let root = workspace_root();
    let mut missing = Vec::new();
    let mut checked = 0;
    for doc in docs(&root) {
        let text = std::fs::read_to_string(&doc).expect("a doc is readable");
        let rel = doc.strip_prefix(&root).unwrap_or(&doc);
        let doc_dir = rel
            .parent()
            .map(|p| p.to_string_lossy().replace('\\', "/"))
            .unwrap_or_default();
        for path in quoted_paths(&text, &doc_dir) {
            if GENERATED.iter().any(|g| path.starts_with(g)) {
                continue;
            }
            checked += 1;
            if !exists(&root, &path) {
                missing.push(format!("{}: {path}", rel.display()));
            }
        }
    }
    assert!(
        checked > 100,
        "only {checked} paths found: is the parsing broken?"
    );
    assert!(
        missing.is_empty(),
        "paths named in the docs that do not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn quoted_paths_are_read_as_the_docs_write_them() {
    let text = "See `core/src/lib.rs`, `core/src/filter/mod.rs::FILTERS`, `app/src/app.rs:12`, \
        `cargo test -p x`, `core/src/filter/NAME.rs`, `core/fuzz/corpus/x/seed_*` and \
        [the guide](../README.md#top), [web](https://example.org/a).";
    assert_eq!(
        quoted_paths(text, "docs"),
        [
            "core/src/lib.rs",
            "core/src/filter/mod.rs",
            "app/src/app.rs",
            "core/fuzz/corpus/x/seed_*",
            "README.md",
        ]
    );
}

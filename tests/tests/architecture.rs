//! The dependency rule of ARCHITECTURE.md, checked: core ← app ← web, and `imulab_core` has no
//! UI, windowing, browser or rendering crate in its dependency tree on any target, and uses no
//! clock, filesystem or thread; and the rooms of the app crate: the CLI is native-only, nothing
//! but the binary reaches into it, and its subcommand modules do not import each other.

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The names of every package in `package`'s normal (non-dev, non-build) dependency tree for
/// `target` (`None` = the host).
fn dependency_names(package: &str, target: Option<&str>) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let mut command = Command::new(cargo);
    command
        .current_dir(workspace_root())
        .args([
            "tree", "--locked", "-p", package, "-e", "normal", "--prefix", "none",
        ])
        .args(["--format", "{p}"]);
    if let Some(target) = target {
        command.args(["--target", target]);
    }
    let output = command.output();
    let output = match output {
        Ok(output) if output.status.success() => output,
        Ok(output) => panic!(
            "cargo tree failed: {}",
            String::from_utf8_lossy(&output.stderr)
        ),
        Err(error) => panic!("cannot run cargo tree: {error}"),
    };
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| line.split_whitespace().next())
        .map(str::to_owned)
        .collect()
}

const FORBIDDEN_IN_CORE: &[&str] = &[
    "egui",
    "eframe",
    "egui_glow",
    "egui-winit",
    "winit",
    "glow",
    "glam",
    "wgpu",
    "web-sys",
    "js-sys",
    "wasm-bindgen",
    "rfd",
    "imulab_app",
    "imulab_web",
];

#[test]
fn core_has_no_ui_or_platform_dependencies_on_any_target() {
    for target in [None, Some("wasm32-unknown-unknown")] {
        let names = dependency_names("imulab_core", target);
        assert!(names.iter().any(|n| n == "nalgebra"), "core uses nalgebra");
        for forbidden in FORBIDDEN_IN_CORE {
            assert!(
                !names.iter().any(|n| n == forbidden),
                "imulab_core depends on {forbidden} (target {target:?}): {names:?}"
            );
        }
    }
}

#[test]
fn app_depends_on_core_and_not_on_web() {
    let names = dependency_names("imulab_app", None);
    assert!(names.iter().any(|n| n == "imulab_core"));
    assert!(!names.iter().any(|n| n == "imulab_web"));
}

#[test]
fn web_depends_on_app() {
    let names = dependency_names("imulab_web", Some("wasm32-unknown-unknown"));
    assert!(names.iter().any(|n| n == "imulab_app"));
    assert!(names.iter().any(|n| n == "imulab_core"));
}

fn rust_sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn core_uses_no_clock_filesystem_or_threads() {
    let mut sources = Vec::new();
    rust_sources(&workspace_root().join("core").join("src"), &mut sources);
    assert!(!sources.is_empty());
    let forbidden = [
        "std::fs",
        "std::time::Instant",
        "SystemTime",
        "std::thread",
        "std::net",
        "std::process",
        "std::env",
    ];
    for path in sources {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        for word in forbidden {
            assert!(
                !text.contains(word),
                "{} uses {word}: core is pure maths and data",
                path.display()
            );
        }
    }
}

#[test]
fn unsafe_code_only_in_the_gl_module() {
    // glow's OpenGL calls are `unsafe fn`; the workspace lint is `deny`, every crate root but the
    // app's forbids `unsafe`, and within the app only `render/gl.rs` may use it.
    let root = workspace_root();
    let mut sources = Vec::new();
    for dir in ["core", "app", "web", "tests"] {
        rust_sources(&root.join(dir).join("src"), &mut sources);
    }
    let allowed = root.join("app").join("src").join("render").join("gl.rs");
    for path in sources {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let uses_unsafe = text
            .lines()
            .filter(|line| !line.trim_start().starts_with("//"))
            .any(|line| line.contains("unsafe {") || line.contains("unsafe fn"));
        if uses_unsafe {
            assert_eq!(path, allowed, "{} uses unsafe", path.display());
        }
    }
    for crate_root in [
        "core/src/lib.rs",
        "web/src/lib.rs",
        "web/src/bin/serve.rs",
        "tests/src/lib.rs",
        "app/src/main.rs",
    ] {
        let text = std::fs::read_to_string(root.join(crate_root)).unwrap_or_default();
        assert!(
            text.contains("#![forbid(unsafe_code)]"),
            "{crate_root} forbids unsafe"
        );
    }
}

/// The source files of `dir` (recursively), each with its code lines: comment lines dropped,
/// so that docs may name a module without depending on it.
fn code_lines(dir: &Path) -> Vec<(PathBuf, Vec<String>)> {
    let mut sources = Vec::new();
    rust_sources(dir, &mut sources);
    sources.sort();
    sources
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let lines = text
                .lines()
                .filter(|line| !line.trim_start().starts_with("//"))
                .map(str::to_owned)
                .collect();
            (path, lines)
        })
        .collect()
}

/// The first path segment of `s` (`fuse` in `fuse::run(…)`; empty for `*`).
fn first_segment(s: &str) -> &str {
    s.trim_start()
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .next()
        .unwrap_or("")
}

/// The names `line` uses right after `prefix`: `crate::cli::fuse` gives `fuse`,
/// `use super::{common, stream::FileStream}` gives `common` and `stream`.
fn names_after<'a>(line: &'a str, prefix: &str) -> Vec<&'a str> {
    let mut names = Vec::new();
    for (at, _) in line.match_indices(prefix) {
        let rest = &line[at + prefix.len()..];
        match rest.strip_prefix('{') {
            Some(group) => {
                let group = group.split('}').next().unwrap_or("");
                names.extend(group.split(',').map(first_segment));
            }
            None => names.push(first_segment(rest)),
        }
    }
    names
}

fn app_src() -> PathBuf {
    workspace_root().join("app").join("src")
}

#[test]
fn the_cli_is_native_only() {
    // Every `mod cli` is gated off the browser build: the CLI uses clap, files and threads.
    let mut declarations = 0;
    for (path, lines) in code_lines(&app_src()) {
        for (k, line) in lines.iter().enumerate() {
            let t = line.trim();
            if t == "mod cli;" || t == "pub mod cli;" || t.starts_with("pub(crate) mod cli;") {
                declarations += 1;
                let gated = lines[..k]
                    .iter()
                    .rev()
                    .take_while(|l| l.trim().starts_with("#["))
                    .any(|l| l.contains("#[cfg(not(target_arch = \"wasm32\"))]"));
                assert!(
                    gated,
                    "{}: `{t}` must be gated with #[cfg(not(target_arch = \"wasm32\"))]",
                    path.display()
                );
            }
        }
    }
    assert_eq!(declarations, 1, "the app declares its cli module once");
}

#[test]
fn only_main_uses_the_cli() {
    // The CLI sits on top of the app's rooms; nothing in them (least of all `app/`, the GUI's
    // state) reaches back into it. `cli/` itself and the binary's `main.rs` may.
    let src = app_src();
    let cli_dir = src.join("cli");
    let main = src.join("main.rs");
    let mut checked_app_dir = false;
    for (path, lines) in code_lines(&src) {
        if path.starts_with(&cli_dir) || path == main {
            continue;
        }
        checked_app_dir |= path.starts_with(src.join("app"));
        let code = lines.join("\n");
        for prefix in ["crate::", "imulab_app::", "super::"] {
            assert!(
                !names_after(&code, prefix).contains(&"cli"),
                "{} uses `{prefix}cli`: only cli/ and main.rs may",
                path.display()
            );
        }
    }
    assert!(checked_app_dir, "app/src/app/ is among the files checked");
}

/// The modules of `cli/` that every subcommand may use.
const CLI_SHARED: &[&str] = &["common", "stream"];

#[test]
fn cli_subcommands_do_not_import_each_other() {
    // cli/mod.rs has the clap definitions and dispatches; each subcommand module uses the
    // shared modules (CLI_SHARED) and never another subcommand, nor mod.rs. The shared modules
    // use no subcommand either.
    let cli_dir = app_src().join("cli");
    let files = code_lines(&cli_dir);
    let modules: Vec<String> = files
        .iter()
        .filter_map(|(path, _)| path.file_stem()?.to_str().map(str::to_owned))
        .filter(|name| name != "mod")
        .collect();
    assert!(
        modules.len() > CLI_SHARED.len() + 5,
        "cli/ has a module per subcommand: {modules:?}"
    );
    for shared in CLI_SHARED {
        assert!(
            modules.iter().any(|m| m == shared),
            "cli/{shared}.rs exists"
        );
    }
    for (path, lines) in &files {
        let own = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        if own == "mod" {
            continue;
        }
        let code = lines.join("\n");
        for prefix in ["crate::cli::", "imulab_app::cli::", "super::"] {
            for name in names_after(&code, prefix) {
                // `super::*` (a test module of the file itself) names nothing.
                let allowed = name.is_empty() || name == own || CLI_SHARED.contains(&name);
                assert!(
                    allowed,
                    "cli/{own}.rs uses `{prefix}{name}`: a subcommand module uses only \
                     {CLI_SHARED:?}, never another subcommand nor cli/mod.rs"
                );
            }
        }
    }
}

/// Most lines a source file of a crate's `src/` may have: a file that grows past it holds
/// several concerns and is split (the tests, under `tests/`, are not counted).
const MAX_SOURCE_LINES: usize = 800;

#[test]
fn no_source_file_is_longer_than_800_lines() {
    let root = workspace_root();
    let mut files = Vec::new();
    for dir in ["core/src", "app/src", "web/src"] {
        rust_sources(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "found {} sources", files.len());
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).ok()?.lines().count();
            (lines > MAX_SOURCE_LINES).then(|| format!("{} ({lines} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_SOURCE_LINES} lines: {long:?}");
}

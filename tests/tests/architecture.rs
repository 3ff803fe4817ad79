//! The dependency rule of ARCHITECTURE.md, checked: core ← app ← web, and `imulab_core` has no
//! UI, windowing, browser or rendering crate in its dependency tree on any target, and uses no
//! clock, filesystem or thread.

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

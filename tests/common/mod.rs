//! What the end-to-end tests share: where the checkout is and the cell's executables.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// The checkout's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The release executable `throwcell-<name>`, the cell's binaries built once per test
/// process (cargo test builds only the test harnesses of other packages).
pub fn bin(name: &str) -> PathBuf {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    let dir = BUILT.get_or_init(|| {
        let status = Command::new(env!("CARGO"))
            .args(["build", "--release", "--quiet", "--workspace", "--bins"])
            .current_dir(root())
            .status()
            .expect("cargo runs");
        assert!(status.success(), "building the cell's processes failed");
        std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| root().join("target"))
            .join("release")
    });
    dir.join(format!("throwcell-{name}"))
}

/// Held by a test for its whole run when it must not share the machine with another test's
/// cell: real-time runs, and runs that load the machine on purpose.
#[allow(dead_code)] // not every test binary has such tests
pub fn alone() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Launches `--scenario scenario --parts parts` on the shipped cell into `run`, checks that it
/// completed (exit 0) and returns its `summary.json`.
#[allow(dead_code)] // not every test binary launches a scenario of parts
pub fn launch_parts(scenario: &str, parts: u64, run: &std::path::Path) -> serde_json::Value {
    let out = Command::new(bin("launch"))
        .args(["--scenario", scenario, "--parts", &parts.to_string(), "--config"])
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(run)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(run.join("summary.json")).unwrap_or_default();
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{summary}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(summary["scenario"], scenario);
    summary
}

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

/// The pids of a run's processes (`pids.json` of its directory).
#[allow(dead_code)] // not every test binary looks at a run's processes
pub fn pids(dir: &std::path::Path) -> Vec<i32> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("pids.json")).unwrap()).unwrap();
    v.as_object()
        .unwrap()
        .values()
        .map(|p| p.as_i64().unwrap() as i32)
        .collect()
}

/// Whether process `pid` runs (a zombie does not).
#[allow(dead_code)]
pub fn alive(pid: i32) -> bool {
    std::path::Path::new(&format!("/proc/{pid}")).exists()
        && std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "))
}

/// Checks that `summary.json` accounts for each of `parts` parts once: none lost, the fates
/// adding up to the parts.
#[allow(dead_code)]
pub fn assert_one_fate_each(summary: &serde_json::Value, parts: u64) {
    let counts = &summary["parts"];
    assert_eq!(counts["total"], parts);
    assert_eq!(counts["lost"], 0, "every part has a fate: {counts}");
    let fates: u64 = ["placed", "misplaced", "dropped", "rejected", "recirculated"]
        .iter()
        .map(|f| counts[f].as_u64().unwrap())
        .sum();
    assert_eq!(fates, parts, "each part is counted once: {counts}");
}

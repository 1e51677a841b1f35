//! What the end-to-end tests share: where the checkout is and the cell's executables.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;
use throwcell_rundir::summary::Summary;
use throwcell_rundir::RunDir;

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
/// completed (exit 0) and returns its summary.
#[allow(dead_code)] // not every test binary launches a scenario of parts
pub fn launch_parts(scenario: &str, parts: u64, run: &std::path::Path) -> Summary {
    let out = Command::new(bin("launch"))
        .args(["--scenario", scenario, "--parts", &parts.to_string(), "--config"])
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(run)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = summary(run);
    assert_eq!(summary.scenario, scenario);
    summary
}

/// The summary of the run in `run`.
#[allow(dead_code)]
pub fn summary(run: &std::path::Path) -> Summary {
    RunDir::new(run).read_summary().unwrap()
}

/// The pids of a run's processes (`pids.json` of its directory).
#[allow(dead_code)] // not every test binary looks at a run's processes
pub fn pids(dir: &std::path::Path) -> Vec<i32> {
    let pids = RunDir::new(dir).read_pids().unwrap();
    pids.values().map(|&p| p as i32).collect()
}

/// Whether process `pid` runs (a zombie does not).
#[allow(dead_code)]
pub fn alive(pid: i32) -> bool {
    std::path::Path::new(&format!("/proc/{pid}")).exists()
        && std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "))
}

/// Checks that the summary accounts for each of `parts` parts once: none lost, the fates
/// adding up to the parts.
#[allow(dead_code)]
pub fn assert_one_fate_each(summary: &Summary, parts: u64) {
    let c = &summary.parts;
    assert_eq!(c.total, parts);
    assert_eq!(c.lost, 0, "every part has a fate: {c:?}");
    let fates = c.placed + c.misplaced + c.dropped + c.rejected + c.recirculated;
    assert_eq!(fates, parts, "each part is counted once: {c:?}");
}

/// Waits (at most 60 s) until `done` says yes, polling what the run directory holds.
#[allow(dead_code)]
pub fn wait_until(what: &str, done: impl Fn() -> bool) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !done() {
        assert!(std::time::Instant::now() < deadline, "{what}: not after 60 s");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// The records in `run`'s `outcomes.jsonl` so far.
#[allow(dead_code)]
pub fn records(run: &std::path::Path) -> usize {
    std::fs::read_to_string(RunDir::new(run).outcomes())
        .unwrap_or_default()
        .lines()
        .count()
}

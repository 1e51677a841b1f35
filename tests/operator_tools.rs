//! End to end, the operator's tools on real processes and a real bus: a recorded run is
//! reported (valid SVG and PNG with the expected series); replaying its camera frames and throw
//! starts into a fresh vision process gives the recorded outcome bit for bit; echo, hz and
//! topics see a running cell; unknown topics are refused with the list of valid ones.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;

use common::{bin, root};

/// One cell at a time: on a 2-core machine a second, spinning cell would starve the processes
/// of the first (newest-wins topics keep 8 samples), and the replay compares exact bytes.
fn one_cell_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn config() -> PathBuf {
    root().join("ops/cell.toml")
}

/// A run of two recorded throws, made once for the tests that read it. On the 1 kHz wall clock,
/// so that its vision process took every camera frame (in lock-step the cell runs some ten
/// times faster, and a process that falls 8 frames behind loses the oldest).
fn recorded_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let _one = one_cell_at_a_time();
        let dir = std::env::temp_dir().join(format!("throwcell-ops-recorded-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = Command::new(bin("launch"))
            .args([
                "--goal",
                "0",
                "0.4",
                "50",
                "0",
                "--throws",
                "2",
                "--seed",
                "5",
                "--record",
                "--realtime",
            ])
            .arg("--config")
            .arg(config())
            .arg("--run-dir")
            .arg(&dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        dir
    })
}

fn records(path: &Path) -> (usize, Vec<Vec<u8>>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"TCRECORD", "{}", path.display());
    let size = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let body = &bytes[160..];
    (size, body.chunks_exact(8 + size).map(|r| r[8..].to_vec()).collect())
}

#[test]
fn the_report_renders_a_recorded_run() {
    let run = recorded_run();
    let out = Command::new(bin("report")).arg("--run-dir").arg(run).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let report = run.join("report");
    let index = std::fs::read_to_string(report.join("index.html")).unwrap();
    for name in [
        "throw-1-arm",
        "throw-1-scene",
        "throw-2-arm",
        "throw-2-scene",
        "errors",
        "successive",
    ] {
        assert!(index.contains(&format!("{name}.svg")), "index shows {name}");
        let svg = std::fs::read_to_string(report.join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}.svg is SVG"
        );
        assert!(svg.matches("<polyline").count() >= 2, "{name}.svg draws lines");
        let png = std::fs::read(report.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png is PNG");
    }
    let arm = std::fs::read_to_string(report.join("throw-1-arm.svg")).unwrap();
    for series in [
        "θ [rad]",
        "dθ/dt [rad/s]",
        "τ [N·m]",
        "N [N]",
        "M_A [N·m]",
        "M_B [N·m]",
        "min N",
    ] {
        assert!(arm.contains(series), "the arm figure shows {series}");
    }
    assert!(
        index.contains("<table>") && index.contains("nest 0"),
        "the summary table"
    );
}

#[test]
fn replaying_a_flight_into_a_fresh_vision_gives_the_recorded_outcome() {
    let run = recorded_run();
    let _one = one_cell_at_a_time();
    let cell = format!("replay-{}", std::process::id());
    let out = run.with_file_name(format!("throwcell-ops-replayed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let common = |c: &mut Command| {
        c.arg("--cell")
            .arg(&cell)
            .arg("--config")
            .arg(config())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
    };
    let mut vision = Command::new(bin("vision"));
    common(&mut vision);
    let mut vision = vision.spawn().unwrap();
    let mut recorder = Command::new(bin("record"));
    common(&mut recorder);
    let mut recorder = recorder
        .arg("--out")
        .arg(&out)
        .args(["--topic", "throw/outcome"])
        .spawn()
        .unwrap();
    let replay = Command::new(bin("replay"))
        .arg(run)
        .args([
            "--cell",
            &cell,
            "--topic",
            "camera/markers",
            "--topic",
            "throw/started",
            "--speed",
            "0.5",
        ])
        .output()
        .unwrap();
    let outcome_file = out.join("throw_outcome.rec");
    let deadline = Instant::now() + Duration::from_secs(20);
    while std::fs::metadata(&outcome_file).map_or(0, |m| m.len()) < 160 + 2 * (8 + 88) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    stop(&mut recorder);
    stop(&mut vision);
    let _ = throwcell_bus::remove_cell_files(&cell);
    assert!(replay.status.success(), "{}", String::from_utf8_lossy(&replay.stderr));
    let (size, replayed) = records(&outcome_file);
    let (_, recorded) = records(&run.join("recording/throw_outcome.rec"));
    assert_eq!(size, 88);
    assert_eq!(recorded.len(), 2);
    let frames = |r: &[Vec<u8>]| {
        r.iter()
            .map(|o| u32::from_le_bytes(o[72..76].try_into().unwrap()))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        replayed,
        recorded,
        "the replayed outcomes are the recorded ones, byte for byte (frames {:?} against {:?})",
        frames(&replayed),
        frames(&recorded)
    );
    let _ = std::fs::remove_dir_all(&out);
}

fn stop(child: &mut Child) {
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let deadline = Instant::now() + Duration::from_secs(5);
    while child.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn echo_hz_and_topics_see_a_running_cell() {
    let _one = one_cell_at_a_time();
    let dir = std::env::temp_dir().join(format!("throwcell-ops-live-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut launcher = Command::new(bin("launch"))
        .args(["--goal", "0", "0.4", "50", "0", "--throws", "1000"])
        .arg("--config")
        .arg(config())
        .arg("--run-dir")
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::read_to_string(dir.join("outcomes.jsonl"))
        .unwrap_or_default()
        .is_empty()
    {
        if Instant::now() > deadline {
            stop(&mut launcher);
            panic!("the run never got going");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let tool = |name: &str, args: &[&str]| {
        Command::new(bin(name))
            .args(args)
            .arg("--run-dir")
            .arg(&dir)
            .output()
            .unwrap()
    };
    let echo = tool("echo", &["arm/state", "--json", "--count", "3", "--timeout", "10"]);
    let hz = tool("hz", &["arm/state", "--duration", "1.5"]);
    let text = tool("echo", &["throw/outcome", "--count", "1", "--timeout", "20"]);
    let topics = tool("topics", &["--json"]);
    let unknown = tool("hz", &["arm/stat"]);
    stop(&mut launcher);
    let _ = std::fs::remove_dir_all(&dir);

    assert!(echo.status.success(), "{}", String::from_utf8_lossy(&echo.stderr));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&echo.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    assert!(lines.iter().all(|l| l["theta"].is_f64() && l["header"]["seq"].is_u64()));
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("z: [") && text.contains("status: 0"), "{text}");
    let hz = String::from_utf8_lossy(&hz.stdout);
    assert!(hz.contains("average rate:") && hz.contains("cell clock: "), "{hz}");
    let topics: Vec<serde_json::Value> = String::from_utf8_lossy(&topics.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(topics.len(), 11);
    let state = topics.iter().find(|t| t["topic"] == "arm/state").unwrap();
    assert_eq!(state["publishers"][0]["node"], "sim", "{state}");
    assert!(
        state["subscribers"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s["node"] == "servo"),
        "{state}"
    );
    assert_eq!(unknown.status.code(), Some(2));
    let message = String::from_utf8_lossy(&unknown.stderr);
    assert!(
        message.contains("arm/stat") && message.contains("camera/markers"),
        "{message}"
    );
}

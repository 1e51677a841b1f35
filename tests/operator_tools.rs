//! End to end, the operator's tools on real processes and a real bus: a recorded run is an
//! MCAP file any MCAP reader can read (a channel per topic, every sample's raw bytes); it is
//! reported (valid SVG and PNG with the expected series); replaying its camera frames and throw
//! starts into a fresh vision process gives the recorded outcome bit for bit; echo, hz and
//! topics see a running cell; unknown topics and absurd numbers are refused (exit code 2,
//! naming the argument).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use throwcell_bus::registry::TOPIC_NAMES;
use throwcell_bus::topics::{ArmCommand, ArmState, CameraMarkers, FrameAck, RecordAck, ThrowOutcome};
use throwcell_bus::{RawSample, Topic};
use throwcell_rundir::RunDir;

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
    static RUN: OnceLock<tempfile::TempDir> = OnceLock::new();
    RUN.get_or_init(|| {
        let _one = one_cell_at_a_time();
        let tmp = tempfile::Builder::new()
            .prefix("throwcell-ops-recorded-")
            .tempdir()
            .unwrap();
        let dir = tmp.path();
        let out = Command::new(bin("launch"))
            .args([
                "--goal", "0", "0.4", "50", "0", "--throws", "2", "--seed", "5", "--record",
            ])
            .arg("--config")
            .arg(config())
            .arg("--run-dir")
            .arg(dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        tmp
    })
    .path()
}

/// The messages of an MCAP file as (topic, log time, publish time, bytes), read with the mcap
/// crate's reader up to its last whole record (a file still being written has no footer).
fn messages(path: &Path) -> Vec<(String, u64, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap_or_default();
    let Ok(stream) = mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into()) else {
        return Vec::new();
    };
    stream
        .map_while(Result::ok)
        .map(|m| (m.channel.topic.clone(), m.log_time, m.publish_time, m.data.into_owned()))
        .collect()
}

/// The samples of `topic` in an MCAP file, as bytes.
fn samples_of(path: &Path, topic: &str) -> Vec<Vec<u8>> {
    messages(path)
        .into_iter()
        .filter(|m| m.0 == topic)
        .map(|m| m.3)
        .collect()
}

#[test]
fn the_recording_is_mcap_with_a_channel_per_topic() {
    let run = recorded_run();
    let path = RunDir::new(run).recording();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished file has a summary");
    let channels: BTreeMap<u16, _> = summary.channels.iter().map(|(id, c)| (*id, c.clone())).collect();
    let mut topics: Vec<&str> = channels.values().map(|c| c.topic.as_str()).collect();
    topics.sort();
    // Every topic but the recorder's own progress reports.
    let mut expected: Vec<&str> = TOPIC_NAMES.iter().copied().filter(|t| *t != RecordAck::NAME).collect();
    expected.sort();
    assert_eq!(topics, expected, "one channel per topic");
    for c in channels.values() {
        assert_eq!(c.message_encoding, "throwcell-raw", "{}", c.topic);
        let schema = c.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "throwcell-layout+json", "{}", c.topic);
        assert!(schema.name.starts_with("throwcell::"), "{}", schema.name);
        let layout: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(layout["rust_type"], schema.name.as_str());
        assert!(layout["size"].as_u64().unwrap() >= 24, "{layout}");
    }
    let arm = channels.values().find(|c| c.topic == ArmState::NAME).unwrap();
    let arm_schema = arm.schema.as_ref().unwrap();
    assert_eq!(arm_schema.name, "throwcell::ArmState");
    let layout: serde_json::Value = serde_json::from_slice(&arm_schema.data).unwrap();
    assert_eq!(layout["size"], size_of::<ArmState>());

    // The counts the summary states are the messages the file holds.
    let all = messages(&path);
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, all.len() as u64);
    for (id, c) in &channels {
        let counted = all.iter().filter(|m| m.0 == c.topic).count() as u64;
        assert_eq!(
            stats.channel_message_counts.get(id).copied().unwrap_or(0),
            counted,
            "{}",
            c.topic
        );
    }
    let count = |topic: &str| all.iter().filter(|m| m.0 == topic).count();
    assert_eq!(count(ThrowOutcome::NAME), 2, "one outcome per throw");
    assert!(count(ArmState::NAME) > 1000, "the arm's state at 1 kHz");
    for topic in &expected {
        let times: Vec<u64> = all.iter().filter(|m| m.0 == *topic).map(|m| m.1).collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]), "{topic}: receive times advance");
    }
    // A lock-step run waits for its recorder: no sample of the fast topics is missing (their
    // sequence numbers count up by one; the simulator may repeat a state nobody answered).
    for topic in [ArmState::NAME, ArmCommand::NAME, CameraMarkers::NAME, FrameAck::NAME] {
        let seqs: Vec<u64> = all
            .iter()
            .filter(|m| m.0 == topic)
            .map(|m| u64::from_le_bytes(m.3[..8].try_into().unwrap()))
            .collect();
        assert!(!seqs.is_empty(), "{topic} recorded");
        assert!(
            seqs.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1),
            "{topic}: a sample is missing"
        );
    }

    // One sample, byte for byte: the first throw's outcome, as the launcher wrote it down.
    let (_, log_time, publish_time, data) = all.iter().find(|m| m.0 == ThrowOutcome::NAME).unwrap();
    assert_eq!(data.len(), size_of::<ThrowOutcome>());
    let outcome = ThrowOutcome::from_bytes(data).unwrap();
    assert_eq!(outcome.as_bytes(), data.as_slice());
    assert_eq!(outcome.header.throw_id, 1);
    assert_eq!(
        *publish_time, outcome.header.time_ns,
        "publish_time is the sample's cell time"
    );
    assert!(*log_time > 1_600_000_000_000_000_000, "log_time is ns since 1970");
    let first: serde_json::Value = serde_json::from_str(
        std::fs::read_to_string(RunDir::new(run).outcomes())
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    let measured: Vec<f64> = first["measured"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let z = outcome.z;
    assert_eq!(measured, [z[0], z[1], z[2].to_degrees(), z[3]]);
    assert_eq!(first["samples"], outcome.samples);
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
    let out = tempfile::Builder::new()
        .prefix("throwcell-ops-replayed-")
        .tempdir()
        .unwrap();
    let outcome_file = out.path().join("replayed.mcap");
    let quiet = |c: &mut Command| {
        c.arg("--cell").arg(&cell).stdout(Stdio::null()).stderr(Stdio::null());
    };
    let mut vision = Command::new(bin("vision"));
    quiet(&mut vision);
    let mut vision = vision.arg("--config").arg(config()).spawn().unwrap();
    let mut recorder = Command::new(bin("record"));
    quiet(&mut recorder);
    let mut recorder = recorder
        .arg("--out")
        .arg(&outcome_file)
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
    // The recorder writes whole chunks at least every half second.
    let deadline = Instant::now() + Duration::from_secs(20);
    while samples_of(&outcome_file, ThrowOutcome::NAME).len() < 2 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(100));
    }
    stop(&mut recorder);
    stop(&mut vision);
    let _ = throwcell_bus::remove_cell_files(&cell);
    assert!(replay.status.success(), "{}", String::from_utf8_lossy(&replay.stderr));
    let replayed = samples_of(&outcome_file, ThrowOutcome::NAME);
    let recorded = samples_of(&RunDir::new(run).recording(), ThrowOutcome::NAME);
    assert!(replayed.iter().all(|o| o.len() == size_of::<ThrowOutcome>()));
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
    let tmp = tempfile::Builder::new()
        .prefix("throwcell-ops-live-")
        .tempdir()
        .unwrap();
    let dir = tmp.path();
    let mut launcher = Command::new(bin("launch"))
        .args(["--goal", "0", "0.4", "50", "0", "--throws", "1000"])
        .arg("--config")
        .arg(config())
        .arg("--run-dir")
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::read_to_string(RunDir::new(dir).outcomes())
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
            .arg(dir)
            .output()
            .unwrap()
    };
    let echo = tool("echo", &["arm/state", "--json", "--count", "3", "--timeout", "10"]);
    let hz = tool("hz", &["arm/state", "--duration", "1.5"]);
    let text = tool("echo", &["throw/outcome", "--count", "1", "--timeout", "20"]);
    let topics = tool("topics", &["--json"]);
    let unknown = tool("hz", &["arm/stat"]);
    stop(&mut launcher);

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
    assert_eq!(topics.len(), TOPIC_NAMES.len());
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

/// Every numeric argument of every tool, and values no run can have for it.
const ABSURD: &[(&str, &[&str], &str, &[&str])] = &[
    ("echo", &["arm/state"], "--count", &["1e300", "-1", "NaN", "0"]),
    ("echo", &["arm/state"], "--timeout", &["1e300", "-1", "NaN", "0", "inf"]),
    ("hz", &["arm/state"], "--window", &["1e300", "-1", "NaN", "0"]),
    ("hz", &["arm/state"], "--interval", &["1e300", "-1", "NaN", "0"]),
    ("hz", &["arm/state"], "--duration", &["1e300", "-1", "NaN", "0"]),
    (
        "replay",
        &["/nonexistent"],
        "--speed",
        &["1e300", "1e-300", "-1", "NaN", "0"],
    ),
    ("replay", &["/nonexistent"], "--wait", &["1e300", "-1", "NaN"]),
    ("tail", &[], "--part", &["1e300", "-1", "NaN", "0"]),
    ("report", &[], "--max-throw-figures", &["1e300", "-1", "NaN"]),
    (
        "launch",
        &["--goal", "0", "0.4", "50", "0"],
        "--throws",
        &["1e300", "-1", "NaN", "0"],
    ),
    (
        "launch",
        &["--goal", "0", "0.4", "50", "0"],
        "--seed",
        &["1e300", "-1", "NaN"],
    ),
];

#[test]
fn every_tool_refuses_absurd_numbers_naming_the_argument() {
    let refused = |name: &str, args: &[String], what: &str| {
        let out = Command::new(bin(name)).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name} {args:?}: {stderr}");
        assert!(stderr.contains(what), "{name} {args:?} names {what}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name} {args:?}: {stderr}");
    };
    for (name, base, arg, values) in ABSURD {
        for v in *values {
            let mut args: Vec<String> = base.iter().map(|a| a.to_string()).collect();
            args.push(format!("{arg}={v}"));
            refused(name, &args, arg);
        }
    }
    for goal in [
        ["1e300", "0.4", "50", "0"],
        ["0", "NaN", "50", "0"],
        ["0", "0.4", "-1e300", "0"],
        ["0", "0.4", "50", "inf"],
    ] {
        let args: Vec<String> = ["--goal"].iter().chain(goal.iter()).map(|a| a.to_string()).collect();
        refused("launch", &args, "--goal");
    }
}

#[test]
fn the_bus_tools_link_neither_the_planner_nor_the_plant_nor_plotters() {
    let out = Command::new(env!("CARGO"))
        .args(["tree", "-e", "normal", "-p", "throwcell-bustools", "--prefix", "none"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.contains("throwcell-bus "), "{tree}");
    for heavy in ["rapier2d", "clarabel", "plotters"] {
        assert!(!tree.lines().any(|l| l.starts_with(heavy)), "{heavy} in\n{tree}");
    }
}

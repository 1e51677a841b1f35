//! End to end, the bus from Python (`ops/python/throwcell_bus.py`, in the environment of
//! `ops/python/venv`): its ctypes structures have the Rust types' sizes and field offsets; a
//! Python onlooker on a running lock-step cell reads `throw/outcome` as the run's
//! `outcomes.jsonl` and `arm/state` as its `recording.mcap` have them, and the cell does not
//! notice it: the run's outcomes are byte for byte those of the same run without it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use throwcell_bus::topics::{ArmState, ThrowOutcome};
use throwcell_bus::RawSample;
use throwcell_rundir::recording::Recording;
use throwcell_rundir::RunDir;

mod common;

use common::{bin, root};

/// The interpreter of the environment `ops/python/venv` makes (once) in the target directory.
fn python() -> PathBuf {
    let out = Command::new(root().join("ops/python/venv")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
}

fn assert_ok(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what}: {:?}\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_python_structures_have_the_rust_layout() {
    let tmp = tempfile::tempdir().unwrap();
    let layout = tmp.path().join("layout.json");
    let out = Command::new(bin("topics")).arg("--layout").output().unwrap();
    assert_ok("throwcell-topics --layout", &out);
    std::fs::write(&layout, &out.stdout).unwrap();
    let test = Command::new(python())
        .arg(root().join("ops/python/tests/test_layout.py"))
        .arg(&layout)
        .output()
        .unwrap();
    assert_ok("test_layout.py", &test);
}

/// A lock-step run of three throws at one goal, recorded, into `dir`; spawned.
fn launch(dir: &Path) -> Spawned {
    let mut command = Command::new(bin("launch"));
    command
        .args([
            "--goal", "0", "0.4", "50", "0", "--throws", "3", "--seed", "4", "--record",
        ])
        .arg("--config")
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(dir);
    let out = dir.with_extension("launch");
    Spawned::new(&mut command, &out)
}

/// A child whose stdout and stderr go to files (a pipe nobody reads while it runs would stall it).
struct Spawned {
    child: Child,
    out: PathBuf,
}

impl Spawned {
    fn new(command: &mut Command, out: &Path) -> Spawned {
        let file = |ext: &str| std::fs::File::create(out.with_extension(ext)).unwrap();
        let child = command
            .stdout(Stdio::from(file("stdout")))
            .stderr(Stdio::from(file("stderr")))
            .spawn()
            .unwrap();
        Spawned {
            child,
            out: out.to_path_buf(),
        }
    }

    /// Waits (at most 90 s) for the child to end, and returns what it wrote.
    fn finish(mut self, what: &str) -> Output {
        let deadline = Instant::now() + Duration::from_secs(90);
        let status = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("{what}: not done after 90 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let read = |ext: &str| std::fs::read(self.out.with_extension(ext)).unwrap_or_default();
        Output {
            status,
            stdout: read("stdout"),
            stderr: read("stderr"),
        }
    }
}

fn hex_bytes(hex: &str) -> Vec<u8> {
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
        .collect()
}

/// The samples of `topic` a listener printed: each one's bytes and fields.
fn heard(lines: &[serde_json::Value], topic: &str) -> Vec<(Vec<u8>, serde_json::Value)> {
    lines
        .iter()
        .filter(|l| l["topic"] == topic)
        .map(|l| (hex_bytes(l["hex"].as_str().unwrap()), l["sample"].clone()))
        .collect()
}

fn check_outcomes(run: &RunDir, rec: &Recording, outcomes: &[(Vec<u8>, serde_json::Value)]) {
    let text = std::fs::read_to_string(run.outcomes()).unwrap();
    let records: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(outcomes.len(), 3, "every outcome heard");
    assert_eq!(records.len(), 3);
    let recorded: Vec<Vec<u8>> = rec
        .samples::<ThrowOutcome>()
        .unwrap()
        .iter()
        .map(|s| s.1.as_bytes().to_vec())
        .collect();
    for (((bytes, fields), record), recorded) in outcomes.iter().zip(&records).zip(&recorded) {
        assert_eq!(bytes, recorded, "the outcome's bytes are the recorded ones");
        let o = ThrowOutcome::from_bytes(bytes).unwrap();
        assert_eq!(fields["header"]["throw_id"], o.header.throw_id);
        assert_eq!(fields["status"], "Fitted");
        let z: Vec<f64> = fields["z"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(z, o.z, "ctypes read z where Rust has it");
        let measured: Vec<f64> = record["measured"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(measured, [z[0], z[1], z[2].to_degrees(), z[3]]);
        assert_eq!(fields["samples"], record["samples"]);
        assert_eq!(fields["frames_received"], record["frames_received"]);
        assert_eq!(record["part"], o.header.throw_id);
    }
}

fn check_states(rec: &Recording, states: &[(Vec<u8>, serde_json::Value)]) {
    let recorded: std::collections::HashSet<Vec<u8>> = rec
        .samples::<ArmState>()
        .unwrap()
        .iter()
        .map(|s| s.1.as_bytes().to_vec())
        .collect();
    assert!(states.len() >= 10, "{} arm states heard", states.len());
    for (bytes, fields) in states {
        assert!(recorded.contains(bytes), "an arm state heard is one recorded: {fields}");
        let s = ArmState::from_bytes(bytes).unwrap();
        assert_eq!(fields["header"]["seq"], s.header.seq);
        assert_eq!(fields["tick"], s.tick);
        assert_eq!(fields["theta"].as_f64(), Some(s.theta));
        assert_eq!(fields["theta_dot"].as_f64(), Some(s.theta_dot));
    }
}

#[test]
fn a_python_onlooker_reads_a_running_lockstep_cell_and_changes_nothing() {
    let _alone = common::alone();
    let python = python();
    let tmp = tempfile::Builder::new().prefix("throwcell-py-").tempdir().unwrap();
    let (with, without) = (tmp.path().join("with"), tmp.path().join("without"));

    let launcher = launch(&with);
    let run = RunDir::new(&with);
    common::wait_until("the run names its cell", || run.cell_name().is_some());
    let py = |script: &str, args: &[&str]| {
        let mut command = Command::new(&python);
        command.arg(root().join(script)).arg(&with).args(args);
        let name = Path::new(script).file_stem().unwrap();
        Spawned::new(&mut command, &tmp.path().join(name))
    };
    let listener = py(
        "ops/python/tests/listen.py",
        &[
            "--topic",
            "arm/state",
            "--topic",
            "throw/outcome",
            "--until",
            "throw/outcome=3",
        ],
    );
    let example = py("ops/python/examples/outcomes.py", &["--count", "3", "--timeout", "30"]);
    let launched = launcher.finish("the launcher");
    let listened = listener.finish("listen.py");
    let example = example.finish("outcomes.py");
    assert_ok("the launcher", &launched);
    assert_ok("listen.py", &listened);
    assert_ok("outcomes.py", &example);

    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&listened.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let rec = Recording::read(&run.recording()).unwrap();
    check_outcomes(&run, &rec, &heard(&lines, "throw/outcome"));
    check_states(&rec, &heard(&lines, "arm/state"));
    let printed = String::from_utf8_lossy(&example.stdout);
    let throws: Vec<&str> = printed.lines().filter(|l| l.starts_with("throw ")).collect();
    assert_eq!(throws.len(), 3, "{printed}");
    assert!(throws[0].starts_with("throw 1: Fitted, x "), "{printed}");

    // The same run without anyone listening in.
    assert_ok("the launcher", &launch(&without).finish("the launcher"));
    let outcomes = |dir: &Path| std::fs::read(RunDir::new(dir).outcomes()).unwrap();
    assert!(
        outcomes(&with) == outcomes(&without),
        "the Python onlookers changed the run's outcomes"
    );
}

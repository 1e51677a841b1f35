//! End to end: the five processes on a real iceoryx2 bus, started by the launcher, throw parts
//! at a goal the release model reaches (0, 0.4 m, 50°, 0); the camera fit measures each flight. Checks the
//! run directory contract, that the measurement agrees with the simulator's ground truth, that
//! lock-step runs are the same byte for byte whatever the machine's load, and that nothing is
//! left behind.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use throwcell_rundir::RunDir;

mod common;

use common::{alive, pids};

use common::root;

fn launcher() -> PathBuf {
    common::bin("launch")
}

/// A fresh temporary directory, removed when dropped.
fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new().prefix("throwcell-e2e-").tempdir().unwrap()
}

/// Keeps one core busy until dropped.
struct CpuHog(Arc<AtomicBool>, Option<std::thread::JoinHandle<u64>>);

impl CpuHog {
    fn start() -> CpuHog {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let spin = std::thread::spawn(move || {
            let mut n = 0u64;
            while !flag.load(Ordering::Relaxed) {
                n = n.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            n
        });
        CpuHog(stop, Some(spin))
    }
}

impl Drop for CpuHog {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
        if let Some(spin) = self.1.take() {
            let _ = spin.join();
        }
    }
}

/// Runs the throw scenario (seed 3, three throws) in lock-step into `dir`; stdout and the
/// launcher's bus file prefix.
fn three_throws(dir: &Path) -> (String, String) {
    let child = Command::new(launcher())
        .args([
            "--scenario",
            "throw",
            "--goal",
            "0",
            "0.4",
            "50",
            "0",
            "--throws",
            "3",
            "--seed",
            "3",
        ])
        .arg("--config")
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The launcher names its bus after itself: throwcell-<pid>, files tc_throwcell-<pid>_….
    let cell_files = format!("tc_throwcell-{}_", child.id());
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout {stdout}\nstderr {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (stdout, cell_files)
}

#[test]
fn three_throws_are_measured_agree_with_the_truth_and_repeat_byte_for_byte() {
    let _alone = common::alone();
    let tmp = scratch();
    let dir = tmp.path().join("run");
    let (stdout, cell_files) = three_throws(&dir);
    assert_eq!(
        stdout.lines().last().map(str::trim),
        Some(dir.to_str().unwrap()),
        "the last line is the run directory"
    );

    let run = RunDir::new(&dir);
    let summary = run.read_summary().unwrap();
    assert_eq!(summary.scenario, "throw");
    assert_eq!(summary.mode, "lockstep");
    assert_eq!(summary.seed, 3);
    assert_eq!(summary.throws.len(), 3);
    assert_eq!(std::fs::read_to_string(run.outcomes()).unwrap().lines().count(), 3);
    for t in &summary.throws {
        assert!(t.measured.is_some() && t.truth.is_some(), "{t:?}");
        assert!(t.measured_error.is_some() && t.true_error.is_some(), "{t:?}");
        // The camera fit agrees with the simulator's truth: the camera's 1 mm calibration
        // offset in x and y, noise averaged out.
        let fit = t.fit_error.unwrap();
        assert!(fit.pos_mm < 3.0 && fit.phi_deg < 0.5 && fit.vy_mps < 0.01, "{fit:?}");
        // Planned with the release model, the part lands where it was aimed.
        let err = t.true_error.unwrap();
        eprintln!("true error {err:?}");
        assert!(err.pos_mm < 15.0 && err.phi_deg < 5.0, "{err:?}");
        // Every frame the camera took of the flight reached the fit.
        assert!(t.frames_published > 100, "{t:?}");
        assert_eq!(t.frames_received, t.frames_published, "{t:?}");
        assert!(t.samples > 100 && t.samples <= t.frames_published, "{t:?}");
        assert!(t.thrown, "no part is taken off the line for slow planning");
    }
    assert_eq!(summary.parts.total, 3);
    // The loop figures come from each process's stats file: in lock-step the servo answers
    // every tick of the simulator, and no deadline is missed.
    let (sim, servo) = (&summary.sim, &summary.servo);
    assert!(servo.ticks > 1000, "{servo:?}");
    assert_eq!(sim.deadline_misses, 0, "lock-step misses no deadline");
    assert!(sim.ticks.abs_diff(servo.ticks) <= 1, "{sim:?} {servo:?}");
    assert_eq!((servo.throws, sim.parts), (3, 3), "{sim:?} {servo:?}");
    assert!(sim.period_us.is_some(), "{sim:?}");
    assert!(summary.planner_ms.max > 0.0);
    for process in ["sim", "servo", "vision", "planner", "scheduler", "launch"] {
        let log = std::fs::read_to_string(run.log(process)).unwrap();
        assert!(
            log.lines()
                .all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok()),
            "{process}.jsonl holds JSON lines"
        );
        assert!(log.lines().count() >= 2, "{process} logged");
    }
    // Nothing left behind: every process ended, no shared memory of the cell remains.
    for pid in pids(&dir) {
        assert!(!alive(pid), "process {pid} still runs");
    }
    let leftovers: Vec<String> = std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    let ours: Vec<&String> = leftovers.iter().filter(|f| f.starts_with(&cell_files)).collect();
    assert!(ours.is_empty(), "left in /dev/shm: {ours:?}");

    // The same seed again, with the machine's other core kept busy: planning, fitting and
    // scheduling take longer in wall time, the cell clock waits for them, the outcomes repeat.
    let again = tmp.path().join("again");
    {
        let _hog = CpuHog::start();
        three_throws(&again);
    }
    let first = std::fs::read(run.outcomes()).unwrap();
    let second = std::fs::read(RunDir::new(&again).outcomes()).unwrap();
    assert!(
        first == second,
        "lock-step outcomes differ:\n{}\n{}",
        String::from_utf8_lossy(&first),
        String::from_utf8_lossy(&second)
    );
}

/// A run of 500 throws into `dir`, longer than any test waits for, on the cell `config`.
fn long_run(dir: &Path, config: &Path) -> std::process::Child {
    Command::new(launcher())
        .args(["--goal", "0", "0.4", "50", "0", "--throws", "500"])
        .arg("--config")
        .arg(config)
        .arg("--run-dir")
        .arg(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits until the run in `dir` threw once, and returns its processes' pids (`pids.json`);
/// stops the launcher and fails if it never gets going.
fn under_way(dir: &Path, child: &mut std::process::Child) -> BTreeMap<String, u32> {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        if common::records(dir) >= 1 {
            return RunDir::new(dir).read_pids().unwrap();
        }
        if std::time::Instant::now() > deadline {
            // Stop the launcher (it stops its processes) before failing.
            let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
            let _ = child.wait();
            panic!("the run never got going");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn a_crashed_peer_not_to_be_restarted_ends_the_run_with_an_error_and_nothing_left_running() {
    let tmp = scratch();
    let dir = tmp.path().join("run");
    let shipped = std::fs::read_to_string(root().join("ops/cell.toml")).unwrap();
    assert!(shipped.contains("restart = true"));
    let config = tmp.path().join("no-restart.toml");
    std::fs::write(&config, shipped.replacen("restart = true", "restart = false", 1)).unwrap();
    let mut child = long_run(&dir, &config);
    let servo = under_way(&dir, &mut child)["servo"];
    assert!(Command::new("kill")
        .args(["-9", &servo.to_string()])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1), "the launcher reports the failed run");
    let summary = common::summary(&dir);
    assert!(!summary.completed);
    let fault = &summary.faults[0];
    assert_eq!(fault.process, "servo", "{fault:?}");
    assert_eq!(fault.recovered_ms, None, "{fault:?}");
    // The launcher did not kill it: it does not know when it died.
    assert_eq!(fault.detected_ms, None, "{fault:?}");
    for pid in pids(&dir) {
        assert!(!alive(pid), "process {pid} still runs");
    }
}

#[test]
fn a_killed_launcher_takes_its_processes_down_with_it() {
    let tmp = scratch();
    let dir = tmp.path().join("run");
    let mut child = long_run(&dir, &root().join("ops/cell.toml"));
    under_way(&dir, &mut child);
    child.kill().unwrap();
    child.wait().unwrap();
    // Each was started to be asked to stop (SIGTERM) when the launcher dies.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while pids(&dir).into_iter().any(alive) && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    for pid in pids(&dir) {
        assert!(!alive(pid), "process {pid} still runs after its launcher was killed");
    }
}

#[test]
fn bad_configuration_is_refused_before_anything_starts() {
    let tmp = scratch();
    let dir = tmp.path();
    let config = dir.join("bad.toml");
    std::fs::write(&config, "[servo]\nkp = \"stiff\"\n").unwrap();
    let out = Command::new(launcher())
        .args(["--goal", "0", "0.4", "50", "0", "--config"])
        .arg(&config)
        .arg("--run-dir")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("kp"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!RunDir::new(dir.join("run")).pids().exists());

    // The simulator's section is checked by the launcher too, naming the field.
    let shipped = std::fs::read_to_string(root().join("ops/cell.toml")).unwrap();
    let bad_sim = shipped.replacen("x = -0.14", "x = nan", 1);
    assert_ne!(bad_sim, shipped, "the shipped [[sim.nests]] x");
    std::fs::write(&config, bad_sim).unwrap();
    let out = Command::new(launcher())
        .args(["--goal", "0", "0.4", "50", "0", "--config"])
        .arg(&config)
        .arg("--run-dir")
        .arg(dir.join("run-sim"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("[sim]") && stderr.contains("nests[0].x"), "{stderr}");
    assert!(!RunDir::new(dir.join("run-sim")).pids().exists(), "no process started");

    // A run directory that holds another run's files is not taken for a new run.
    let used = dir.join("used");
    std::fs::create_dir_all(&used).unwrap();
    std::fs::write(used.join("journal.jsonl"), "").unwrap();
    let out = Command::new(launcher())
        .args(["--scenario", "sort", "--parts", "1", "--run-dir"])
        .arg(&used)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("already holds files") && stderr.contains("--resume"),
        "{stderr}"
    );
    assert!(!RunDir::new(&used).pids().exists(), "no process started");
}

#[test]
fn a_part_the_arm_cannot_take_is_recirculated_not_waited_for() {
    // A pallet nest inside the sweep of the plate's inner end blocks the arm short of the
    // plan's start (θ_0 ≈ −1.09 rad for φ = 0°): the servo gives the throw up, the simulator
    // takes the part off the line after its patience (5 s of cell time) and says so, and the
    // run ends.
    let tmp = scratch();
    let dir = tmp.path();
    let shipped = std::fs::read_to_string(root().join("ops/cell.toml")).unwrap();
    let blocked = shipped
        .replacen("\nx = -0.14 ", "\nx = -0.17 ", 1)
        .replacen("\ny = 0.32 ", "\ny = 0.27 ", 1);
    assert_ne!(blocked, shipped, "the nest's position is where this test expects it");
    let config = dir.join("blocked.toml");
    std::fs::write(&config, blocked).unwrap();
    let out = Command::new(launcher())
        .args(["--goal", "0", "0.4", "0", "0", "--throws", "1", "--config"])
        .arg(&config)
        .arg("--run-dir")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = common::summary(&dir.join("run"));
    assert_eq!(summary.parts.recirculated, 1, "{:?}", summary.parts);
    assert!(!summary.throws[0].thrown);
    // Three moves between throws and the part's 5 s of patience, in cell time: well under 10 s.
    let ticks = summary.servo.ticks;
    assert!(
        ticks < 10_000,
        "the run waited {ticks} ticks for a part that never flew"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("not thrown"));
}

#[test]
fn realtime_mode_runs_on_the_wall_clock_and_counts_deadline_misses() {
    let _alone = common::alone();
    let tmp = scratch();
    let dir = tmp.path().join("run");
    let out = Command::new(launcher())
        .args(["--goal", "0", "0.4", "50", "0", "--throws", "1", "--realtime"])
        .arg("--config")
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = common::summary(&dir);
    assert_eq!(summary.mode, "realtime");
    let (sim, servo) = (&summary.sim, &summary.servo);
    // The moves, a throw and its braking take over half a second of cell time: over 500 ticks.
    assert!(sim.ticks > 500, "{sim:?}");
    // Each missed deadline is a tick the simulator stepped without the servo's answer: the
    // servo answered the others (a command that came late may count on both sides). A tick the
    // stop cut short is not stepped, so it counts on neither side.
    assert!(sim.deadline_misses < sim.ticks, "{sim:?}");
    assert!(servo.ticks + sim.deadline_misses >= sim.ticks, "{sim:?} {servo:?}");
    // The loop's period statistics and how late the misses were are reported.
    let p = sim.period_us.expect("periods");
    assert!(p.min <= p.mean && p.mean <= p.max, "{p:?}");
    assert!(p.min <= p.p99 && p.p99 <= p.p999 && p.p999 <= p.max, "{p:?}");
    // So is the simulator's own work per tick.
    let w = sim.work_us.expect("work");
    assert!(w.min > 0.0 && w.min <= w.p99 && w.p99 <= w.max, "{w:?}");
    assert!(
        sim.max_late_us >= 0.0 && (sim.deadline_misses > 0 || sim.max_late_us == 0.0),
        "{sim:?}"
    );
    assert_eq!(summary.parts.total, 1);
    assert!(summary.throws[0].measured.is_some(), "{:?}", summary.throws[0]);
}

/// The names in /dev/shm of cell `cell`'s files.
fn shm_files(cell: &str) -> Vec<String> {
    let prefix = format!("tc_{cell}_");
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_run_killed_whole_leaves_files_that_the_next_start_removes_and_no_live_cells() {
    let _alone = common::alone();
    let tmp = scratch();
    let dir = tmp.path().join("killed");
    let mut child = long_run(&dir, &root().join("ops/cell.toml"));
    let cell = format!("throwcell-{}", child.id());
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while common::records(&dir) < 1 {
        assert!(std::time::Instant::now() < deadline, "the run never got going");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SIGKILL the launcher and every process of the cell: no shutdown at all.
    let mut victims = pids(&dir);
    victims.push(child.id() as i32);
    for pid in &victims {
        let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
    }
    let _ = child.wait();
    for pid in &victims {
        let gone = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while alive(*pid) && std::time::Instant::now() < gone {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
    let left = shm_files(&cell);
    assert!(!left.is_empty(), "a killed cell leaves its shared memory");
    // A file of a cell whose launcher lives (this test's pid) is not touched.
    let live = format!("/dev/shm/tc_throwcell-{}_live-cell-file", std::process::id());
    std::fs::write(&live, b"").unwrap();

    let next = tmp.path().join("next");
    let out = Command::new(launcher())
        .args(["--goal", "0", "0.4", "50", "0", "--throws", "1"])
        .arg("--config")
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(&next)
        .output()
        .unwrap();
    let kept = Path::new(&live).exists();
    let _ = std::fs::remove_file(&live);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(shm_files(&cell).is_empty(), "left: {:?}", shm_files(&cell));
    assert!(kept, "a live cell's file was removed");
    let log = std::fs::read_to_string(RunDir::new(&next).log("launch")).unwrap();
    assert!(
        log.lines()
            .any(|l| l.contains("removed a dead cell's leftovers") && l.contains(&cell)),
        "the removal is logged"
    );
}

#[test]
fn two_cells_run_at_once_on_one_host_and_neither_sees_the_others_samples() {
    let _alone = common::alone();
    let tmp = scratch();
    let shipped = std::fs::read_to_string(root().join("ops/cell.toml")).unwrap();
    let spawn = |name: &str| {
        let config = tmp.path().join(format!("{name}.toml"));
        let text = shipped.replacen("cell = \"throwcell\"", &format!("cell = \"{name}\""), 1);
        assert_ne!(text, shipped);
        std::fs::write(&config, text).unwrap();
        Command::new(launcher())
            .args([
                "--goal", "0", "0.4", "50", "0", "--throws", "3", "--seed", "3", "--config",
            ])
            .arg(&config)
            .arg("--run-dir")
            .arg(tmp.path().join(name))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("cella"), spawn("cellb"));
    for (name, child) in [("cella", a), ("cellb", b)] {
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bus = RunDir::new(tmp.path().join(name)).cell_name().unwrap();
        assert!(bus.starts_with(&format!("{name}-")), "{name}'s bus is {bus}");
    }
    // Lock-step outcomes depend on every sample a cell's processes read: each cell's are the
    // ones the same run gives alone.
    let alone = tmp.path().join("alone");
    three_throws(&alone);
    let reference = std::fs::read_to_string(RunDir::new(&alone).outcomes()).unwrap();
    for name in ["cella", "cellb"] {
        let outcomes = std::fs::read_to_string(RunDir::new(tmp.path().join(name)).outcomes()).unwrap();
        assert_eq!(outcomes, reference, "{name}'s outcomes differ from the run alone");
    }
}

//! End to end: faults on the real processes. `--chaos kill-each-once` SIGKILLs each control
//! process once during a sort, and the cell finishes it with every part accounted for once;
//! samples that are not valid, or come out of their publisher's order, are counted by every
//! reader and never acted on.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{CellStatus, Header, PlanIntent, PlanRequest, ProcessState};
use throwcell_bus::Bus;

mod common;

use common::root;

/// Checks that the journal of `run` ends each of `parts` parts once.
fn assert_one_end_each(run: &Path, parts: u64) {
    let ends = ["placed", "missed", "rejected", "unmeasured", "recirculated"];
    let mut ended: BTreeMap<u64, usize> = BTreeMap::new();
    for e in journal(run) {
        if ends.contains(&e["event"].as_str().unwrap()) {
            *ended.entry(e["part"].as_u64().unwrap()).or_default() += 1;
        }
    }
    assert_eq!(ended.len(), parts as usize, "{ended:?}");
    assert!(ended.values().all(|&n| n == 1), "{ended:?}");
}

/// Checks that `summary.json` has one record for each of `parts` parts.
fn assert_one_record_each(summary: &Value, parts: u64) {
    let ids: Vec<u64> = (summary["throws"].as_array().unwrap().iter())
        .map(|t| t["part"].as_u64().unwrap())
        .collect();
    assert_eq!(ids.iter().collect::<BTreeSet<_>>().len(), parts as usize, "{ids:?}");
    assert_eq!(ids.len(), parts as usize, "a part recorded twice: {ids:?}");
}

/// The journal's events.
fn journal(run: &Path) -> Vec<Value> {
    std::fs::read_to_string(run.join("journal.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_sort_survives_each_control_process_killed_once_and_loses_no_part() {
    const PARTS: u64 = 30;
    let _alone = common::alone();
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("chaos");
    let out = Command::new(common::bin("launch"))
        .args(["--scenario", "sort", "--parts", &PARTS.to_string()])
        .args(["--chaos", "kill-each-once", "--seed", "3", "--config"])
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(&run)
        .output()
        .unwrap();
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{}",
        String::from_utf8_lossy(&out.stderr),
        summary["faults"]
    );

    // Each control process was killed once, seen dead and served again.
    let faults = summary["faults"].as_array().unwrap();
    let killed: BTreeSet<&str> = faults.iter().map(|f| f["process"].as_str().unwrap()).collect();
    assert_eq!(
        killed,
        BTreeSet::from(["planner", "scheduler", "servo", "vision"]),
        "{faults:?}"
    );
    assert_eq!(faults.len(), 4, "{faults:?}");
    for f in faults {
        assert_eq!(f["cause"], "chaos", "{f}");
        assert!(f["detected_ms"].as_f64().unwrap() >= 0.0, "{f}");
        assert!(f["recovered_ms"].as_f64().is_some(), "not serving again: {f}");
        eprintln!(
            "{}: detected in {:.0} ms, serving again in {:.0} ms",
            f["process"],
            f["detected_ms"].as_f64().unwrap(),
            f["recovered_ms"].as_f64().unwrap()
        );
    }

    // By the truth: no part lost, each counted once.
    common::assert_one_fate_each(&summary, PARTS);
    assert_one_record_each(&summary, PARTS);

    // By the journal the restarted schedulers went on from: one end per part, and no nest
    // given two parts between the swaps of its pallet.
    assert_one_end_each(&run, PARTS);
    let mut held: BTreeMap<u64, u64> = BTreeMap::new();
    for e in &journal(&run) {
        let name = e["event"].as_str().unwrap();
        if name == "placed" {
            let nest = e["nest"].as_u64().unwrap();
            let part = e["part"].as_u64().unwrap();
            assert_eq!(
                held.insert(nest, part),
                None,
                "nest {nest} given part {part} while it held one"
            );
        }
        if name == "pallet_swapped" {
            let pallet = e["pallet"].as_u64().unwrap();
            for n in summary["nests"].as_array().unwrap() {
                if n["pallet"].as_u64() == Some(pallet) {
                    held.remove(&n["id"].as_u64().unwrap());
                }
            }
        }
    }
}

/// Starts a launch of `args` on the shipped cell into `run` and waits until every process is
/// ready: the launcher, and the cell's bus name.
fn launch_and_wait(args: &[&str], run: &Path) -> (std::process::Child, String) {
    let mut child = Command::new(common::bin("launch"))
        .args(args)
        .arg("--config")
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(run)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let cell = ready(run, &mut child);
    (child, cell)
}

/// The records in `run`'s `outcomes.jsonl` so far.
fn records(run: &Path) -> usize {
    std::fs::read_to_string(run.join("outcomes.jsonl"))
        .unwrap_or_default()
        .lines()
        .count()
}

/// Waits (at most 60 s) until `run` holds `n` records.
fn wait_for_records(run: &Path, n: usize) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while records(run) < n {
        assert!(Instant::now() < deadline, "the sort never got going");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits until the launcher in `run` says every process is ready; the cell's bus name.
fn ready(run: &Path, child: &mut std::process::Child) -> String {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let log = std::fs::read_to_string(run.join("logs/launch.jsonl")).unwrap_or_default();
        if log.contains("every process ready") {
            return std::fs::read_to_string(run.join("cell")).unwrap().trim().to_string();
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("the cell never got ready");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn bad_samples_are_counted_by_each_reader_and_never_acted_on() {
    // One cell at a time: on 2 cores, cells side by side slow each other down several times.
    let _alone = common::alone();
    const PARTS: u64 = 4;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("bad");
    let (mut child, cell) = launch_and_wait(&["--scenario", "sort", "--parts", &PARTS.to_string()], &run);
    let bus = Bus::open(&cell, "inject").unwrap();
    let status = bus.publisher::<CellStatus>().unwrap();
    let requests = bus.publisher::<PlanRequest>().unwrap();
    // The readers attach to the new publishers on their next receive.
    std::thread::sleep(Duration::from_millis(300));
    let announce = |seq: u64, state: u32| {
        let mut s = CellStatus::new(Header::new(seq, 0, 0), "inject", ProcessState::Ready).unwrap();
        s.state = state;
        status.send_as_is(&s).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    };
    let ready_code = ProcessState::Ready.code();
    announce(10, ready_code); // taken: a process that says it is ready
    announce(10, ready_code); // repeated
    announce(9, ready_code); // stale
    announce(11, 99); // no such state
                      // A request whose goal is not a number: no planner may plan it, no launcher record it.
    requests
        .send(&PlanRequest {
            header: Header::new(0, 0, 999),
            part_id: 999,
            goal: [f64::NAN, 0.4, 0.0, 0.0],
            intent: PlanIntent::Throw.code(),
            ..Default::default()
        })
        .unwrap();
    std::thread::sleep(Duration::from_millis(100));
    drop((status, requests, bus));
    assert!(child.wait().unwrap().success(), "the run goes on as if nothing came");
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let bad = &summary["bad_samples"];
    let count = |process: &str, topic: &str| bad[process][topic].clone();
    let once = |invalid: u64, stale: u64, repeated: u64| serde_json::json!({"invalid": invalid, "stale": stale, "repeated": repeated});
    // Each reader of cell/status that reads it all the time counted each bad one once: the
    // launcher and the scheduler.
    for process in ["launch", "scheduler"] {
        assert_eq!(count(process, "cell/status"), once(1, 1, 1), "{process}: {bad}");
    }
    for process in ["launch", "planner"] {
        assert_eq!(count(process, "plan/request"), once(1, 0, 0), "{process}: {bad}");
    }
    // Nothing was acted on: no part 999, every part of the run has its fate.
    let throws = summary["throws"].as_array().unwrap();
    assert!(throws.iter().all(|t| t["part"] != 999), "{throws:?}");
    assert_eq!(summary["parts"]["lost"], 0);
    assert_eq!(summary["parts"]["total"], PARTS);
}

/// A plan for part `part` (no such part: the arm throws nothing) along `control` at knot
/// spacing `dt`.
fn plan(part: u64, control: &[f64], dt: f64) -> throwcell_bus::topics::PlanTrajectory {
    let mut p = throwcell_bus::topics::PlanTrajectory {
        header: Header::new(0, 0, part),
        part_id: part,
        intent: PlanIntent::Throw.code(),
        dt,
        theta0: control[1],
        release: [control[control.len() - 2], 0.0, 0.25, 0.3],
        braking_deceleration: 100.0,
        ..Default::default()
    };
    assert!(p.set_control_points(control));
    p
}

#[test]
fn the_servo_keeps_the_arm_inside_its_limits_whatever_plans_it_is_sent() {
    // One cell at a time: on 2 cores, cells side by side slow each other down several times.
    let _alone = common::alone();
    let config =
        throwcell_config::CellConfig::from_toml_str(&std::fs::read_to_string(root().join("ops/cell.toml")).unwrap())
            .unwrap();
    let cell = config.cell().unwrap();
    let arm = cell.arm.clone();
    // Beyond the angle, beyond the speed, and one inside both whose swings need more torque
    // than the drive has: the servo refuses the first two and limits the third's torque.
    let beyond_angle = plan(997, &[2.0; 8], 0.05);
    let beyond_speed = plan(998, &[-0.6, -0.6, 1.4, -1.4, 1.4, -1.4, 1.4, 1.4], 0.02);
    let hard = plan(999, &[-0.6, -0.6, -0.6, -0.3, -0.6, -0.3, -0.6, -0.6, -0.6], 0.03);
    let reference = |p: &throwcell_bus::topics::PlanTrajectory| throwcell_control::ThrowReference {
        control: p.control_points().unwrap().to_vec(),
        dt: p.dt,
        braking_deceleration: p.braking_deceleration,
        radius: p.release[2],
    };
    assert!(reference(&beyond_angle).check(&cell).is_err());
    assert!(reference(&beyond_speed).check(&cell).is_err());
    reference(&hard)
        .check(&cell)
        .expect("inside the angle and speed limits");

    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("limits");
    let (mut child, bus_name) = launch_and_wait(&["--goal", "0", "0.4", "50", "0", "--throws", "20"], &run);
    let bus = Bus::open(&bus_name, "inject").unwrap();
    let states = bus
        .onlooker::<throwcell_bus::topics::ArmState>(throwcell_bus::WaitStrategy::Block)
        .unwrap();
    let plans = bus.publisher::<throwcell_bus::topics::PlanTrajectory>().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    for p in [&beyond_angle, &beyond_speed, &hard] {
        plans.send(p).unwrap();
    }
    // Every state the arm is in until the run ends.
    let (mut seen, mut worst) = (0, [0.0f64; 3]);
    while child.try_wait().unwrap().is_none() {
        while let Some(s) = states.recv_timeout(Duration::from_millis(20)).unwrap() {
            seen += 1;
            worst[0] = worst[0].max(s.theta.abs());
            worst[1] = worst[1].max(s.theta_dot.abs());
            worst[2] = worst[2].max(s.tau_applied.abs());
        }
    }
    drop((plans, states, bus));
    eprintln!(
        "{seen} arm states: |θ| ≤ {:.3} rad, |θ̇| ≤ {:.3} rad/s, |τ| ≤ {:.2} N·m",
        worst[0], worst[1], worst[2]
    );
    assert!(seen > 1000, "{seen}");
    assert!(worst[0] <= arm.theta_max.max(-arm.theta_min), "{worst:?}");
    assert!(worst[1] <= arm.theta_dot_max, "{worst:?}");
    assert!(worst[2] <= arm.tau_max + 1e-9, "{worst:?}");
    let servo = std::fs::read_to_string(run.join("logs/servo.jsonl")).unwrap();
    let refused = |part: &str| servo.lines().any(|l| l.contains("plan rejected") && l.contains(part));
    assert!(
        refused("\"part\":997") && refused("\"part\":998"),
        "the plans beyond the limits are refused"
    );
    assert!(!refused("\"part\":999"));
    assert!(
        servo.contains("\"message\":\"throw started\",\"part\":999"),
        "the third is thrown, its torque limited"
    );
}

#[test]
fn a_sort_whose_launcher_was_killed_goes_on_from_its_journal_with_resume() {
    // One cell at a time: on 2 cores, cells side by side slow each other down several times.
    let _alone = common::alone();
    const PARTS: u64 = 16;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("resumed");
    let (mut child, _) = launch_and_wait(&["--scenario", "sort", "--parts", &PARTS.to_string()], &run);
    wait_for_records(&run, 6);
    child.kill().unwrap();
    child.wait().unwrap();
    let before = records(&run);
    assert!(before < PARTS as usize, "{before}");
    // Its processes stop with it.
    let deadline = Instant::now() + Duration::from_secs(10);
    while common::pids(&run).into_iter().any(common::alive) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!common::pids(&run).into_iter().any(common::alive));

    let out = Command::new(common::bin("launch"))
        .arg("--resume")
        .arg(&run)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    common::assert_one_fate_each(&summary, PARTS);
    assert_one_record_each(&summary, PARTS);
    assert!(
        summary["parts"]["placed"].as_u64().unwrap() >= PARTS - 2,
        "{}",
        summary["parts"]
    );
    // The journal goes on where it stopped: one end per part.
    assert_one_end_each(&run, PARTS);
    // A part the journal recirculated (the one under way when the cell stopped) is
    // recirculated in the summary too, though the resumed launcher never saw its plan.
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    let recirculated: Vec<u64> = journal
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|e| e["event"] == "recirculated")
        .filter_map(|e| e["part"].as_u64())
        .collect();
    assert_eq!(
        summary["parts"]["recirculated"].as_u64().unwrap(),
        recirculated.len() as u64,
        "{}",
        summary["parts"]
    );
    // Resuming needs a sort run with a journal.
    let out = Command::new(common::bin("launch"))
        .arg("--resume")
        .arg(tmp.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("launch.json"));
}

#[test]
fn a_recorder_killed_mid_run_is_restarted_and_its_recording_keeps_what_it_wrote() {
    // One cell at a time: on 2 cores, cells side by side slow each other down several times.
    let _alone = common::alone();
    const PARTS: u64 = 8;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("recorded");
    let (mut child, _) = launch_and_wait(&["--scenario", "sort", "--parts", &PARTS.to_string(), "--record"], &run);
    wait_for_records(&run, 3);
    let pids: Value = serde_json::from_str(&std::fs::read_to_string(run.join("pids.json")).unwrap()).unwrap();
    let recorder = pids["record"].as_i64().unwrap() as i32;
    assert!(Command::new("kill")
        .args(["-KILL", &recorder.to_string()])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "the run goes on without it and ends");
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    common::assert_one_fate_each(&summary, PARTS);
    let faults = summary["faults"].as_array().unwrap();
    assert!(
        faults
            .iter()
            .any(|f| f["process"] == "record" && f["recovered_ms"].is_number()),
        "{faults:?}"
    );
    // One finished file with the samples from before the kill and after it: those the killed
    // recorder had not yet written (at most half a second of them) are the only ones missing.
    let rec = throwcell_rundir::recording::Recording::read(&run.join("recording.mcap")).unwrap();
    assert!(!rec.cut_short && rec.recorder.is_some());
    let states = rec.samples::<throwcell_bus::topics::ArmState>().unwrap();
    let ticks: Vec<u64> = states.iter().map(|(_, s)| s.tick).collect();
    let servo_ticks = summary["servo"]["ticks"].as_u64().unwrap();
    assert!(
        ticks.first().is_some_and(|&t| t <= 2),
        "from the start: {:?}",
        ticks.first()
    );
    assert!(
        ticks.last().is_some_and(|&t| t + 10 >= servo_ticks),
        "to the end: {:?} of {servo_ticks}",
        ticks.last()
    );
    let distinct: BTreeSet<u64> = ticks.iter().copied().collect();
    eprintln!("recorded {} of {servo_ticks} ticks", distinct.len());
    assert!(
        distinct.len() as u64 * 10 >= servo_ticks * 8,
        "{} of {servo_ticks} ticks recorded",
        distinct.len()
    );
}

//! End to end: faults on the real processes. `--chaos kill-each-once` SIGKILLs each control
//! process once during a sort, and the cell finishes it with every part accounted for once;
//! samples that are not valid, or come out of their publisher's order, are counted by every
//! reader and never acted on; a servo killed in real time leaves figures that still add up, and
//! a resumed sort's figures cover both its halves. The tests follow a run by what its directory
//! holds (`ready`, `outcomes.jsonl`, the stats files), never by the time that passed.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;
use throwcell_bus::topics::{CellStatus, Header, PlanIntent, PlanRequest, ProcessState};
use throwcell_bus::Bus;
use throwcell_rundir::summary::Summary;
use throwcell_rundir::RunDir;
use throwcell_telemetry::stats;

mod common;

use common::{records, root, wait_until};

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

/// Checks that the summary has one record for each of `parts` parts.
fn assert_one_record_each(summary: &Summary, parts: u64) {
    let ids: Vec<u64> = summary.throws.iter().map(|t| t.part).collect();
    assert_eq!(ids.iter().collect::<BTreeSet<_>>().len(), parts as usize, "{ids:?}");
    assert_eq!(ids.len(), parts as usize, "a part recorded twice: {ids:?}");
}

/// The journal's events.
fn journal(run: &Path) -> Vec<Value> {
    std::fs::read_to_string(RunDir::new(run).journal())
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
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = common::summary(&run);

    // Each control process was killed once, seen dead and served again.
    let faults = &summary.faults;
    let killed: BTreeSet<&str> = faults.iter().map(|f| f.process.as_str()).collect();
    assert_eq!(
        killed,
        BTreeSet::from(["planner", "scheduler", "servo", "vision"]),
        "{faults:?}"
    );
    assert_eq!(faults.len(), 4, "{faults:?}");
    for f in faults {
        assert_eq!(f.cause, "chaos", "{f:?}");
        // The launcher killed it: it knows when, and how long seeing the death took.
        let detected = f.detected_ms.expect("the kill's time is known");
        let recovered = f.recovered_ms.expect("serving again");
        assert!(detected >= 0.0, "{f:?}");
        eprintln!(
            "{}: detected in {detected:.0} ms, serving again in {recovered:.0} ms",
            f.process
        );
    }
    // The restarted servo kept its figures in a stats file of its own.
    let servos = stats_of(&RunDir::new(&run), "servo");
    assert_eq!(servos.iter().map(|s| s.0).collect::<Vec<_>>(), [1, 2], "{servos:?}");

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
            for n in &summary.sort.as_ref().unwrap().nests {
                if u64::from(n.pallet) == pallet {
                    held.remove(&u64::from(n.id));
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

/// Waits until the launcher in `run` says every process is ready (its `ready` file); the
/// cell's bus name. Stops the launcher and fails if it never gets ready.
fn ready(run: &Path, child: &mut std::process::Child) -> String {
    let dir = RunDir::new(run);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !dir.ready().exists() {
        if std::time::Instant::now() > deadline || child.try_wait().unwrap().is_some() {
            let _ = child.kill();
            panic!("the cell never got ready");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    dir.cell_name().unwrap()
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
    // A new publisher connects to every subscriber there is as it is made: what it sends
    // waits in their buffers until they attach to it on their next receive.
    let status = bus.publisher::<CellStatus>().unwrap();
    let requests = bus.publisher::<PlanRequest>().unwrap();
    let announce = |seq: u64, state: u32| {
        let mut s = CellStatus::new(Header::new(seq, 0, 0), "inject", ProcessState::Ready).unwrap();
        s.state = state;
        assert!(status.send_as_is(&s).unwrap() > 0, "every reader of cell/status has it");
    };
    let ready_code = ProcessState::Ready.code();
    announce(10, ready_code); // taken: a process that says it is ready
    announce(10, ready_code); // repeated
    announce(9, ready_code); // stale
    announce(11, 99); // no such state
                      // A request whose goal is not a number: no planner may plan it, no launcher record it.
    let sent = requests
        .send(&PlanRequest {
            header: Header::new(0, 0, 999),
            part_id: 999,
            goal: [f64::NAN, 0.4, 0.0, 0.0],
            intent: PlanIntent::Throw.code(),
            ..Default::default()
        })
        .unwrap();
    assert!(sent > 0, "every reader of plan/request has it");
    // The publishers stay until the run ends, so that their samples are read whenever the
    // readers come to them.
    assert!(child.wait().unwrap().success(), "the run goes on as if nothing came");
    drop((status, requests, bus));
    let summary = common::summary(&run);
    let bad = &summary.bad_samples;
    let count = |process: &str, topic: &str| bad.get(process).and_then(|t| t.get(topic)).copied();
    let once = |invalid: u64, stale: u64, repeated: u64| {
        Some(throwcell_bus::BadCount {
            invalid,
            stale,
            repeated,
        })
    };
    // Each reader of cell/status that reads it all the time counted each bad one once: the
    // launcher and the scheduler.
    for process in ["launch", "scheduler"] {
        assert_eq!(count(process, "cell/status"), once(1, 1, 1), "{process}: {bad:?}");
    }
    for process in ["launch", "planner"] {
        assert_eq!(count(process, "plan/request"), once(1, 0, 0), "{process}: {bad:?}");
    }
    // Nothing was acted on: no part 999, every part of the run has its fate.
    assert!(summary.throws.iter().all(|t| t.part != 999), "{:?}", summary.throws);
    assert_eq!(summary.parts.lost, 0);
    assert_eq!(summary.parts.total, PARTS);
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
    // Made after every process was ready: it connects to the servo's subscriber at once.
    let plans = bus.publisher::<throwcell_bus::topics::PlanTrajectory>().unwrap();
    for p in [&beyond_angle, &beyond_speed, &hard] {
        assert!(plans.send(p).unwrap() > 0, "the servo has it");
    }
    // Every state the arm is in until the run ends.
    let (mut seen, mut worst) = (0, [0.0f64; 3]);
    while child.try_wait().unwrap().is_none() {
        while let Some(s) = states.recv_timeout(std::time::Duration::from_millis(20)).unwrap() {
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
    let servo = std::fs::read_to_string(RunDir::new(&run).log("servo")).unwrap();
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

/// The stats files of `process` in `run`: each incarnation's number and figures.
fn stats_of(run: &RunDir, process: &str) -> Vec<(u32, stats::ProcessStats)> {
    (run.stats_files().into_iter())
        .filter(|(p, _, _)| p == process)
        .map(|(_, n, path)| (n, stats::read(&path).unwrap()))
        .collect()
}

#[test]
fn a_sort_whose_launcher_was_killed_goes_on_from_its_journal_with_resume() {
    // One cell at a time: on 2 cores, cells side by side slow each other down several times.
    let _alone = common::alone();
    const PARTS: u64 = 16;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("resumed");
    let dir = RunDir::new(&run);
    let (mut child, _) = launch_and_wait(&["--scenario", "sort", "--parts", &PARTS.to_string()], &run);
    wait_until("six records", || records(&run) >= 6);
    child.kill().unwrap();
    child.wait().unwrap();
    let before = records(&run);
    assert!(before < PARTS as usize, "{before}");
    // Its processes stop with it, each writing its figures as it stops.
    wait_until("the processes stop", || {
        !common::pids(&run).into_iter().any(common::alive)
    });
    let first_half = stats_of(&dir, "sim");
    assert_eq!(first_half.len(), 1, "{first_half:?}");
    assert!(first_half[0].1.stopped, "the simulator stopped on SIGTERM and said so");
    let first_sim = first_half[0].1.sim.clone().unwrap();

    let out = Command::new(common::bin("launch"))
        .arg("--resume")
        .arg(&run)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = common::summary(&run);
    common::assert_one_fate_each(&summary, PARTS);
    assert_one_record_each(&summary, PARTS);
    assert!(summary.parts.placed >= PARTS - 2, "{:?}", summary.parts);
    // The journal goes on where it stopped: one end per part.
    assert_one_end_each(&run, PARTS);
    // A part the journal recirculated (the one under way when the cell stopped) is
    // recirculated in the summary too, though the resumed launcher never saw its plan.
    let recirculated = journal(&run).iter().filter(|e| e["event"] == "recirculated").count();
    assert_eq!(summary.parts.recirculated, recirculated as u64, "{:?}", summary.parts);

    // The loop figures cover the whole run: the resumed launcher numbered its processes on
    // from the first half's, and added up both halves' stats files.
    let sims = stats_of(&dir, "sim");
    assert_eq!(sims.iter().map(|s| s.0).collect::<Vec<_>>(), [1, 2], "{sims:?}");
    let ticks: u64 = sims.iter().map(|(_, s)| s.sim.as_ref().unwrap().ticks).sum();
    assert!(first_sim.ticks > 0 && ticks > first_sim.ticks, "{sims:?}");
    assert_eq!(summary.sim.ticks, ticks, "{:?}", summary.sim);
    assert_eq!(summary.sim.parts, PARTS, "every part brought, by one half or the other");
    let servo_ticks: u64 = stats_of(&dir, "servo")
        .iter()
        .map(|(_, s)| s.servo.unwrap().ticks)
        .sum();
    assert_eq!(summary.servo.ticks, servo_ticks);
    assert!(
        summary.sim.ticks.abs_diff(servo_ticks) <= 2,
        "lock-step: {:?} {:?}",
        summary.sim,
        summary.servo
    );

    // Resuming needs a sort run with a journal.
    let out = Command::new(common::bin("launch"))
        .arg("--resume")
        .arg(tmp.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let launch = RunDir::new(tmp.path()).launch();
    assert!(String::from_utf8_lossy(&out.stderr).contains(&launch.display().to_string()));
}

#[test]
fn a_servo_killed_in_real_time_is_restarted_and_the_loop_figures_add_up() {
    // One cell at a time: a real-time loop needs the machine.
    let _alone = common::alone();
    const PARTS: u64 = 4;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("servo-killed");
    let dir = RunDir::new(&run);
    let (mut child, _) = launch_and_wait(
        &["--scenario", "sort", "--parts", &PARTS.to_string(), "--realtime"],
        &run,
    );
    // Once a part ended and the servo wrote its figures, it is killed.
    wait_until("a record", || records(&run) >= 1);
    wait_until("the servo's stats", || dir.stats("servo", 1).exists());
    let servo = dir.read_pids().unwrap()["servo"];
    assert!(Command::new("kill")
        .args(["-KILL", &servo.to_string()])
        .status()
        .unwrap()
        .success());
    // The launcher restarts it, the new one with a stats file of its own.
    wait_until("the restarted servo's stats", || dir.stats("servo", 2).exists());
    assert_ne!(
        dir.read_pids().unwrap()["servo"],
        servo,
        "pids.json names the new servo"
    );
    assert_eq!(child.wait().unwrap().code(), Some(0), "the sort goes on and ends");

    let summary = common::summary(&run);
    common::assert_one_fate_each(&summary, PARTS);
    let fault = &summary.faults[0];
    assert_eq!(
        (fault.process.as_str(), summary.faults.len()),
        ("servo", 1),
        "{:?}",
        summary.faults
    );
    assert!(fault.recovered_ms.is_some(), "{fault:?}");
    assert_eq!(fault.detected_ms, None, "not killed by the launcher: {fault:?}");

    // The killed servo left the figures it had at its last rewrite (at most a second old); its
    // successor's, written as it stopped, are whole.
    let servos = stats_of(&dir, "servo");
    assert_eq!(
        servos.iter().map(|s| (s.0, s.1.stopped)).collect::<Vec<_>>(),
        [(1, false), (2, true)]
    );
    let servo_ticks: u64 = servos.iter().map(|(_, s)| s.servo.unwrap().ticks).sum();
    assert_eq!(summary.servo.ticks, servo_ticks);
    // Every tick of the simulator was answered by one servo or the other, or missed: the ticks
    // add up but for what the killed one's last second of rewrites lost.
    let sim = &summary.sim;
    let answered = servo_ticks + sim.deadline_misses;
    eprintln!(
        "{} sim ticks: {servo_ticks} answered by 2 servos + {} missed = {answered}; max late {:.0} µs",
        sim.ticks, sim.deadline_misses, sim.max_late_us
    );
    assert!(answered <= sim.ticks + 5, "{sim:?} {:?}", summary.servo);
    assert!(answered + 1100 >= sim.ticks, "{sim:?} {:?}", summary.servo);
    assert!(sim.deadline_misses > 0, "the servo was dead a while: {sim:?}");
}

#[test]
fn a_recorder_killed_mid_run_is_restarted_and_its_recording_keeps_what_it_wrote() {
    // One cell at a time: on 2 cores, cells side by side slow each other down several times.
    let _alone = common::alone();
    const PARTS: u64 = 8;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("recorded");
    let dir = RunDir::new(&run);
    let (mut child, _) = launch_and_wait(&["--scenario", "sort", "--parts", &PARTS.to_string(), "--record"], &run);
    // Killed once it has flushed a chunk (every 500 ms): what it wrote is then on disk.
    let flushed = || {
        throwcell_rundir::recording::Recording::read(&dir.recording())
            .ok()
            .and_then(|r| r.samples::<throwcell_bus::topics::ArmState>().ok())
            .is_some_and(|s| !s.is_empty())
    };
    wait_until("three records and a chunk recorded", || records(&run) >= 3 && flushed());
    let recorder = dir.read_pids().unwrap()["record"];
    assert!(Command::new("kill")
        .args(["-KILL", &recorder.to_string()])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "the run goes on without it and ends");
    let summary = common::summary(&run);
    common::assert_one_fate_each(&summary, PARTS);
    assert!(
        (summary.faults.iter()).any(|f| f.process == "record" && f.recovered_ms.is_some()),
        "{:?}",
        summary.faults
    );
    // One finished file with the samples from before the kill and after it: those the killed
    // recorder had not yet written (at most half a second of them) are the only ones missing.
    let rec = throwcell_rundir::recording::Recording::read(&dir.recording()).unwrap();
    assert!(!rec.cut_short && rec.recorder.is_some());
    let states = rec.samples::<throwcell_bus::topics::ArmState>().unwrap();
    let ticks: Vec<u64> = states.iter().map(|(_, s)| s.tick).collect();
    let sim_ticks = summary.sim.ticks;
    assert!(
        ticks.first().is_some_and(|&t| t <= 2),
        "from the start: {:?}",
        ticks.first()
    );
    assert!(
        ticks.last().is_some_and(|&t| t + 10 >= sim_ticks),
        "to the end: {:?} of {sim_ticks}",
        ticks.last()
    );
    let distinct: BTreeSet<u64> = ticks.iter().copied().collect();
    eprintln!("recorded {} of {sim_ticks} ticks", distinct.len());
    // The only ticks missing are one run of them: those the killed recorder had not flushed
    // and those before its successor subscribed.
    let gaps = (distinct.iter().zip(distinct.iter().skip(1)))
        .filter(|(a, b)| **b > **a + 1)
        .count();
    assert!(gaps <= 1, "{gaps} gaps in the recorded ticks");
}

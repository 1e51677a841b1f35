//! End to end: the learn scenario on the five real processes. The scheduler, which sees only
//! the camera, moves the virtual goal after every throw until the measured error meets the
//! paper's threshold; the launcher judges the result with the simulator's truth. Checks that
//! one goal is learned within the trial limit, that the learned state carries over to the next
//! run, and that a goal out of reach is reported at once.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use throwcell_rundir::RunDir;

mod common;

use common::root;

/// The paper's default goal of the shipped cell.
const GOAL: [&str; 4] = ["0", "0.4", "50", "0"];

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn learn(run: &Path, goal: [&str; 4], extra: &[&str], state: Option<&PathBuf>) -> Output {
    let mut cmd = Command::new(common::bin("launch"));
    cmd.args(["--scenario", "learn", "--goal"])
        .args(goal)
        .args(extra)
        .arg("--config")
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(run);
    if let Some(s) = state {
        cmd.arg("--state").arg(s);
    }
    cmd.output().unwrap()
}

fn lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn one_goal_is_learned_within_the_limit_and_the_next_run_resumes_from_its_state() {
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state.json");
    let first_run = RunDir::new(tmp.path().join("first"));
    let out = learn(first_run.root(), GOAL, &["--trials", "10"], Some(&state));
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = first_run.read_summary().unwrap();
    assert_eq!(summary.scenario, "learn");
    let l = summary.learn.as_ref().expect("the learn scenario's result");
    assert_eq!(l.strategy, "secant");
    assert_eq!(l.model, "release");
    assert_eq!(l.start, "fresh");
    assert_eq!(l.threshold.phi_deg, 0.1);
    let at = u64::from(l.converged_at.expect("converged by the truth"));
    assert!((1..=10).contains(&at), "converged at {at}");

    // One line per trial: the goal, the virtual goal aimed at, measured and true errors.
    let trials = lines(&first_run.outcomes());
    let measured_at = u64::from(l.measured_converged_at.unwrap());
    assert_eq!(trials.len() as u64, measured_at, "the loop stops on the measured error");
    for (i, t) in trials.iter().enumerate() {
        assert_eq!(t["trial"], i as u64 + 1);
        assert_eq!(t["goal"][2], 50.0);
        assert!(t["virtual_goal"][2].is_f64());
    }
    assert_eq!(
        trials[0]["virtual_goal"], trials[0]["goal"],
        "a fresh start aims at the goal"
    );
    assert_ne!(
        trials[1]["virtual_goal"], trials[0]["virtual_goal"],
        "the second trial aims elsewhere"
    );
    let first = trials[0]["true_error"]["phi_deg"].as_f64().unwrap();
    let last = &trials[at as usize - 1];
    for (kind, bound) in [("measured_error", 0.1), ("true_error", 0.1)] {
        let phi = last[kind]["phi_deg"].as_f64().unwrap();
        assert!(phi < bound, "{kind} φ {phi}° at the converged trial");
        assert!(last[kind]["pos_mm"].as_f64().unwrap() < 2.5);
        assert!(last[kind]["vy_mps"].as_f64().unwrap() < 0.01);
    }
    assert!(first > 1.0, "the uncorrected throw is off by {first}°");

    // The state file holds the goal; the next run starts from it.
    let saved = read_json(&state);
    assert_eq!(saved["entries"].as_array().unwrap().len(), 1);
    assert_eq!(saved["entries"][0]["converged"], true);
    let samples = saved["samples"].as_array().unwrap();
    assert_eq!(samples.len(), summary.throws.len(), "one sample per throw learned from");
    for (s, t) in samples.iter().zip(&summary.throws) {
        let aimed = s["virtual_goal"][2].as_f64().unwrap().to_degrees();
        assert!((aimed - t.virtual_goal.unwrap()[2]).abs() < 1e-9);
    }
    let again_run = RunDir::new(tmp.path().join("again"));
    let out = learn(again_run.root(), GOAL, &["--trials", "3"], Some(&state));
    let again = again_run.read_summary().unwrap();
    assert_eq!(
        again.learn.map(|l| l.start).as_deref(),
        Some("resumed"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let phi_hat = saved["entries"][0]["virtual_goal"][2].as_f64().unwrap().to_degrees();
    let resumed = lines(&again_run.outcomes());
    let aimed = resumed[0]["virtual_goal"][2].as_f64().unwrap();
    assert!(
        (aimed - phi_hat).abs() < 1e-9,
        "resumed at {aimed}°, learned {phi_hat}°"
    );

    // A goal 5 cm away, never thrown to, starts from the transfer, and its first throw lands
    // closer than the uncorrected one did.
    let near = ["0.05", "0.4", "45", "0"];
    let near_dir = RunDir::new(tmp.path().join("near"));
    let out = learn(near_dir.root(), near, &["--trials", "1"], Some(&state));
    let near_run = near_dir.read_summary().unwrap();
    assert_eq!(
        near_run.learn.as_ref().map(|l| l.start.as_str()),
        Some("transferred"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let phi = near_run.throws[0].true_error.unwrap().phi_deg;
    assert!(
        phi < first / 2.0,
        "the transferred first throw is off by {phi}° (uncorrected {first}°)"
    );
}

#[test]
fn a_goal_out_of_reach_exits_3_at_once_with_the_reachable_band() {
    let tmp = tempfile::tempdir().unwrap();
    let run = RunDir::new(tmp.path().join("run"));
    let out = learn(run.root(), ["0", "0.4", "150", "0"], &[], None);
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("out of reach") && stderr.contains("°–"), "{stderr}");
    let trials = lines(&run.outcomes());
    assert_eq!(trials.len(), 1, "one plan tried, nothing thrown");
    assert_eq!(trials[0]["thrown"], false);
}

#[test]
fn learn_options_are_checked() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(common::bin("launch"))
        .args(["--goal", "0", "0.4", "50", "0", "--strategy", "paper", "--run-dir"])
        .arg(tmp.path().join("run"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--scenario learn"));
    let bad = tmp.path().join("bad.json");
    std::fs::write(&bad, "{\"format\": 9, \"entries\": []}").unwrap();
    let out = learn(&tmp.path().join("run2"), GOAL, &[], Some(&bad));
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bad.json") && stderr.contains("format 9"), "{stderr}");
    assert!(!RunDir::new(tmp.path().join("run2")).pids().exists(), "nothing started");
}

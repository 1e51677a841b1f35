//! The learning loop on the real processes, side by side: `cargo bench --bench learning`.
//!
//! On five goals spread over the workspace, and two whose orientation the ideal model also
//! reaches, it runs `throwcell-launch --scenario learn` (lock-step,
//! at most 10 trials, seed 1) with
//! - the paper's update (27), K = I, and the ideal flight model (eq 11);
//! - the paper's update with the release model;
//! - the default strategy (secant) with the release model, every goal fresh;
//! - the default strategy with the release model and one learning state kept across the five
//!   goals in the order listed (`--state`), as the cell learns: each goal after the first
//!   starts from what was learned at the ones before it (the transfer);
//!
//! then, with the state of all five, the first throw at three goals at least 5 cm from every
//! learned one, beside the first throw there without a state. Convergence is judged with the
//! simulator's truth (`converged_at`: measured and true errors both under the threshold). It
//! prints a table and writes `target/bench/learning.json`.

#[path = "../tests/common/mod.rs"]
mod common;

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The learned goals: x m, y m, φ°, ẏ m/s (φ inside `throwcell-planner reach` there).
const GOALS: [[f64; 4]; 5] = [
    [-0.2, 0.42, 50.0, -1.0],
    [-0.12, 0.5, 30.0, -0.5],
    [0.1, 0.35, 20.0, -0.3],
    [0.05, 0.5, 10.0, 0.0],
    [-0.05, 0.4, 40.0, -0.8],
];

/// Goals whose orientation both models reach: the ideal model's band and the release
/// model's are disjoint at most landing points (see `throwcell-planner reach`).
const SHARED_GOALS: [[f64; 4]; 2] = [[-0.2, 0.42, -80.0, -1.0], [-0.05, 0.4, -110.0, -0.8]];

/// Goals never thrown to, each at least 5 cm from every learned goal.
const NEW_GOALS: [[f64; 4]; 3] = [
    [0.05, 0.42, 30.0, -0.4],
    [-0.2, 0.5, 35.0, -0.3],
    [0.1, 0.46, 15.0, -0.2],
];

const TRIALS: u32 = 10;

struct Variant {
    name: &'static str,
    strategy: &'static str,
    model: &'static str,
    /// One learning state kept across the five goals, in order.
    memory: bool,
}

const VARIANTS: [Variant; 4] = [
    Variant {
        name: "paper, ideal model",
        strategy: "paper",
        model: "ideal",
        memory: false,
    },
    Variant {
        name: "paper, release model",
        strategy: "paper",
        model: "release",
        memory: false,
    },
    Variant {
        name: "secant, release model",
        strategy: "secant",
        model: "release",
        memory: false,
    },
    Variant {
        name: "secant + memory",
        strategy: "secant",
        model: "release",
        memory: true,
    },
];

/// One learn run; its exit code and summary.
fn learn(
    dir: &Path,
    config: &Path,
    goal: &[f64; 4],
    strategy: &str,
    trials: u32,
    state: Option<&Path>,
) -> (Option<i32>, Value) {
    let _ = std::fs::remove_dir_all(dir);
    let mut cmd = Command::new(common::bin("launch"));
    cmd.args(["--scenario", "learn", "--seed", "1", "--strategy", strategy])
        .args(["--trials", &trials.to_string()])
        .arg("--config")
        .arg(config)
        .arg("--run-dir")
        .arg(dir)
        .arg("--goal")
        .args(goal.map(|g| g.to_string()));
    if let Some(s) = state {
        cmd.arg("--state").arg(s);
    }
    let out = cmd.output().expect("the launcher runs");
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .unwrap_or_else(|_| panic!("no summary for {goal:?}: {}", String::from_utf8_lossy(&out.stderr)));
    (
        out.status.code(),
        serde_json::from_str(&text).expect("summary.json parses"),
    )
}

/// The errors of a summary's last (or first) trial: [measured φ°, true φ°, true pos mm].
fn errors(s: &Value, last: bool) -> [f64; 3] {
    let throws = s["throws"].as_array().cloned().unwrap_or_default();
    let t = if last { throws.last() } else { throws.first() };
    let f = |k: &str, f: &str| t.and_then(|t| t[k][f].as_f64()).unwrap_or(f64::NAN);
    [
        f("measured_error", "phi_deg"),
        f("true_error", "phi_deg"),
        f("true_error", "pos_mm"),
    ]
}

/// Where the runs go: the shipped configuration with each flight model, and the learning
/// state kept across goals.
struct Work {
    dir: PathBuf,
    release: PathBuf,
    ideal: PathBuf,
    state: PathBuf,
}

impl Work {
    /// Writes the configurations into `target/bench/learning-runs` and removes the state a
    /// former run kept.
    fn prepare(root: &Path) -> Self {
        let dir = root.join("target/bench/learning-runs");
        std::fs::create_dir_all(&dir).expect("target/bench is writable");
        let shipped = std::fs::read_to_string(root.join("ops/cell.toml")).expect("ops/cell.toml");
        let config = |model: &str| {
            let path = dir.join(format!("cell-{model}.toml"));
            let text = shipped.replacen("model = \"release\"", &format!("model = \"{model}\""), 1);
            std::fs::write(&path, text).expect("config written");
            path
        };
        let (release, ideal) = (config("release"), config("ideal"));
        let state = dir.join("learned.json");
        let _ = std::fs::remove_file(&state);
        Work {
            dir,
            release,
            ideal,
            state,
        }
    }

    /// The configuration with flight model `model`.
    fn config(&self, model: &str) -> &Path {
        if model == "ideal" {
            &self.ideal
        } else {
            &self.release
        }
    }
}

/// Runs variant `v` at each of its goals, printing a row for each and the variant's summary;
/// returns each goal's figures.
fn learn_variant(work: &Work, v: &Variant) -> Vec<Value> {
    let mut rows = Vec::new();
    let mut converged = Vec::new();
    let goals: Vec<&[f64; 4]> = match v.memory {
        true => GOALS.iter().collect(),
        false => GOALS.iter().chain(&SHARED_GOALS).collect(),
    };
    for (i, goal) in goals.into_iter().enumerate() {
        let keep = v.memory.then_some(work.state.as_path());
        let memory = if v.memory { "-memory" } else { "" };
        let dir = work.dir.join(format!("{}-{}{memory}-{i}", v.strategy, v.model));
        let (code, s) = learn(&dir, work.config(v.model), goal, v.strategy, TRIALS, keep);
        let at = s["converged_at"].as_u64();
        let [m, t, p] = errors(&s, true);
        let verdict = match (at, code) {
            (Some(n), _) => n.to_string(),
            (None, Some(3)) => "unplannable".into(),
            (None, _) => "no".into(),
        };
        println!(
            "{:<24} {:<30} {:>11} {:>13.3} {:>11.3} {:>11.2}",
            v.name,
            format!("{goal:?}"),
            verdict,
            m,
            t,
            p
        );
        converged.push(at);
        let trials: Vec<Value> = s["throws"]
            .as_array()
            .cloned()
            .unwrap_or_default()
            .iter()
            .map(|t| {
                json!({"trial": t["trial"], "virtual_goal": t["virtual_goal"],
                       "measured_error": t["measured_error"], "true_error": t["true_error"]})
            })
            .collect();
        rows.push(json!({
            "strategy": v.strategy, "model": v.model, "memory": v.memory, "goal": goal,
            "start": s["start"], "converged_at": at, "out_of_reach": code == Some(3), "final": {"measured_phi_deg": m, "true_phi_deg": t, "true_pos_mm": p},
            "trials": trials,
        }));
    }
    let n = converged.iter().flatten().count();
    let throws: u64 = converged.iter().flatten().sum();
    println!(
        "{:<24} {n} of {} goals converged, {:.1} throws on average where they did\n",
        v.name,
        converged.len(),
        throws as f64 / n.max(1) as f64
    );
    rows
}

/// The first throw at each new goal without a state and from a copy of the state learned
/// with memory, printing a row for each; returns each goal's figures.
fn transfer(work: &Work) -> Vec<Value> {
    println!("transfer: the first throw at a new goal, from the learned state and without it");
    println!(
        "{:<30} {:>16} {:>16} {:>12}",
        "goal (x, y, φ°, ẏ)", "fresh true φ°", "learned true φ°", "start"
    );
    let mut transfer = Vec::new();
    for (i, goal) in NEW_GOALS.iter().enumerate() {
        let (_, fresh) = learn(
            &work.dir.join(format!("fresh-{i}")),
            work.config("release"),
            goal,
            "secant",
            1,
            None,
        );
        // A copy, so that the transfer runs do not learn from each other.
        let copy = work.dir.join(format!("transfer-{i}.json"));
        let _ = std::fs::copy(&work.state, &copy);
        let (_, moved) = learn(
            &work.dir.join(format!("transfer-{i}")),
            work.config("release"),
            goal,
            "secant",
            1,
            Some(&copy),
        );
        let (f, t) = (errors(&fresh, false)[1], errors(&moved, false)[1]);
        println!(
            "{:<30} {f:>16.3} {t:>16.3} {:>12}",
            format!("{goal:?}"),
            moved["start"].as_str().unwrap_or("?")
        );
        transfer.push(
            json!({"goal": goal, "fresh_true_phi_deg": f, "transferred_true_phi_deg": t,
                             "start": moved["start"]}),
        );
    }
    transfer
}

fn main() {
    let root = common::root();
    let work = Work::prepare(&root);
    println!("learning on the real processes: at most {TRIALS} trials, lock-step, seed 1");
    println!(
        "{:<24} {:<30} {:>11} {:>13} {:>11} {:>11}",
        "strategy", "goal (x, y, φ°, ẏ)", "converged", "meas. φ err°", "true φ err°", "true pos mm"
    );
    let rows: Vec<Value> = VARIANTS.iter().flat_map(|v| learn_variant(&work, v)).collect();
    let transfer = transfer(&work);
    let out = root.join("target/bench/learning.json");
    let doc = json!({"trials": TRIALS, "seed": 1, "learn": rows, "transfer": transfer});
    std::fs::write(&out, serde_json::to_string_pretty(&doc).unwrap_or_default()).expect("learning.json written");
    println!("wrote {}", out.display());
}

//! `throwcell-planner once` and `reach` as a user runs them: output, exit codes and bad input.

use serde_json::Value;
use std::process::{Command, Output};

fn planner(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_throwcell-planner"))
        .args(args)
        .output()
        .expect("the planner runs")
}

/// `once` for the paper's goal with the config at `path`, as JSON.
fn paper_goal_with_config(path: &str) -> Output {
    planner(&["once", "--goal", "0", "0.4", "150", "0", "--json", "--config", path])
}

fn json_of(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)))
}

/// A file in this test process's temporary directory, which is removed when the tests end.
fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    let dir = DIR.get_or_init(|| {
        tempfile::Builder::new()
            .prefix("throwcell-cli-")
            .tempdir()
            .expect("a temporary directory")
    });
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("a temporary file");
    path
}

#[test]
fn paper_goal_json_has_every_field() {
    // The paper's goal is reachable under the paper's instantaneous release.
    let ideal = temp_file("ideal.toml", "[flight]\nmodel = \"ideal\"\n");
    let out = paper_goal_with_config(ideal.to_str().unwrap());
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json_of(&out);
    for key in [
        "goal",
        "release",
        "theta0",
        "release_time",
        "dt",
        "control_points",
        "margins",
        "dense_margins",
        "objective",
        "starts",
        "successful_starts",
        "solve_ms",
        "braking",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    for key in ["theta", "theta_dot", "radius", "flight_time"] {
        assert!(v["release"][key].is_f64(), "release.{key}");
    }
    for key in ["N", "MA", "MB", "theta", "theta_dot", "tau"] {
        assert!(
            v["margins"][key].is_f64() && v["dense_margins"][key].is_f64(),
            "margin {key}"
        );
    }
    assert_eq!(v["control_points"].as_array().unwrap().len(), 13);
    assert_eq!(v["starts"], 32);
    let theta_dot = v["release"]["theta_dot"].as_f64().unwrap();
    assert!((9.2..=9.4).contains(&theta_dot));
    assert!(v["braking"]["separation_force"].as_f64().unwrap() < 0.0);
    assert_eq!(v["flight_model"], "ideal");
    // The paper's release (θ̇_t 9.32 rad/s) lies where φ grows with θ̇_t along the landing
    // curve: the planner takes that branch.
    assert_eq!(v["release"]["branch"], "rising", "{v}");
    assert!(v["release"]["branch_slope"].as_f64().unwrap() > 0.0, "{v}");
}

#[test]
fn release_model_plans_a_reachable_goal_and_names_its_branch() {
    let out = planner(&["once", "--goal", "0", "0.4", "50", "0", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json_of(&out);
    assert_eq!(v["flight_model"], "release");
    // Under the release model no admissible release reaches φ 50° at (0, 0.4) on a rising
    // stretch of the landing curve (dφ/dθ̇_t ≈ −0.31 rad per rad/s where it plans).
    assert_eq!(v["release"]["branch"], "falling", "{v}");
    let slope = v["release"]["branch_slope"].as_f64().unwrap();
    assert!((-0.5..-0.1).contains(&slope), "{v}");
    assert!(v["release"]["goal_residual"].as_f64().unwrap() < 0.01);
}

#[test]
fn orientation_out_of_reach_exits_3_and_names_the_reachable_band() {
    let out = planner(&["once", "--goal", "0", "0.4", "150", "0", "--json"]);
    assert_eq!(out.status.code(), Some(3));
    let v = json_of(&out);
    assert_eq!(v["error"]["kind"], "orientation_out_of_reach");
    let message = v["error"]["message"].as_str().unwrap();
    assert!(
        message.starts_with("φ 150° is out of reach at (0, 0.4, ẏ 0): this cell reaches "),
        "{message}"
    );
}

#[test]
fn reach_prints_the_band_that_once_plans_in() {
    let out = planner(&["reach", "--at", "0", "0.4", "0", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json_of(&out);
    assert_eq!(v["at"], serde_json::json!([0.0, 0.4, 0.0]));
    let intervals = v["intervals"].as_array().unwrap();
    let inside = |deg: f64| {
        intervals
            .iter()
            .any(|i| i["phi_min_deg"].as_f64().unwrap() <= deg && deg <= i["phi_max_deg"].as_f64().unwrap())
    };
    assert!(inside(50.0) && !inside(150.0), "{v}");
    let text = String::from_utf8_lossy(&planner(&["reach", "--at", "0", "0.4", "0"]).stdout).into_owned();
    assert!(text.contains("°–"), "{text}");
    assert_eq!(planner(&["reach", "--at", "0", "nan", "0"]).status.code(), Some(2));
    assert_eq!(planner(&["reach", "--at", "0", "0.4"]).status.code(), Some(2));
}

#[test]
fn human_summary_names_the_release() {
    let out = planner(&["once", "--goal", "0", "0.4", "50", "0", "--starts", "4"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("release") && text.contains("braking") && text.contains("/4 starts"),
        "{text}"
    );
}

#[test]
fn unreachable_goal_exits_3_and_names_the_limit() {
    let out = planner(&["once", "--goal", "0", "3", "90", "0", "--json"]);
    assert_eq!(out.status.code(), Some(3));
    let v = json_of(&out);
    let kind = v["error"]["kind"].as_str().unwrap();
    assert!(kind == "speed_beyond_limit" || kind == "radius_beyond_arm", "{v}");
    let message = v["error"]["message"].as_str().unwrap();
    assert!(message.contains("θ̇_max") || message.contains("radius"), "{message}");
}

#[test]
fn non_finite_goal_is_bad_input() {
    for bad in ["nan", "inf", "-inf", "x"] {
        let out = planner(&["once", "--goal", "0", bad, "150", "0", "--json"]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--goal"), "{bad}: {err}");
    }
}

#[test]
fn malformed_arguments_are_bad_input() {
    for args in [
        &["once", "--goal", "0", "0.4", "150"][..],
        &["once"][..],
        &["once", "--goal", "0", "0.4", "150", "0", "--starts", "many"][..],
        &["twice"][..],
    ] {
        let out = planner(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
    let out = planner(&["once", "--goal", "0", "0.4", "150", "0", "--starts", "0", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(json_of(&out)["error"]["message"].as_str().unwrap().contains("starts"));
}

#[test]
fn malformed_config_names_the_field() {
    let cases = [
        ("unknown.toml", "[arm]\ninertai = 0.06\n", "inertai"),
        ("type.toml", "[arm]\ntau_max = \"lots\"\n", "tau_max"),
        ("nan.toml", "[part]\nmass = nan\n", "part.mass"),
        ("range.toml", "[planner]\ndt_max = -1.0\n", "planner.dt_max"),
        ("syntax.toml", "[arm\n", "arm"),
        (
            "release.toml",
            "[release]\nstopper_friction = -1.0\n",
            "release.stopper_friction",
        ),
    ];
    for (name, text, field) in cases {
        let path = temp_file(name, text);
        let out = paper_goal_with_config(path.to_str().unwrap());
        assert_eq!(out.status.code(), Some(2), "{name}");
        let v = json_of(&out);
        let message = v["error"]["message"].as_str().unwrap();
        assert!(message.contains(field), "{name}: {message}");
    }
    let out = planner(&[
        "once",
        "--goal",
        "0",
        "0.4",
        "150",
        "0",
        "--config",
        "/nonexistent/cell.toml",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/cell.toml"));
}

#[test]
fn shipped_config_plans_like_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../ops/cell.toml");
    let a = json_of(&planner(&[
        "once", "--goal", "0", "0.4", "50", "0", "--json", "--config", path,
    ]));
    let b = json_of(&planner(&["once", "--goal", "0", "0.4", "50", "0", "--json"]));
    assert_eq!(a["control_points"], b["control_points"]);
}

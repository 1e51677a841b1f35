//! End to end: the sort learns each goal's throw with the learning loop of section V-B, the
//! secant included, and its learned state says what happened. A real sort on the five
//! processes (lock-step): every goal the state calls converged had its last measured throw
//! within the threshold, and a goal learned over several throws has slopes the throws showed
//! (the paper's update with K = I keeps them at 1).

use serde_json::Value;
use throwcell_rundir::RunDir;

mod common;

/// The shipped cell's threshold (`[learn]`): 2.5 mm, 0.1°, 0.01 m/s.
const THRESHOLD: [f64; 3] = [2.5, 0.1, 0.01];

#[test]
fn the_sort_learns_with_the_secant_and_converges_only_where_the_last_throw_met_the_threshold() {
    const PARTS: u64 = 30;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("sort");
    let summary = common::launch_parts("sort", PARTS, &run);
    common::assert_one_fate_each(&summary, PARTS);
    let learned: Value = serde_json::from_str(&std::fs::read_to_string(RunDir::new(&run).learned()).unwrap()).unwrap();
    let records: Vec<Value> = std::fs::read_to_string(RunDir::new(&run).outcomes())
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let entries = learned["entries"].as_array().unwrap();
    assert!(!entries.is_empty(), "the sort learned from its throws: {learned}");
    let f = |v: &Value| v.as_f64().unwrap();
    for e in entries {
        let goal: Vec<f64> = e["goal"].as_array().unwrap().iter().map(f).collect();
        // The throws to this goal that the camera measured, in order (records give φ in degrees).
        let same = |r: &&Value| {
            let g: Vec<f64> = r["goal"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap_or(f64::NAN))
                .collect();
            (g[0] - goal[0]).abs() < 1e-3
                && (g[1] - goal[1]).abs() < 1e-3
                && (g[2].to_radians() - goal[2]).abs() < 0.1f64.to_radians()
                && (g[3] - goal[3]).abs() < 0.01
        };
        let measured: Vec<&Value> = records
            .iter()
            .filter(same)
            .filter(|r| r["measured"].is_array())
            .collect();
        let throws = e["throws"].as_u64().unwrap() as usize;
        assert!(
            throws <= measured.len(),
            "{e}: {throws} throws learned from, {} measured",
            measured.len()
        );
        if e["converged"] == true {
            let last = measured
                .last()
                .unwrap_or_else(|| panic!("{e}: converged without a throw"));
            let err = &last["measured_error"];
            let norms = [f(&err["pos_mm"]), f(&err["phi_deg"]), f(&err["vy_mps"])];
            assert!(
                norms.iter().zip(THRESHOLD).all(|(n, t)| *n < t + 1e-9),
                "{e} is converged, but its last throw was off by {norms:?}: {last}"
            );
        }
    }
    // The secant: a goal learned over two throws or more whose slopes the throws moved.
    let secant = entries
        .iter()
        .any(|e| e["throws"].as_u64().unwrap() >= 2 && e["slope"].as_array().unwrap().iter().any(|s| f(s) != 1.0));
    assert!(secant, "no goal learned a slope: {learned}");
}

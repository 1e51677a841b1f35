//! End to end: the sort scenario on the five real processes. The scheduler assigns each part
//! of the conveyor to a free nest of the shipped cell's pallets, picks its ẏ for a clear
//! flight and journals every decision; the simulator's pockets catch the parts, and the
//! launcher judges where each came to rest by the simulator's truth.

use serde_json::Value;
use std::collections::BTreeMap;
use std::process::Command;

mod common;

use common::root;

#[test]
fn a_sort_places_parts_in_their_own_nests_and_loses_none() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("sort");
    let out = Command::new(common::bin("launch"))
        .args(["--scenario", "sort", "--parts", "4", "--config"])
        .arg(root().join("ops/cell.toml"))
        .arg("--run-dir")
        .arg(&run)
        .output()
        .unwrap();
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{summary}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(summary["scenario"], "sort");
    let parts = &summary["parts"];
    assert_eq!(parts["total"], 4);
    assert_eq!(parts["lost"], 0, "every part has a fate");
    let fates: u64 = ["placed", "misplaced", "dropped", "rejected", "recirculated"]
        .iter()
        .map(|f| parts[f].as_u64().unwrap())
        .sum();
    assert_eq!(fates, 4, "each part is counted once: {parts}");
    assert_eq!(parts["misplaced"], 0, "no part rests in a nest that is not its own");
    assert!(parts["placed"].as_u64().unwrap() >= 2, "{parts}");
    // Three nests: the fourth part finds none free and goes to the reject bin with its reason.
    assert_eq!(parts["rejected"], 1, "{parts}");

    // Every part placed by the truth rests in the nest it was assigned to, within 5°.
    for t in summary["throws"].as_array().unwrap() {
        if t["caught"] == true {
            assert_eq!(t["nest"], t["assigned_nest"], "{t}");
            assert!(t["seat_error_deg"].as_f64().unwrap() <= 5.0, "{t}");
        }
    }
    assert!(summary["min_clearance_mm"].as_f64().unwrap() > 0.0, "{summary}");
    assert_eq!(summary["nests"].as_array().unwrap().len(), 3);

    // The journal: one JSON line per event, exactly one end per part.
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    let mut ends: BTreeMap<u64, u32> = BTreeMap::new();
    for line in journal.lines() {
        let e: Value = serde_json::from_str(line).unwrap();
        let end =
            ["placed", "missed", "rejected", "unmeasured", "recirculated"].contains(&e["event"].as_str().unwrap());
        if end {
            *ends.entry(e["part"].as_u64().unwrap()).or_default() += 1;
        }
    }
    assert_eq!(ends.len(), 4, "{journal}");
    assert!(ends.values().all(|&n| n == 1), "{journal}");
    assert!(journal.contains("\"no_free_nest\""), "{journal}");
}

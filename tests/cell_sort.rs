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
fn a_sort_of_mixed_parts_places_each_in_a_nest_of_its_kind_and_loses_none() {
    const PARTS: u64 = 7;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("sort");
    let out = Command::new(common::bin("launch"))
        .args(["--scenario", "sort", "--parts", &PARTS.to_string(), "--config"])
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
    assert_eq!(parts["total"], PARTS);
    assert_eq!(parts["lost"], 0, "every part has a fate");
    let fates: u64 = ["placed", "misplaced", "dropped", "rejected", "recirculated"]
        .iter()
        .map(|f| parts[f].as_u64().unwrap())
        .sum();
    assert_eq!(fates, PARTS, "each part is counted once: {parts}");
    assert_eq!(parts["misplaced"], 0, "no part rests in a nest that is not its own");
    // Three pallets of one nest each: full pallets are swapped, so every part finds a nest.
    assert!(parts["placed"].as_u64().unwrap() >= PARTS - 1, "{parts}");

    // Every part placed by the truth rests in the nest it was assigned to, within 5°.
    for t in summary["throws"].as_array().unwrap() {
        if t["caught"] == true {
            assert_eq!(t["nest"], t["assigned_nest"], "{t}");
            assert!(t["seat_error_deg"].as_f64().unwrap() <= 5.0, "{t}");
        }
    }
    assert!(summary["min_clearance_mm"].as_f64().unwrap() > 0.0, "{summary}");
    assert_eq!(summary["nests"].as_array().unwrap().len(), 3);

    // The journal: one JSON line per event, exactly one end per part; the conveyor brought
    // more than one kind, each assigned to a nest of its kind, and full pallets were swapped.
    let journal = std::fs::read_to_string(run.join("journal.jsonl")).unwrap();
    let nest_kind: BTreeMap<u64, &str> = BTreeMap::from([(1, "block"), (2, "h"), (3, "t")]);
    let mut kinds: BTreeMap<u64, String> = BTreeMap::new();
    let mut ends: BTreeMap<u64, u32> = BTreeMap::new();
    for line in journal.lines() {
        let e: Value = serde_json::from_str(line).unwrap();
        let event = e["event"].as_str().unwrap();
        if event == "arrived" {
            kinds.insert(e["part"].as_u64().unwrap(), e["kind"].as_str().unwrap().to_string());
        }
        if event == "assigned" {
            let nest = e["nest"].as_u64().unwrap();
            assert_eq!(kinds[&e["part"].as_u64().unwrap()], nest_kind[&nest], "{line}");
        }
        if ["placed", "missed", "rejected", "unmeasured", "recirculated"].contains(&event) {
            *ends.entry(e["part"].as_u64().unwrap()).or_default() += 1;
        }
    }
    assert_eq!(ends.len() as u64, PARTS, "{journal}");
    assert!(ends.values().all(|&n| n == 1), "{journal}");
    let distinct: std::collections::BTreeSet<&String> = kinds.values().collect();
    assert!(distinct.len() >= 2, "{kinds:?}");
    assert!(journal.contains("\"pallet_swapped\""), "{journal}");
}

//! End to end: the sort scenario on the five real processes. The scheduler assigns each part
//! of the conveyor to a free nest of the shipped cell's pallets, picks its ẏ for a clear
//! flight and journals every decision; the simulator's pockets catch the parts, and the
//! launcher judges where each came to rest by the simulator's truth. A layout the cell cannot
//! sort into is refused before any process starts.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};
use throwcell_rundir::RunDir;

mod common;

use common::root;

#[test]
fn a_sort_of_mixed_parts_places_each_in_a_nest_of_its_kind_and_loses_none() {
    const PARTS: u64 = 7;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("sort");
    let summary = common::launch_parts("sort", PARTS, &run);
    common::assert_one_fate_each(&summary, PARTS);
    let parts = &summary.parts;
    assert_eq!(parts.misplaced, 0, "no part rests in a nest that is not its own");
    // Three single-nest pallets a kind, each swapped once its part landed, and three parts in
    // the arm's reach: every part finds a nest.
    assert!(parts.placed >= PARTS - 1, "{parts:?}");

    // Every part placed by the truth rests in the nest it was assigned to, within 5°.
    for t in summary.throws.iter().filter(|t| t.caught) {
        assert_eq!(t.nest, t.assigned_nest, "{t:?}");
        assert!(t.seat_error_deg.unwrap() <= 5.0, "{t:?}");
    }
    let sort = summary.sort.as_ref().expect("the sort's result");
    assert!(sort.min_clearance_mm.unwrap() > 0.0, "{sort:?}");
    // The cycle is broken down, and its parts add up to the period.
    let c = sort.cycle_s.expect("a cycle of several throws");
    assert!(c.throw > 0.1 && c.braking > 0.0 && c.to_next_start > 0.0, "{c:?}");
    assert!((c.throw + c.braking + c.to_next_start - c.period).abs() < 1e-9, "{c:?}");
    assert!(
        c.waiting_for_part >= 0.0 && c.waiting_for_part <= c.to_next_start,
        "{c:?}"
    );
    // The arm's limits bound the period; less the waits for a part, the cell keeps within
    // 15 % of that bound (its moves are the quickest its servo's limits allow).
    let bound = c.bound.expect("the cycle's bound");
    assert!(bound > c.throw + c.braking && bound <= c.period, "{c:?}");
    assert!(c.period - c.waiting_for_part <= 1.15 * bound, "{c:?}");
    assert_eq!(sort.nests.len(), 9);

    // The journal: one JSON line per event, exactly one end per part; the conveyor brought
    // more than one kind, each assigned to a nest of its kind, and full pallets were swapped.
    let journal = std::fs::read_to_string(RunDir::new(&run).journal()).unwrap();
    let nest_kind: BTreeMap<u64, &str> = BTreeMap::from([
        (1, "block"),
        (2, "block"),
        (3, "block"),
        (4, "h"),
        (5, "h"),
        (6, "h"),
        (7, "t"),
        (8, "t"),
        (9, "t"),
    ]);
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

/// Launches `--scenario sort` on the shipped cell with `edit` made to its file, in `dir`;
/// with how long the launcher took.
fn sort_with(dir: &Path, edit: impl Fn(&str) -> String) -> (Output, Duration) {
    let shipped = std::fs::read_to_string(root().join("ops/cell.toml")).unwrap();
    let edited = edit(&shipped);
    assert_ne!(edited, shipped, "the edit applies");
    let config = dir.join("edited.toml");
    std::fs::write(&config, edited).unwrap();
    let launcher = common::bin("launch");
    let started = Instant::now();
    let out = Command::new(launcher)
        .args(["--scenario", "sort", "--parts", "3", "--config"])
        .arg(&config)
        .arg("--run-dir")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    (out, started.elapsed())
}

/// Asserts that the launcher exited 2 before starting anything; its stderr.
fn refused(dir: &Path, out: &Output, took: Duration) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let run = RunDir::new(dir.join("run"));
    assert!(!run.pids().exists(), "no process started: {stderr}");
    assert!(!run.output("sim").exists(), "no process started: {stderr}");
    assert!(
        took < Duration::from_secs(30),
        "refused at once, not after a run ({took:?})"
    );
    stderr
}

#[test]
fn a_nest_out_of_reach_with_its_orientation_is_refused_with_the_band_there() {
    let tmp = tempfile::tempdir().unwrap();
    // Nest 1 turned by 120°: the block is wanted at 144° (or, turned over, −36°) on the high pallet.
    let (out, took) = sort_with(tmp.path(), |c| {
        c.replacen(
            "{ id = 1, at = -0.03, kind = \"block\", turn = 0.0,",
            "{ id = 1, at = -0.03, kind = \"block\", turn = 2.0943951023931953,",
            1,
        )
    });
    let stderr = refused(tmp.path(), &out, took);
    assert!(
        stderr.contains("edited.toml: sort.pallets[0].nests[0] (pallet 1, nest 1) is out of reach"),
        "{stderr}"
    );
    assert!(stderr.contains("wants φ = 144.0° or -36.0° (symmetry 2)"), "{stderr}");
    // The band the cell lands a part with there, in degrees, over [sort]'s ẏ.
    let band = stderr.split("lands a part there with φ ").nth(1).unwrap_or_default();
    assert!(
        band.contains("°–") && band.contains("over ẏ = -2.5, -2, -1.5, -1, -0.5 m/s"),
        "{stderr}"
    );
}

#[test]
fn a_part_outline_that_is_not_a_simple_polygon_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let shape = "shape = { kind = \"rectangle\", width = 0.06, height = 0.03 }";
    // A bow-tie whose lower triangle outweighs the upper: its area and centre of mass alone pass.
    let bow = "shape = { kind = \"polygon\", vertices = [[-0.03, 0.0], [0.03, 0.0], [-0.01, 0.03], [0.01, 0.03]] }";
    let (out, took) = sort_with(tmp.path(), |c| c.replacen(shape, bow, 1));
    let stderr = refused(tmp.path(), &out, took);
    assert!(
        stderr.contains("part.shape: edges 1 and 3 of the part polygon meet: it is not a simple polygon"),
        "{stderr}"
    );
    let two = "shape = { kind = \"polygon\", vertices = [[-0.03, 0.0], [0.03, 0.0]] }";
    let (out, took) = sort_with(tmp.path(), |c| c.replacen(shape, two, 1));
    let stderr = refused(tmp.path(), &out, took);
    assert!(
        stderr.contains("part.shape: a part polygon needs at least 3 vertices, got 2"),
        "{stderr}"
    );
}

#[test]
fn overlapping_pallets_are_refused_naming_both() {
    let tmp = tempfile::tempdir().unwrap();
    // Pallet 5 moved beside pallet 1, 3.5 cm along: their slabs overlap.
    let (out, took) = sort_with(tmp.path(), |c| {
        c.replacen("pose = [-0.575, 0.38,", "pose = [-0.74, 0.31,", 1)
    });
    let stderr = refused(tmp.path(), &out, took);
    assert!(
        stderr.contains("edited.toml: sort: pallets 1 and 5 overlap"),
        "{stderr}"
    );
}

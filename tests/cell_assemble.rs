//! End to end: the assemble scenario (the paper's Fig. 11) on the five real processes. The
//! conveyor brings the H and the T in turn; the scheduler throws the H onto the fixed T's stem
//! and, once the camera saw it there, a T turned over into the H, each aimed for the steepest
//! final approach; a step the camera saw missed is thrown again after the stack is cleared.
//! The launcher judges by the simulator's truth where each part came to rest.

use serde_json::Value;
use throwcell_rundir::RunDir;

mod common;

#[test]
fn the_h_rests_on_the_fixed_ts_stem_and_the_t_in_the_h() {
    const PARTS: u64 = 6;
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("assemble");
    let summary = common::launch_parts("assemble", PARTS, &run);
    let parts = &summary.parts;
    assert_eq!(parts.total, PARTS);
    assert_eq!(parts.lost, 0, "every part has a fate: {parts:?}");
    assert_eq!(parts.misplaced, 0, "{parts:?}");
    let sort = summary.sort.as_ref().expect("the assembly's result");
    let nests = &sort.nests;
    assert_eq!(nests.len(), 2, "{nests:?}");
    assert_eq!((nests[0].kind.as_str(), nests[1].kind.as_str()), ("h", "t"));
    // The T's place is on the H's, turned over.
    assert!(nests[1].pose[1] > nests[0].pose[1], "{nests:?}");
    assert!((nests[1].pose[2].abs() - 180.0).abs() < 1e-9, "{nests:?}");

    // At least one whole stack by the truth: the T at rest in its place on the H, which rests
    // on the base; every part at rest in a place within the parts' designed clearance (3 mm,
    // `[assemble] capture`) and 5° of its goal.
    assert!(sort.assemblies_completed.unwrap() >= 1, "{sort:?}");
    let mut seated = [0, 0];
    for t in summary.throws.iter().filter(|t| t.caught) {
        let nest = t.nest.unwrap();
        assert_eq!(t.nest, t.assigned_nest, "{t:?}");
        assert!(t.seat_offset_mm.unwrap() <= 3.0, "{t:?}");
        assert!(t.seat_error_deg.unwrap() <= 5.0, "{t:?}");
        seated[nest as usize - 1] += 1;
    }
    assert!(seated[0] >= 1 && seated[1] >= 1, "{seated:?} {:?}", summary.throws);
    // The steepest approach of `[sort] y_dot`: every throw comes down at −2.5 m/s.
    let journal = std::fs::read_to_string(RunDir::new(&run).journal()).unwrap();
    for line in journal.lines().filter(|l| l.contains("\"planned\"")) {
        let e: Value = serde_json::from_str(line).unwrap();
        assert_eq!(e["goal"]["y_dot"].as_f64(), Some(-2.5), "{line}");
    }
}

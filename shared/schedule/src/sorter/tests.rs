use super::*;
use crate::clearance::ClearanceOptions;
use crate::layout::tests::{block, nest, rect};
use crate::layout::{Layout, Nest, Pallet};
use crate::sort::SortSettings;
use crate::y_dot::{Preference, YDotCandidates};
use throwcell_learn::{LearnSettings, Memory, Outcome};
use throwcell_model::{Cell, IdealFlight, Lying, SearchOptions};

/// One pallet well below a block nest the paper's arm reaches.
fn layout(at: [f64; 3]) -> Layout {
    Layout {
        kinds: vec![block()],
        pallets: vec![Pallet {
            id: 1,
            outline: rect(at[0] - 0.1, at[1] - 0.3, at[0] + 0.1, at[1] - 0.25),
            nests: vec![Nest {
                floor_tilt: 0.0,
                ..nest(1, 1, at, "block")
            }],
        }],
    }
}

fn settings() -> SortSettings {
    SortSettings {
        y_dot: YDotCandidates::List(vec![-1.0, -0.5]),
        margin: 0.0,
        preference: Preference::LargestClearance,
        clearance: ClearanceOptions::default(),
        position_tolerance: 0.01,
    }
}

fn sorter<'a>(cell: &'a Cell, model: &'a IdealFlight, at: [f64; 3]) -> Sorter<'a> {
    let run = SortRun::new(layout(at), settings()).unwrap();
    let block = Presented {
        name: "block".into(),
        lying: Lying::new(0, 0),
        turn: 0.0,
        cell,
        brakings: vec![(250.0, model)],
        symmetry: 2,
        outline: block().outline().unwrap(),
    };
    let options = PredictionOptions {
        y_dots: vec![-1.0, -0.5],
        samples: 12,
        approach: 0.0,
        search: SearchOptions {
            threads: 1,
            ..SearchOptions::default()
        },
    };
    let lessons = Lessons::new(Memory::default(), LearnSettings::default());
    Sorter::new(run, 3, vec![block], options, lessons)
}

fn events(notes: &[Note]) -> Vec<&'static str> {
    notes
        .iter()
        .filter_map(|n| match n {
            Note::Event(e) => Some(e.name()),
            _ => None,
        })
        .collect()
}

/// A goal the ideal flight reaches from above at ẏ −1 and −0.5 m/s (its band's middle).
const AT: [f64; 3] = [-0.2, 0.4, -2.1486574699568854 + std::f64::consts::PI];

#[test]
fn a_part_is_aimed_thrown_placed_and_the_next_aimed_with_what_it_taught() {
    let cell = Cell::paper();
    let model = IdealFlight::new(&cell);
    let mut s = sorter(&cell, &model, AT);
    s.prepare_nests();
    assert!(!s.prepare_one(), "every nest is prepared");
    let Action::Request(r) = s.part(1, Lying::new(0, 0)) else {
        panic!("no request: {:?}", s.take_notes());
    };
    assert_eq!(events(&s.take_notes()), ["arrived", "assigned", "planned"]);
    assert_eq!((r.goal.x, r.goal.y), (AT[0], AT[1]));
    assert_eq!(r.virtual_goal, r.goal, "nothing learned yet");
    assert_eq!(r.learned_throws, 0);
    let route = s.plan_reply(1, Ok([0.3, 10.0, 0.25, 0.4]));
    assert_eq!(
        route,
        Action::Route {
            route: Routing::Throw,
            nest: Some(1)
        }
    );
    assert_eq!(events(&s.take_notes()), ["thrown"]);
    // It lands 2 mm short and 0.5° over.
    let z = Goal {
        x: r.goal.x + 0.002,
        phi: r.goal.phi + 0.5f64.to_radians(),
        ..r.goal
    };
    let m = Measurement {
        z,
        samples: 100,
        residual_pos: 1e-4,
        residual_phi: 1e-3,
    };
    s.outcome(1, Some(&m));
    let notes = s.take_notes();
    assert_eq!(events(&notes), ["placed"]);
    assert!(
        matches!(&notes[1], Note::Learned { part: 1, kind, outcome: Outcome::Step { .. } } if kind == "block"),
        "{notes:?}"
    );
    // The next throw to the goal (its pallet swapped) aims where the loop stepped.
    s.pallet_swapped(1, 5);
    assert!(
        matches!(s.part(2, Lying::new(0, 0)), Action::Request(r2) if r2.goal == r.goal && r2.virtual_goal != r.goal
        && r2.learned_throws == 1)
    );
    s.take_notes();
    s.outcome(1, Some(&m));
    assert!(matches!(s.take_notes()[..], [Note::PassedOver { part: Some(1), .. }]));
    assert!(!s.done());
}

#[test]
fn a_kind_the_cell_does_not_know_and_a_refused_plan_are_rejected() {
    let cell = Cell::paper();
    let model = IdealFlight::new(&cell);
    let mut s = sorter(&cell, &model, AT);
    let reject = |nest| Action::Route {
        route: Routing::Reject,
        nest,
    };
    assert_eq!(s.part(1, Lying::new(7, 0)), reject(None));
    assert_eq!(events(&s.take_notes()), ["arrived", "rejected"]);
    assert!(matches!(s.part(2, Lying::new(0, 0)), Action::Request(_)));
    s.take_notes();
    // The planner cannot reach the nest: the part gives it up, and the nest waits for a swap.
    assert_eq!(s.plan_reply(2, Err(vec![[0.0, 1.0]])), reject(Some(1)));
    assert_eq!(events(&s.take_notes()), ["rejected"]);
    // A part that never came is not recirculated; a swap heard twice is passed over.
    s.off_the_line(9);
    s.pallet_swapped(1, 5);
    s.pallet_swapped(1, 5);
    let notes = s.take_notes();
    assert_eq!(events(&notes), ["pallet_swapped"]);
    assert!(matches!(notes[1], Note::PassedOver { part: None, .. }));
}

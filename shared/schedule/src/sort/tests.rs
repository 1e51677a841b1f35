use super::*;
use crate::journal::parse_journal;
use crate::layout::tests::{block, nest, rect, t_part};
use crate::layout::{Pallet, PartKind};
use crate::y_dot::tests::ballistic;
use std::f64::consts::PI;
use throwcell_model::PartShape;

fn h_part() -> PartKind {
    PartKind {
        name: "h".into(),
        shape: PartShape::Polygon {
            vertices: vec![
                [-0.02, 0.0],
                [-0.01, 0.0],
                [-0.01, 0.01],
                [0.01, 0.01],
                [0.01, 0.0],
                [0.02, 0.0],
                [0.02, 0.03],
                [0.01, 0.03],
                [0.01, 0.02],
                [-0.01, 0.02],
                [-0.01, 0.03],
                [-0.02, 0.03],
            ],
        },
        mass: 0.02,
        symmetry: 2,
    }
}

/// Three pallets on the floor: two block nests, a T and an H nest, one block nest.
fn layout() -> Layout {
    Layout {
        kinds: vec![block(), t_part(), h_part()],
        pallets: vec![
            Pallet {
                id: 1,
                outline: rect(0.5, -0.1, 0.75, 0.0),
                nests: vec![
                    nest(11, 1, [0.55, 0.02, 0.0], "block"),
                    nest(12, 1, [0.65, 0.02, 0.0], "block"),
                ],
            },
            Pallet {
                id: 2,
                outline: rect(0.8, -0.1, 1.05, 0.0),
                nests: vec![nest(21, 2, [0.85, 0.02, 0.0], "t"), nest(22, 2, [0.95, 0.02, 0.0], "h")],
            },
            Pallet {
                id: 3,
                outline: rect(1.1, -0.1, 1.3, 0.0),
                nests: vec![nest(31, 3, [1.2, 0.02, 0.0], "block")],
            },
        ],
    }
}

fn settings() -> SortSettings {
    SortSettings {
        y_dot: YDotCandidates::Range {
            from: -3.0,
            to: -0.5,
            step: 0.25,
        },
        margin: 0.005,
        preference: Preference::LargestClearance,
        clearance: ClearanceOptions::default(),
        position_tolerance: 0.01,
    }
}

#[derive(Debug, Clone)]
enum Step {
    Arrive(u64, &'static str, f64),
    Assign(u64),
    Plan(u64, [f64; 2]),
    Throw(u64),
    See(u64, Option<[f64; 3]>),
    Recirculate(u64),
    Swap(u32),
}

const WIDE: [f64; 2] = [-3.1, 3.1];

fn script() -> Vec<Step> {
    use Step::*;
    let life = |p: u64, kind: &'static str, presentation: f64, seen: Option<[f64; 3]>| {
        vec![
            Arrive(p, kind, presentation),
            Assign(p),
            Plan(p, WIDE),
            Throw(p),
            See(p, seen),
        ]
    };
    let mut s = Vec::new();
    // Block lying turned round: the block's symmetry lets it land at φ = 0 all the same.
    s.extend(life(1, "block", PI, Some([0.552, 0.021, PI + 0.03])));
    s.extend(life(2, "t", 0.0, Some([0.85, 0.02, 0.02])));
    s.extend(life(3, "block", 0.0, Some([0.70, 0.0, 0.3])));
    s.extend([Arrive(4, "t", 0.0), Assign(4)]);
    // Two parts on their way at once.
    s.extend([
        Arrive(5, "block", 0.0),
        Assign(5),
        Arrive(6, "h", 0.0),
        Assign(6),
        Plan(6, WIDE),
        Throw(6),
    ]);
    s.extend([
        Plan(5, WIDE),
        Throw(5),
        See(5, Some([0.65, 0.02, -0.01])),
        See(6, Some([0.951, 0.02, PI])),
    ]);
    s.extend([Arrive(7, "block", 0.0), Assign(7), Recirculate(7)]);
    s.extend([Arrive(8, "block", 0.0), Assign(8), Plan(8, [1.0, 1.2])]);
    // Out of reach blocks nest 31 until its pallet is swapped.
    s.push(Swap(3));
    s.extend(life(9, "block", 0.0, None));
    s.push(Swap(2));
    s.extend(life(10, "t", 0.0, Some([0.85, 0.02, 0.05])));
    s.extend([Arrive(11, "block", 0.0), Assign(11), Arrive(12, "x", 0.0), Assign(12)]);
    s
}

/// The service's side of one step: the decision, whose event it then journals.
fn act(run: &mut SortRun, step: &Step) -> Event {
    let predict = ballistic(1.5, 0.0, 0.4, 20);
    match *step {
        Step::Arrive(p, kind, pres) => run.arrive(p, kind, pres),
        Step::Assign(p) => run.assign(p),
        Step::Plan(p, band) => run.plan(p, &PhiInterval::from_pairs(&[band]), &predict),
        Step::Throw(p) => run.thrown(p),
        Step::See(p, pose) => run.observed(p, pose),
        Step::Recirculate(p) => run.recirculate(p),
        Step::Swap(pallet) => run.pallet_swapped(pallet, 1).map(|e| e.expect("a new swap")),
    }
    .unwrap_or_else(|e| panic!("{step:?}: {e}"))
}

fn full_run() -> (SortRun, Vec<Event>) {
    let mut run = SortRun::new(layout(), settings()).unwrap();
    let events = script().iter().map(|s| act(&mut run, s)).collect();
    (run, events)
}

#[test]
fn the_scripted_run_ends_every_part_as_its_story_says() {
    let (run, _) = full_run();
    let f = run.fates();
    let no_nest = |k: &str| Fate::Rejected(Reason::NoFreeNest { kind: k.into() });
    assert_eq!(f[&1], Fate::Placed { nest: 11 });
    assert_eq!(f[&2], Fate::Placed { nest: 21 });
    assert_eq!(f[&3], Fate::Missed { nest: 12 });
    assert_eq!(f[&4], no_nest("t"));
    assert_eq!(
        f[&5],
        Fate::Placed { nest: 12 },
        "the missed part's nest was free again"
    );
    assert_eq!(f[&6], Fate::Placed { nest: 22 });
    assert_eq!(f[&7], Fate::Recirculated);
    assert!(matches!(f[&8], Fate::Rejected(Reason::OutOfReach { .. })));
    assert_eq!(f[&9], Fate::Unmeasured { nest: 31 });
    assert_eq!(f[&10], Fate::Placed { nest: 21 }, "the swapped pallet's T nest is free");
    assert_eq!(f[&11], no_nest("block"), "11 and 12 are filled, 31 blocked");
    assert_eq!(f[&12], Fate::Rejected(Reason::UnknownKind { kind: "x".into() }));
    assert_eq!(run.pallet_full(1), Ok(true));
    assert_eq!(run.pallet_full(2), Ok(false));
    let s = run.summary();
    assert_eq!((s.arrived, s.thrown, s.placed, s.missed), (12, 7, 5, 1));
    assert_eq!((s.rejected, s.unmeasured, s.recirculated, s.lost), (4, 1, 1, 0));
    assert_eq!(s.first_throw_success_rate, Some(5.0 / 7.0));
    // Placed parts are obstacles until their pallet is swapped.
    let owners: Vec<Owner> = run.obstacles().iter().map(|o| o.owner).collect();
    for o in [Owner::Placed(1), Owner::Placed(5), Owner::Placed(10), Owner::Pallet(2)] {
        assert!(owners.contains(&o), "{o:?} in {owners:?}");
    }
    assert!(!owners.contains(&Owner::Placed(2)) && !owners.contains(&Owner::Placed(6)));
}

#[test]
fn planned_goals_keep_the_margin_and_face_the_nest() {
    let (_, events) = full_run();
    let planned: Vec<(u64, Goal, Option<f64>)> = events
        .iter()
        .filter_map(|e| match e {
            Event::Planned { part, goal, clearance } => Some((*part, *goal, *clearance)),
            _ => None,
        })
        .collect();
    assert_eq!(planned.len(), 7);
    for (part, goal, clearance) in planned {
        assert!(clearance.unwrap() >= settings().margin, "part {part}");
        assert!(goal.y_dot < 0.0 && goal.phi.abs() < 1e-12, "part {part}: {goal:?}");
    }
}

#[test]
fn a_crash_at_any_event_boundary_replays_and_continues_to_the_same_run() {
    let (full, events) = full_run();
    let steps = script();
    assert_eq!(steps.len(), events.len(), "one event per decision");
    for k in 0..=events.len() {
        // The journal as written before the crash, read back from its lines.
        let text: String = events[..k].iter().map(|e| e.to_line() + "\n").collect();
        let journal = parse_journal(&text).unwrap();
        let mut run = SortRun::replay(layout(), settings(), &journal).unwrap();
        // An append retried after the crash repeats the last line: ignored.
        if let Some(last) = journal.last().filter(|e| e.part().is_some()) {
            let mut twice = journal.clone();
            twice.push(last.clone());
            assert_eq!(SortRun::replay(layout(), settings(), &twice).unwrap(), run, "k = {k}");
        }
        let mut written = journal;
        for s in &steps[k..] {
            written.push(act(&mut run, s));
        }
        assert_eq!(written, events, "k = {k}: the same decisions");
        assert_eq!(run, full, "k = {k}: the same run");
        assert_eq!(run.fates(), full.fates());
    }
    // Each part has exactly one end; no nest holds two parts between swaps.
    let mut ends: BTreeMap<u64, usize> = BTreeMap::new();
    let mut held: BTreeMap<u32, u64> = BTreeMap::new();
    let l = layout();
    for e in &events {
        if e.is_end() {
            *ends.entry(e.part().unwrap()).or_default() += 1;
        }
        match e {
            Event::Placed { part, nest, .. } => assert_eq!(held.insert(*nest, *part), None, "nest {nest}"),
            Event::PalletSwapped { pallet, .. } => l.pallet(*pallet).unwrap().nests.iter().for_each(|n| {
                held.remove(&n.id);
            }),
            _ => {}
        }
    }
    assert_eq!(ends.len(), 12);
    assert!(ends.values().all(|&n| n == 1), "{ends:?}");
    let s = full.summary();
    assert_eq!(
        s.placed + s.missed + s.rejected + s.unmeasured + s.recirculated,
        s.arrived
    );
    assert_eq!(s.lost, 0);
}

#[test]
fn out_of_order_and_second_ends_are_named_and_repeats_ignored() {
    let mut run = SortRun::new(layout(), settings()).unwrap();
    run.arrive(1, "block", 0.0).unwrap();
    assert_eq!(
        run.apply(&Event::Thrown { part: 1 }),
        Err(JournalError::OutOfOrder {
            part: 1,
            event: "thrown",
            stage: "arrived"
        })
    );
    assert_eq!(
        run.apply(&Event::Thrown { part: 2 }),
        Err(JournalError::UnknownPart {
            part: 2,
            event: "thrown"
        })
    );
    let assigned = run.assign(1).unwrap();
    assert_eq!(run.apply(&assigned), Ok(false), "a repeat of the last event");
    // Another part assigned the same nest.
    run.arrive(2, "block", 0.0).unwrap();
    let Event::Assigned { goal, .. } = assigned else {
        panic!()
    };
    assert!(matches!(
        run.apply(&Event::Assigned {
            part: 2,
            nest: 11,
            goal
        }),
        Err(JournalError::Nest { part: 2, .. })
    ));
    assert!(matches!(
        run.apply(&Event::Assigned {
            part: 2,
            nest: 21,
            goal
        }),
        Err(JournalError::WrongKind { part: 2, nest: 21, .. })
    ));
    // A pallet cannot be swapped under a part on its way.
    assert!(matches!(
        run.apply(&Event::PalletSwapped { pallet: 1, at_ns: 0 }),
        Err(JournalError::Pallet(NestError::PalletBusy { part: 1, .. }))
    ));
    run.plan(1, &PhiInterval::from_pairs(&[WIDE]), ballistic(1.5, 0.0, 0.4, 20))
        .unwrap();
    run.thrown(1).unwrap();
    assert!(matches!(
        run.apply(&Event::Placed {
            part: 1,
            nest: 12,
            pose: [0.0; 3]
        }),
        Err(JournalError::WrongNest {
            part: 1,
            nest: 12,
            assigned: 11,
            ..
        })
    ));
    let placed = run.observed(1, Some([0.55, 0.02, 0.0])).unwrap();
    assert!(matches!(placed, Event::Placed { nest: 11, .. }));
    assert_eq!(run.apply(&placed), Ok(false));
    assert_eq!(
        run.apply(&Event::Missed {
            part: 1,
            nest: 11,
            pose: None
        }),
        Err(JournalError::SecondEnd {
            part: 1,
            event: "missed",
            ended: "placed"
        })
    );
    assert!(matches!(
        run.recirculate(1),
        Err(SortError::Journal(JournalError::SecondEnd { part: 1, .. }))
    ));
    // The replay of a journal with a second end fails the same way.
    let bad = [
        Event::Arrived {
            part: 5,
            kind: "block".into(),
            presentation: 0.0,
        },
        Event::Recirculated { part: 5 },
        Event::Rejected {
            part: 5,
            reason: Reason::UnknownKind { kind: "x".into() },
        },
    ];
    assert!(matches!(
        SortRun::replay(layout(), settings(), &bad),
        Err(JournalError::SecondEnd { part: 5, .. })
    ));
}

#[test]
fn the_kinds_symmetry_decides_whether_a_turned_part_is_seated() {
    let mut run = SortRun::new(layout(), settings()).unwrap();
    let predict = ballistic(1.5, 0.0, 0.4, 20);
    for (part, kind) in [(1, "block"), (2, "t")] {
        run.arrive(part, kind, 0.0).unwrap();
        run.assign(part).unwrap();
        run.plan(part, &PhiInterval::from_pairs(&[WIDE]), &predict).unwrap();
        run.thrown(part).unwrap();
    }
    // Both seen at their nests turned half round.
    assert!(matches!(
        run.observed(1, Some([0.55, 0.02, PI])),
        Ok(Event::Placed { .. })
    ));
    assert!(matches!(
        run.observed(2, Some([0.85, 0.02, PI])),
        Ok(Event::Missed { .. })
    ));
}

#[test]
fn a_margin_no_flight_keeps_rejects_the_part_with_the_best_found() {
    let mut run = SortRun::new(
        layout(),
        SortSettings {
            margin: 0.5,
            ..settings()
        },
    )
    .unwrap();
    run.arrive(1, "block", 0.0).unwrap();
    run.assign(1).unwrap();
    let e = run
        .plan(1, &PhiInterval::from_pairs(&[WIDE]), ballistic(1.5, 0.0, 0.4, 20))
        .unwrap();
    let Event::Rejected {
        reason: Reason::NoClearPath { best, obstacle, .. },
        ..
    } = e
    else {
        panic!("{e:?}")
    };
    assert!(best < 0.5 && obstacle.is_some());
    assert_eq!(
        run.nest_state(11),
        Some(NestState::Blocked(1)),
        "no throw reaches its nest: it is not tried again"
    );
    let e = run.arrive(2, "block", 0.0).and_then(|_| run.assign(2)).unwrap();
    assert!(matches!(e, Event::Assigned { nest: 12, .. }), "{e:?}");
    let e = run.plan(2, &PhiInterval::from_pairs(&[WIDE]), |_: &Goal| None).unwrap();
    assert!(matches!(
        e,
        Event::Rejected {
            reason: Reason::Unreachable { tried: 11 },
            ..
        }
    ));
}

#[test]
fn a_part_seen_off_in_its_nests_mouth_blocks_the_nest_and_one_seen_far_frees_it() {
    let mut run = SortRun::new(layout(), settings()).unwrap();
    let throw = |run: &mut SortRun, part: u64, seen: [f64; 3]| {
        run.arrive(part, "block", 0.0).unwrap();
        let Event::Assigned { nest, .. } = run.assign(part).unwrap() else {
            panic!("part {part} not assigned")
        };
        run.plan(part, &PhiInterval::from_pairs(&[WIDE]), ballistic(1.5, 0.0, 0.4, 20))
            .unwrap();
        run.thrown(part).unwrap();
        (nest, run.observed(part, Some(seen)).unwrap())
    };
    // Nest 11 is at (0.55, 0.02, 0): seen 1 cm away and 20° off, the part may rest in it.
    let (nest, e) = throw(&mut run, 1, [0.56, 0.02, 0.35]);
    assert!(matches!(e, Event::Missed { .. }), "{e:?}");
    assert_eq!(run.nest_state(nest), Some(NestState::Blocked(1)));
    // Seen 10 cm from nest 12, it is not there: the nest is free again.
    let (nest, e) = throw(&mut run, 2, [0.75, 0.02, 0.0]);
    assert!(matches!(e, Event::Missed { .. }), "{e:?}");
    assert_eq!(run.nest_state(nest), Some(NestState::Free));
}

#[test]
fn the_first_free_nest_a_flight_reaches_is_assigned_and_a_given_up_nest_is_named() {
    let mut run = SortRun::new(layout(), settings()).unwrap();
    let wide = PhiInterval::from_pairs(&[WIDE]);
    run.arrive(1, "block", 0.0).unwrap();
    // Block nests 11, 12 (pallet 1) and 31 (pallet 3) are free, in that order.
    let free: Vec<u32> = run.free_nests(1).iter().map(|n| n.id).collect();
    assert_eq!(free, [11, 12, 31]);
    // A flight reaches nest 31 only: what `choose` says, recording nothing.
    let reaches_31 = |g: &Goal| (g.x > 1.0).then(|| ballistic(1.5, 0.0, 0.4, 20)(g)).flatten();
    let usable: Vec<u32> = run
        .free_nests(1)
        .iter()
        .filter(|n| {
            let goal = run.goal_at(1, n).unwrap();
            matches!(run.choose(1, &goal, &wide, reaches_31), Ok(Ok(_)))
        })
        .map(|n| n.id)
        .collect();
    assert_eq!(usable, [31]);
    assert_eq!(run.nest_state(11), Some(NestState::Free), "choose records nothing");
    let e = run.assign_among(1, &usable).unwrap();
    assert!(matches!(e, Event::Assigned { nest: 31, .. }), "{e:?}");
    // None usable: the first free nest, whose plan then fails and gives it up.
    run.arrive(2, "block", 0.0).unwrap();
    let e = run.assign_among(2, &[]).unwrap();
    assert!(matches!(e, Event::Assigned { nest: 11, .. }), "{e:?}");
    let e = run.plan(2, &wide, |_: &Goal| None).unwrap();
    assert!(
        matches!(
            e,
            Event::Rejected {
                reason: Reason::Unreachable { .. },
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(run.nest_blocked_by(2), Some(11));
    assert_eq!(run.nest_blocked_by(1), None);
}

#[test]
fn a_swap_told_again_is_not_a_second_swap() {
    let (mut run, events) = full_run();
    let swaps = |es: &[Event]| es.iter().filter(|e| matches!(e, Event::PalletSwapped { .. })).count();
    assert_eq!(swaps(&events), 2);
    // The script swapped pallets 3 and 2 at cell time 1 ns: heard again, nothing changes.
    assert_eq!(run.pallet_swapped(3, 1), Ok(None));
    assert_eq!(run.pallet_swapped(2, 1), Ok(None));
    // A replayed run knows the swaps too; one at another time (later, or on the clock of a
    // cell resumed after it stopped) is a swap.
    let mut replayed = SortRun::replay(layout(), settings(), &events).unwrap();
    assert_eq!(replayed.pallet_swapped(3, 1), Ok(None));
    assert!(matches!(
        replayed.pallet_swapped(3, 0),
        Ok(Some(Event::PalletSwapped { pallet: 3, at_ns: 0 }))
    ));
}

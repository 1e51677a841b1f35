//! The cell stepped without a bus: feeding, routes, pallets, throws and landings.

use crate::{Hold, Inputs, Output, Resumed, Scenario, Setup, SimCell, HANDOVER};
use std::collections::BTreeMap;
use throwcell_bus::topics::{ArmCommand, ArmLoad, ArmMode, CellLanding, ConveyorRoute, Header, Route, NO_NEST};
use throwcell_config::{Arrivals, CellConfig};

/// Two pallets of two nests each: pallet 1 holds nests 10 and 11 (the plant's 0 and 1) for
/// kind 0, pallet 2 nests 20 and 21 (2 and 3) for kind 1.
pub(crate) fn two_pallets() -> Setup {
    Setup {
        parts: 4,
        home: -0.6,
        nests: BTreeMap::from([(10, 0), (11, 1), (20, 2), (21, 3)]),
        pallets: vec![(1, vec![10, 11]), (2, vec![20, 21])],
        nest_kinds: BTreeMap::from([(10, 0), (11, 0), (20, 1), (21, 1)]),
        swap_time: 0.5,
        mix: vec![0],
        in_order: false,
        arrivals: Arrivals::OnDemand,
        buffer: 1,
        presentations: false,
        kinds: Vec::new(),
        seed: 1,
        feed_in_flight: true,
    }
}

fn cell(scenario: Scenario, parts: u64) -> SimCell {
    let (params, mut setup) = Setup::from_config(&CellConfig::default(), scenario, parts, Some(3)).unwrap();
    setup.swap_time = 0.01;
    SimCell::new(&params, setup).unwrap()
}

fn route(part: u64, way: Route, nest: Option<u32>) -> ConveyorRoute {
    ConveyorRoute {
        header: Header::default(),
        part_id: part,
        route: way.code(),
        nest: nest.unwrap_or(NO_NEST),
    }
}

fn command(tick: u64, tau: f64, mode: ArmMode) -> ArmCommand {
    ArmCommand {
        tick,
        tau,
        mode: mode.code(),
        ..ArmCommand::default()
    }
}

/// One tick with the servo's `tau` and `loads`: everything the cell did.
fn tick(c: &mut SimCell, tau: f64, mode: ArmMode, loads: &[ArmLoad]) -> Vec<Output> {
    let mut out = Vec::new();
    c.open(&mut out);
    let state = c.state();
    let cmd = command(state.tick, tau, mode);
    let input = Inputs {
        command: Some(&cmd),
        loads,
        starts: &[],
    };
    c.step(&input, &mut out);
    out
}

fn landings(out: &[Output]) -> Vec<CellLanding> {
    out.iter()
        .filter_map(|o| match o {
            Output::Landing(l) => Some(*l),
            _ => None,
        })
        .collect()
}

fn arrived(out: &[Output]) -> Vec<u64> {
    out.iter()
        .filter_map(|o| match o {
            Output::Part(p) => Some(p.part_id),
            _ => None,
        })
        .collect()
}

/// Holds the arm where it is for `ticks` ticks (the part on it waits).
fn rest(c: &mut SimCell, ticks: usize) -> Vec<Output> {
    (0..ticks).flat_map(|_| tick(c, 0.0, ArmMode::Hold, &[])).collect()
}

/// The servo's torque `t` s into an open-loop throw from rest at `theta0`: 30 rad/s² up to
/// 9.3 rad/s, then braking at 270 rad/s² to rest there, by feed-forward plus PD.
fn throw_torque(t: f64, theta0: f64, theta: f64, theta_dot: f64) -> (f64, ArmMode) {
    let (accel, speed, brake) = (30.0, 9.3, 270.0);
    let (t1, t2) = (speed / accel, speed / accel + speed / brake);
    let th1 = theta0 + 0.5 * accel * t1 * t1;
    let (th, w, a, mode) = match t {
        t if t < t1 => (theta0 + 0.5 * accel * t * t, accel * t, accel, ArmMode::Tracking),
        t if t < t2 => {
            let s = t - t1;
            (
                th1 + speed * s - 0.5 * brake * s * s,
                speed - brake * s,
                -brake,
                ArmMode::Braking,
            )
        }
        _ => (th1 + 0.5 * speed * (t2 - t1), 0.0, 0.0, ArmMode::Hold),
    };
    (0.065 * a + 400.0 * (th - theta) + 12.0 * (w - theta_dot), mode)
}

/// Loads part `part` and throws it; every tick's outputs until `until` says stop (at most 5 s).
fn throw(c: &mut SimCell, part: u64, mut until: impl FnMut(&SimCell, &[Output]) -> bool) -> Vec<Output> {
    let load = ArmLoad {
        header: Header::default(),
        part_id: part,
        radius: 0.27,
    };
    let mut all = tick(c, 0.0, ArmMode::Hold, &[load]);
    assert!(c.current.as_ref().is_some_and(|p| p.loaded), "{all:?}");
    let (t0, theta0) = (c.plant().time(), c.plant().arm().theta);
    for _ in 0..5000 {
        let arm = c.plant().arm();
        let (tau, mode) = throw_torque(c.plant().time() - t0, theta0, arm.theta, arm.theta_dot);
        let out = tick(c, tau, mode, &[]);
        let stop = until(c, &out);
        all.extend(out);
        if stop {
            return all;
        }
    }
    panic!("the throw did not end: {all:?}");
}

#[test]
fn the_conveyor_brings_a_part_and_holds_for_its_route() {
    let mut c = cell(Scenario::Throw, 2);
    let mut out = Vec::new();
    c.open(&mut out);
    assert!(matches!(
        out.as_slice(),
        [Output::Hold(Hold::Outcome), Output::Part(p), Output::Hold(Hold::Route(1))] if p.part_id == 1
    ));
    // The line is taken until the part is done: no second part, however long it waits.
    let waited = rest(&mut c, 100);
    assert!(arrived(&waited).is_empty() && landings(&waited).is_empty());
    assert_eq!((c.ticks(), c.stepped()), (100, 100));
    let s = c.state();
    assert_eq!((s.tick, s.header.throw_id), (101, 1));
    assert_eq!(
        (c.ticks(), c.stepped()),
        (101, 100),
        "a tick started is not yet stepped"
    );
    assert!(!c.finished());
}

#[test]
fn a_part_routed_off_the_line_leaves_it_and_the_next_comes() {
    let mut c = cell(Scenario::Throw, 2);
    let mut out = Vec::new();
    c.open(&mut out);
    // A route for another part changes nothing.
    c.route_held(&route(7, Route::Reject, None), &mut out);
    assert!(c.current.is_some());
    out.clear();
    c.route_held(&route(1, Route::Recirculate, None), &mut out);
    assert!(matches!(out.as_slice(), [Output::Landing(l)] if l.part_id == 1 && !l.was_thrown()));
    let next = rest(&mut c, 1);
    assert_eq!(arrived(&next), vec![2]);
    // A part routed to be thrown and never loaded leaves the line `UNTHROWN` later.
    c.route(&route(2, Route::Throw, None), &mut out);
    let waited = rest(&mut c, (crate::UNTHROWN * 1000.0) as usize + 2);
    assert!(matches!(landings(&waited).as_slice(), [l] if l.part_id == 2 && !l.was_thrown()));
    assert_eq!(c.parts(), 2);
    // Every part done: once the servo holds the arm the lock-step clock may stop.
    assert!(c.finished());
}

#[test]
fn a_part_left_on_the_arm_unthrown_leaves_the_line() {
    let mut c = cell(Scenario::Throw, 2);
    let mut out = Vec::new();
    c.open(&mut out);
    c.route(&route(1, Route::Throw, None), &mut out);
    let load = ArmLoad {
        header: Header::default(),
        part_id: 1,
        radius: 0.27,
    };
    tick(&mut c, 0.0, ArmMode::Hold, &[load]);
    assert!(c.current.as_ref().is_some_and(|p| p.loaded));
    // The arm holds it where it is and no throw comes: `UNTHROWN` after its loading it is
    // taken off.
    let theta0 = c.plant().arm().theta;
    let hold = |c: &mut SimCell, ticks: usize| -> Vec<Output> {
        (0..ticks)
            .flat_map(|_| {
                let arm = c.plant().arm();
                tick(
                    c,
                    400.0 * (theta0 - arm.theta) - 12.0 * arm.theta_dot,
                    ArmMode::Hold,
                    &[],
                )
            })
            .collect()
    };
    let before = hold(&mut c, (crate::UNTHROWN * 1000.0) as usize - 10);
    assert!(landings(&before).is_empty(), "{:?}", landings(&before));
    let waited = hold(&mut c, 20);
    assert!(
        matches!(landings(&waited).as_slice(), [l] if l.part_id == 1 && !l.was_thrown()),
        "{waited:?}"
    );
    assert!(c.current.as_ref().is_none_or(|p| p.id == 2), "the next part comes");
}

#[test]
fn a_full_pallet_is_swapped_and_its_nests_come_free() {
    let mut c = cell(Scenario::Sort, 10);
    let (pallet, nests) = c.setup.pallets[0].clone();
    let mut swapped = Vec::new();
    let mut out = Vec::new();
    c.open(&mut out);
    for (k, &nest) in nests.iter().enumerate() {
        assert_eq!(arrived(&out), vec![k as u64 + 1], "{out:?}");
        // The scheduler gives each nest of the first pallet up: it is full without a throw.
        c.route_held(&route(k as u64 + 1, Route::Reject, Some(nest)), &mut out);
        swapped.append(&mut out);
        out = rest(&mut c, 20);
    }
    swapped.append(&mut out);
    let swaps: Vec<u32> = swapped
        .iter()
        .filter_map(|o| match o {
            Output::Swapped(s) => Some(s.pallet_id),
            _ => None,
        })
        .collect();
    assert_eq!(swaps, vec![pallet]);
    assert!(nests.iter().all(|n| !c.feeder.thrown_at.contains(n)));
}

/// The kinds of the parts that arrived in `out`.
fn kinds(out: &[Output]) -> Vec<u32> {
    out.iter()
        .filter_map(|o| match o {
            Output::Part(p) => Some(p.kind),
            _ => None,
        })
        .collect()
}

#[test]
fn a_part_whose_pallets_are_being_replaced_waits_in_reach_while_later_ones_go_past() {
    let (params, mut setup) = Setup::from_config(&CellConfig::default(), Scenario::Sort, 10, Some(3)).unwrap();
    assert_eq!(setup.buffer, 3, "the shipped conveyor holds three parts in reach");
    // The blocks' three pallets (nests 1 to 3) are all given up by the first three parts,
    // blocks too: the conveyor brings blocks, blocks, blocks, blocks, an H, over and over.
    (setup.in_order, setup.mix, setup.swap_time) = (true, vec![0, 0, 0, 0, 1], 0.5);
    let mut c = SimCell::new(&params, setup).unwrap();
    let mut out = Vec::new();
    c.open(&mut out);
    for (part, nest) in [(1, 1), (2, 2), (3, 3)] {
        assert_eq!((arrived(&out), kinds(&out)), (vec![part], vec![0]), "{out:?}");
        out.clear();
        c.route_held(&route(part, Route::Reject, Some(nest)), &mut out);
        out.extend(rest(&mut c, 1));
    }
    // The fourth block waits: the H behind it comes first.
    assert_eq!((arrived(&out), kinds(&out)), (vec![4], vec![1]), "{out:?}");
    c.route_held(&route(4, Route::Reject, Some(4)), &mut out);
    // Only blocks are in reach now: none comes until a block's pallet is replaced.
    let waited = rest(&mut c, 400);
    assert!(arrived(&waited).is_empty(), "{waited:?}");
    let swapped = rest(&mut c, 200);
    let first = swapped
        .iter()
        .position(|o| matches!(o, Output::Swapped(s) if s.pallet_id == 1));
    let block = swapped.iter().position(|o| matches!(o, Output::Part(p) if p.kind == 0));
    assert!(first.is_some_and(|s| block.is_some_and(|b| s < b)), "{swapped:?}");
    assert_eq!(arrived(&swapped), vec![5]);
}

#[test]
fn a_thrown_part_is_filmed_and_its_landing_reported() {
    let mut c = cell(Scenario::Throw, 1);
    let mut out = Vec::new();
    c.open(&mut out);
    c.route_held(&route(1, Route::Throw, None), &mut out);
    let all = throw(&mut c, 1, |_, out| !landings(out).is_empty());
    let frames: Vec<_> = all
        .iter()
        .filter_map(|o| match o {
            Output::Frame(f) => Some(f),
            _ => None,
        })
        .collect();
    // Each frame with markers waits for vision first; one empty frame ends the flight.
    let holds = all.iter().filter(|o| matches!(o, Output::Hold(Hold::Frame))).count();
    assert!(holds > 10, "{} frames", frames.len());
    assert_eq!(frames.iter().filter(|f| !f.ends).count(), holds);
    assert_eq!(frames.iter().filter(|f| f.ends).count(), 1);
    let l = landings(&all)[0];
    assert_eq!((l.part_id, l.thrown, l.frames_published), (1, 1, holds as u32));
    assert!(c.current.is_none() && c.flying.is_none());
}

#[test]
fn a_flight_goes_on_in_its_own_plant_while_the_next_part_comes() {
    let mut c = cell(Scenario::Sort, 2);
    let nest = c.setup.pallets[0].1[0];
    let mut out = Vec::new();
    c.open(&mut out);
    c.route_held(&route(1, Route::Throw, Some(nest)), &mut out);
    let mut released = None;
    let all = throw(&mut c, 1, |c, _| {
        if c.flying.is_some() && released.is_none() {
            released = c.plant().released_at();
        }
        !c.settling.is_empty()
    });
    let released = released.expect("the part left the arm");
    assert!((c.plant().time() - released - HANDOVER).abs() < 1.5e-3);
    // Feeding in flight: the next part came as soon as the first left the arm.
    assert_eq!(arrived(&all), vec![2]);
    assert!(c.feeder.thrown_at.contains(&nest));
    // Its own plant takes fewer steps a tick once the part lies still in the nest.
    let resting = c.plant().params().solver.rest_steps_per_tick;
    let mut after = Vec::new();
    let mut rested = false;
    for _ in 0..3000 {
        after.extend(rest(&mut c, 1));
        rested |= c.settling().any(|own| own.last_tick_steps() == resting);
    }
    let l: Vec<_> = landings(&after).into_iter().filter(|l| l.part_id == 1).collect();
    assert!(
        matches!(l.as_slice(), [l] if l.was_thrown() && l.caught != 0),
        "{after:?}"
    );
    assert!(c.settling.is_empty());
    assert!(rested, "no resting steps before the part was at rest");
}

#[test]
fn a_resumed_feeder_goes_on_after_the_parts_brought() {
    let mut c = cell(Scenario::Sort, 5);
    let (pallet, nests) = c.setup.pallets[0].clone();
    let r = Resumed {
        arrived: 2,
        under_way: vec![2],
        taken: nests.iter().copied().collect(),
    };
    let mut out = Vec::new();
    c.resume(&r, &mut out);
    assert!(matches!(out.as_slice(), [Output::Landing(l)] if l.part_id == 2 && !l.was_thrown()));
    let next = rest(&mut c, 20);
    assert_eq!(arrived(&next), vec![3]);
    assert!(next
        .iter()
        .any(|o| matches!(o, Output::Swapped(s) if s.pallet_id == pallet)));
    assert_eq!(c.parts(), 3);
    assert_eq!(c.brought(), 1, "the resumed cell brought part 3 only");
}

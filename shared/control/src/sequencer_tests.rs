//! The sequencer against a rigid arm J θ̈ = τ − h at 1 kHz, every transition.

use super::*;
use crate::servo::Mode;
use throwcell_model::grasp;

const DT: f64 = 1e-3;

/// A constant-acceleration throw: θ from −0.57 at rest to 0.36 rad at 9.3 rad/s in 0.2 s.
fn plan(part: u64) -> ThrowPlan {
    let (dt, n) = (0.02, 10);
    let acc = 9.3 / 0.2;
    let th = |t: f64| -0.57 + 0.5 * acc * t * t;
    ThrowPlan {
        part,
        reference: ThrowReference {
            control: (0..n + 3).map(|j| th((j as f64 - 1.0) * dt)).collect(),
            dt,
            braking_deceleration: 250.0,
            radius: 0.278,
        },
        flight_time: 0.24,
    }
}

/// The arm, with an optional stop below which it cannot go (a part of the cell in its way).
struct Arm {
    cell: Cell,
    t: f64,
    theta: f64,
    theta_dot: f64,
    blocked_below: Option<f64>,
}

impl Arm {
    fn new(theta: f64) -> Arm {
        Arm {
            cell: Cell::paper(),
            t: 0.0,
            theta,
            theta_dot: 0.0,
            blocked_below: None,
        }
    }

    fn step(&mut self, tau: f64) {
        let h = grasp::arm_torque(&self.cell, self.theta, self.theta_dot, 0.0);
        self.theta_dot += (tau - h) / self.cell.arm.inertia * DT;
        self.theta += self.theta_dot * DT;
        if let Some(stop) = self.blocked_below.filter(|&s| self.theta < s) {
            self.theta = stop;
            self.theta_dot = 0.0;
        }
        self.t += DT;
    }
}

/// Runs `seconds` of ticks; every event with its tick time, and every mode.
fn run(seq: &mut Sequencer, arm: &mut Arm, seconds: f64) -> (Vec<(f64, Event)>, Vec<Mode>) {
    let (mut events, mut modes, mut tick) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..(seconds / DT).round() as usize {
        let c = seq.update(arm.t, arm.theta, arm.theta_dot, &mut tick);
        events.extend(tick.drain(..).map(|e| (arm.t, e)));
        modes.push(c.mode);
        arm.step(c.tau);
    }
    (events, modes)
}

/// Runs ticks until an event `wanted` comes (at most 10 s), keeping the events in `events`.
fn until(seq: &mut Sequencer, arm: &mut Arm, events: &mut Vec<Event>, wanted: impl Fn(&Event) -> bool) {
    for _ in 0..10_000 {
        let c = seq.update(arm.t, arm.theta, arm.theta_dot, events);
        arm.step(c.tau);
        if events.iter().any(&wanted) {
            return;
        }
    }
    panic!("never came: {events:?}");
}

fn sequencer() -> Sequencer {
    Sequencer::new(Cell::paper(), ServoSettings::default(), SequencerSettings::default())
}

fn kinds(events: &[(f64, Event)]) -> Vec<&'static str> {
    events
        .iter()
        .map(|(_, e)| match e {
            Event::Refused { .. } => "refused",
            Event::MovingToStart { .. } => "moving",
            Event::Retried { .. } => "retried",
            Event::Abandoned { .. } => "abandoned",
            Event::Load { .. } => "load",
            Event::Started { .. } => "started",
            Event::Done { .. } => "done",
            Event::Aborted { .. } => "aborted",
            Event::Withdrawn { .. } => "withdrawn",
            Event::SafeStop => "safe stop",
        })
        .collect()
}

#[test]
fn a_throw_moves_to_its_start_loads_throws_brakes_and_returns_home() {
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    seq.offer(plan(4));
    assert!(!seq.is_idle());
    let (events, modes) = run(&mut seq, &mut arm, 3.5);
    assert_eq!(kinds(&events), ["moving", "load", "started", "done"]);
    let (load_at, started_at) = (events[1].0, events[2].0);
    assert!(
        (started_at - load_at - SequencerSettings::default().settle).abs() < 1.5 * DT,
        "the part settles {} s",
        started_at - load_at
    );
    let Event::Started {
        part,
        start,
        release,
        goal,
    } = events[2].1
    else {
        unreachable!()
    };
    let p = plan(4);
    assert_eq!((part, start), (4, started_at));
    assert!((release - start - p.reference.release_time()).abs() < 1e-12);
    assert!((goal - release - p.flight_time).abs() < 1e-12);
    // The modes in order: to the start, hold, track, brake, home, hold.
    let mut phases: Vec<Mode> = modes.clone();
    phases.dedup();
    assert_eq!(
        phases,
        [
            Mode::Returning,
            Mode::Holding,
            Mode::Tracking,
            Mode::Braking,
            Mode::Returning,
            Mode::Holding
        ]
    );
    assert!(
        (arm.theta - ServoSettings::default().home).abs() < 0.01,
        "home: {}",
        arm.theta
    );
    assert_eq!(seq.servo().throws_done(), 1);
    assert!(seq.is_idle());
    assert_eq!(seq.part(), 0);
}

#[test]
fn the_part_is_reported_while_its_throw_is_under_way() {
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    seq.offer(plan(9));
    let mut events = Vec::new();
    seq.update(0.0, arm.theta, arm.theta_dot, &mut events);
    assert_eq!(seq.part(), 9);
    run(&mut seq, &mut arm, 3.5);
    assert_eq!(seq.part(), 0);
}

#[test]
fn a_start_out_of_reach_is_retried_then_abandoned() {
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.4));
    // The arm cannot go below −0.5 rad, the start is at −0.57.
    arm.blocked_below = Some(-0.5);
    seq.offer(plan(2));
    let (events, _) = run(&mut seq, &mut arm, 6.0);
    assert_eq!(kinds(&events), ["moving", "retried", "retried", "retried", "abandoned"]);
    let retries: Vec<u32> = events
        .iter()
        .filter_map(|(_, e)| match e {
            Event::Retried { retries, .. } => Some(*retries),
            _ => None,
        })
        .collect();
    assert_eq!(retries, [1, 2, 3]);
    let Event::Abandoned { theta, theta0, .. } = events[4].1 else {
        unreachable!()
    };
    assert_eq!(theta, -0.5);
    assert!((theta0 - plan(2).reference.at(0.0).0).abs() < 1e-12, "{theta0}");
    assert!(seq.is_idle(), "the next plan may come");
    // It does: once the way is free, the next throw is carried out.
    arm.blocked_below = None;
    seq.offer(plan(3));
    let (events, _) = run(&mut seq, &mut arm, 4.0);
    assert_eq!(kinds(&events), ["moving", "load", "started", "done"]);
}

#[test]
fn stale_input_stops_the_throw_safely_and_aborts_it() {
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.57));
    seq.offer(plan(5));
    let mut events = Vec::new();
    while !kinds(&events).contains(&"started") && arm.t < 2.0 {
        events.extend(run(&mut seq, &mut arm, 0.01).0);
    }
    assert_eq!(kinds(&events), ["moving", "load", "started"]);
    // 0.1 s into the throw, the inputs go stale at the measured speed.
    let started = events[2].0;
    let until = started + 0.1 - arm.t;
    let (_, modes) = run(&mut seq, &mut arm, until);
    assert_eq!(modes.last(), Some(&Mode::Tracking));
    let mut ev = Vec::new();
    let c = seq.stale(arm.theta, arm.theta_dot, &mut ev);
    assert_eq!(ev, [Event::SafeStop]);
    assert_eq!(c.mode, Mode::SafeStop);
    assert!(c.tau.abs() <= Cell::paper().arm.tau_max);
    let w = arm.theta_dot;
    assert!(w > 1.0, "the arm was moving: {w}");
    arm.step(c.tau);
    let (events, modes) = run(&mut seq, &mut arm, 1.0);
    assert_eq!(kinds(&events), ["aborted"]);
    assert_eq!(modes[0], Mode::SafeStop);
    assert_eq!(modes.last(), Some(&Mode::Holding));
    assert!(arm.theta_dot.abs() < 0.05);
    let cell = Cell::paper();
    assert!(arm.theta < cell.arm.theta_max && arm.theta > cell.arm.theta_min);
    assert_eq!(seq.servo().throws_done(), 0);
}

#[test]
fn a_plan_outside_the_limits_is_refused_without_a_move() {
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    let mut bad = plan(7);
    bad.reference.control[12] = 5.0;
    seq.offer(bad);
    let mut nan = plan(8);
    nan.flight_time = f64::NAN;
    seq.offer(nan);
    let (events, modes) = run(&mut seq, &mut arm, 0.1);
    assert_eq!(kinds(&events), ["refused", "refused"]);
    assert!(modes.iter().all(|m| *m == Mode::Holding));
    assert!(seq.is_idle());
}

#[test]
fn a_part_gone_before_its_throw_started_is_not_thrown() {
    // Queued behind another: dropped from the queue.
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    seq.offer(plan(1));
    seq.offer(plan(2));
    let mut events = Vec::new();
    assert!(seq.withdraw(2, &mut events));
    assert!(!seq.withdraw(7, &mut events), "no plan for part 7");
    let (thrown, _) = run(&mut seq, &mut arm, 7.0);
    assert_eq!(kinds(&thrown), ["moving", "load", "started", "done"]);
    // Waiting at its start for the load: given up, and the arm holds there.
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    seq.offer(plan(3));
    let mut events = Vec::new();
    until(&mut seq, &mut arm, &mut events, |e| matches!(e, Event::Load { .. }));
    events.clear();
    assert!(seq.withdraw(3, &mut events));
    assert_eq!(
        kinds(&events.drain(..).map(|e| (0.0, e)).collect::<Vec<_>>()),
        ["withdrawn"]
    );
    let (after, _) = run(&mut seq, &mut arm, 1.0);
    assert!(kinds(&after).is_empty(), "{:?}", kinds(&after));
    assert_eq!(seq.servo().throws_done(), 0);
    assert!(seq.is_idle());
    // A throw under way goes on.
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    seq.offer(plan(4));
    let mut events = Vec::new();
    until(&mut seq, &mut arm, &mut events, |e| matches!(e, Event::Started { .. }));
    assert!(!seq.withdraw(4, &mut events));
    run(&mut seq, &mut arm, 3.0);
    assert_eq!(seq.servo().throws_done(), 1);
}

#[test]
fn plans_are_thrown_in_the_order_they_came() {
    let (mut seq, mut arm) = (sequencer(), Arm::new(-0.6));
    seq.offer(plan(1));
    seq.offer(plan(2));
    let (events, _) = run(&mut seq, &mut arm, 7.0);
    let started: Vec<u64> = events
        .iter()
        .filter_map(|(_, e)| match e {
            Event::Started { part, .. } => Some(*part),
            _ => None,
        })
        .collect();
    assert_eq!(started, [1, 2]);
    assert_eq!(seq.servo().throws_done(), 2);
}

#[test]
fn an_input_watch_expires_after_silence_once_per_period() {
    let mut w = InputWatch::new(0.005);
    assert!(!w.expired(100.0), "no input yet: nothing to miss");
    w.fed(1.0);
    assert!(!w.expired(1.004));
    assert_eq!(w.silent_for(1.004), Some(1.004 - 1.0));
    assert!(w.expired(1.006));
    assert!(!w.expired(1.008), "reported once per period");
    assert!(w.expired(1.012));
    w.fed(1.013);
    assert!(!w.expired(1.015));
}

/// Cell time of the first event of kind `kind` for `part`.
fn time_of(events: &[(f64, Event)], kind: &str, part: u64) -> Option<f64> {
    events.iter().find_map(|(t, e)| {
        let p = match e {
            Event::Started { part, .. } | Event::Done { part } | Event::MovingToStart { part, .. } => *part,
            _ => return None,
        };
        (kinds(&[(*t, e.clone())])[0] == kind && p == part).then_some(*t)
    })
}

#[test]
fn the_return_goes_straight_to_the_next_plans_start_once_it_is_queued() {
    // Plan 2 queued during throw 1 (0.1 s in), or during its return home (0.6 s in).
    for (offered_after, within) in [(0.1, 1.2), (0.6, 1.6)] {
        let mut seq = sequencer();
        let mut arm = Arm::new(-0.6);
        seq.offer(plan(1));
        let (mut events, _) = run(&mut seq, &mut arm, 1.0);
        let started = time_of(&events, "started", 1).expect("throw 1 started");
        let wait = started + offered_after - arm.t;
        let (more, _) = run(&mut seq, &mut arm, wait);
        events.extend(more);
        seq.offer(plan(2));
        let (more, modes) = run(&mut seq, &mut arm, 3.0);
        events.extend(more);
        let next = time_of(&events, "started", 2).expect("throw 2 started");
        // Home and back would take two moves and the 0.3 s throw and braking.
        assert!(
            next - started < within,
            "throw 2 began {:.3} s after throw 1 (plan offered after {offered_after} s)",
            next - started
        );
        assert!(time_of(&events, "done", 2).is_some(), "{:?}", kinds(&events));
        assert!(!modes.contains(&Mode::SafeStop));
        assert!(arm.theta > arm.cell.arm.theta_min && arm.theta < arm.cell.arm.theta_max);
    }
}

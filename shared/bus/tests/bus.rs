//! Publishers and subscribers over the real iceoryx2 ipc service, within one process.
//!
//! Every test uses its own cell name (with the process id), so tests running in parallel and
//! earlier runs never meet; all resources go away when the buses are dropped.

use std::sync::{Arc, Barrier};
use std::thread;
use std::time::{Duration, Instant};

use throwcell_bus::topics::{ArmCommand, ArmState, ConveyorPart, Header, PlanStatus, PlanTrajectory};
use throwcell_bus::{remove_cell_files, Bus, BusError, Topic, WaitStrategy};

const STRATEGIES: [WaitStrategy; 3] = [
    WaitStrategy::Spin,
    WaitStrategy::Block,
    WaitStrategy::SpinThenBlock { spin_us: 50 },
];

/// A cell name of its own for one test; its files are removed when the test ends.
struct TestCell(String);

impl TestCell {
    fn new(tag: &str) -> Self {
        TestCell(format!("t{}-{tag}", std::process::id()))
    }
}

impl core::ops::Deref for TestCell {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl Drop for TestCell {
    fn drop(&mut self) {
        let _ = remove_cell_files(&self.0);
    }
}

fn state(seq: u64) -> ArmState {
    ArmState {
        header: Header::new(seq, seq * 1_000_000, 7),
        tick: seq,
        theta: 0.25,
        theta_dot: -1.5,
        tau_applied: 0.125,
    }
}

fn planned(part_id: u64) -> PlanTrajectory {
    let mut plan = PlanTrajectory {
        header: Header::new(1, 2, 3),
        part_id,
        status: PlanStatus::Planned.code(),
        dt: 0.02,
        theta0: -0.569,
        release: [0.364, 9.32, 0.25, 0.3],
        braking_deceleration: 400.0,
        release_time: 0.2,
        ..Default::default()
    };
    assert!(plan.set_control_points(&[-0.57, -0.569, -0.5, -0.2, 0.1, 0.364]));
    plan
}

#[test]
fn samples_round_trip_for_several_topics() {
    let cell_rt = TestCell::new("rt");
    let bus = Bus::open(&cell_rt, "both").unwrap();
    let states_out = bus.publisher::<ArmState>().unwrap();
    let states_in = bus.subscriber::<ArmState>(WaitStrategy::default()).unwrap();
    let plans_out = bus.publisher::<PlanTrajectory>().unwrap();
    let plans_in = bus.subscriber::<PlanTrajectory>(WaitStrategy::Block).unwrap();

    assert_eq!(states_out.send(&state(1)).unwrap(), 1);
    assert_eq!(states_in.recv_timeout(Duration::from_secs(1)).unwrap(), Some(state(1)));
    plans_out.send(&planned(42)).unwrap();
    let plan = plans_in.recv_timeout(Duration::from_secs(1)).unwrap().unwrap();
    assert_eq!(plan, planned(42));
    assert_eq!(plan.control_points().unwrap().len(), 6);
    assert!(plan.validate().is_ok());
    assert_eq!(states_in.try_recv().unwrap(), None);
}

#[test]
fn every_wait_strategy_receives_a_sample_sent_later_from_another_thread() {
    let name = TestCell::new("wait");
    for strategy in STRATEGIES {
        let bus = Bus::open(&name, "receiver").unwrap();
        let commands = bus.subscriber::<ArmCommand>(strategy).unwrap();
        let sender_cell = name.0.clone();
        let sender = thread::spawn(move || {
            let bus = Bus::open(&sender_cell, "sender").unwrap();
            let publisher = bus.publisher::<ArmCommand>().unwrap();
            thread::sleep(Duration::from_millis(30));
            let command = ArmCommand {
                tick: 9,
                tau: 1.5,
                mode: 1,
                ..Default::default()
            };
            publisher.send(&command).unwrap();
            thread::sleep(Duration::from_millis(50));
        });
        let start = Instant::now();
        let got = commands.recv_timeout(Duration::from_secs(5)).unwrap();
        assert_eq!(got.map(|c| (c.tick, c.tau)), Some((9, 1.5)), "{strategy}");
        assert!(
            start.elapsed() >= Duration::from_millis(20),
            "{strategy} returned before the send"
        );
        sender.join().unwrap();
    }
}

#[test]
fn every_wait_strategy_times_out_empty() {
    let cell_timeout = TestCell::new("timeout");
    let bus = Bus::open(&cell_timeout, "receiver").unwrap();
    for strategy in STRATEGIES {
        let states = bus.subscriber::<ArmState>(strategy).unwrap();
        let start = Instant::now();
        assert_eq!(
            states.recv_timeout(Duration::from_millis(20)).unwrap(),
            None,
            "{strategy}"
        );
        let waited = start.elapsed();
        assert!(waited >= Duration::from_millis(20), "{strategy}: {waited:?}");
    }
}

#[test]
fn another_cell_sees_nothing() {
    let cell_iso_a = TestCell::new("iso-a");
    let bus_a = Bus::open(&cell_iso_a, "a").unwrap();
    let cell_iso_b = TestCell::new("iso-b");
    let bus_b = Bus::open(&cell_iso_b, "b").unwrap();
    let publisher = bus_a.publisher::<ArmState>().unwrap();
    let same_cell = bus_a.subscriber::<ArmState>(WaitStrategy::Block).unwrap();
    let other_cell = bus_b.subscriber::<ArmState>(WaitStrategy::Block).unwrap();
    assert_eq!(publisher.send(&state(3)).unwrap(), 1);
    // The publisher numbers its samples: this is its first.
    let first = ArmState {
        header: Header {
            seq: 1,
            ..state(3).header
        },
        ..state(3)
    };
    assert_eq!(same_cell.recv_timeout(Duration::from_secs(1)).unwrap(), Some(first));
    assert_eq!(other_cell.recv_timeout(Duration::from_millis(50)).unwrap(), None);
}

#[test]
fn a_lossless_topic_keeps_every_sample_of_a_burst() {
    const N: u64 = 2_000;
    let name = TestCell::new("burst");
    let bus = Bus::open(&name, "receiver").unwrap();
    let parts = bus.subscriber::<ConveyorPart>(WaitStrategy::Block).unwrap();
    let attached = Arc::new(Barrier::new(2));
    let sender_cell = name.0.clone();
    let sender_attached = Arc::clone(&attached);
    let sender = thread::spawn(move || {
        let bus = Bus::open(&sender_cell, "sender").unwrap();
        let publisher = bus.publisher::<ConveyorPart>().unwrap();
        sender_attached.wait();
        for i in 0..N {
            let part = ConveyorPart {
                header: Header::new(i, 0, 0),
                part_id: 1000 + i,
                kind: (i % 3) as u32,
                ..ConveyorPart::default()
            };
            publisher.send(&part).unwrap();
        }
        // The publisher goes away before the receiver has caught up.
    });
    // The cell's start-up handshake: see the publisher, attach to it, then let it send.
    while parts.publishers() == 0 {
        thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(parts.try_recv().unwrap(), None);
    attached.wait();
    let mut next = 0;
    while next < N {
        // Slower than the sender now and then, so its buffer of 64 fills up.
        if next % 500 == 0 {
            thread::sleep(Duration::from_millis(20));
        }
        let part = parts.recv_timeout(Duration::from_secs(5)).unwrap();
        let part = part.unwrap_or_else(|| panic!("part {next} missing"));
        assert_eq!((part.header.seq, part.part_id), (next + 1, 1000 + next));
        next += 1;
    }
    sender.join().unwrap();
    assert_eq!(parts.try_recv().unwrap(), None);
}

#[test]
fn a_latest_wins_topic_drops_the_oldest_samples() {
    let cell_drop = TestCell::new("drop");
    let bus = Bus::open(&cell_drop, "both").unwrap();
    let publisher = bus.publisher::<ArmState>().unwrap();
    let states = bus.subscriber::<ArmState>(WaitStrategy::Spin).unwrap();
    for seq in 0..100 {
        publisher.send(&state(seq)).unwrap();
    }
    let mut got = Vec::new();
    while let Some(s) = states.try_recv().unwrap() {
        got.push(s.header.seq);
    }
    assert!(got.len() < 100 && !got.is_empty(), "{got:?}");
    assert_eq!(got.last(), Some(&100), "numbered from 1");
    assert!(got.windows(2).all(|w| w[0] < w[1]), "{got:?}");
}

#[test]
fn a_late_subscriber_gets_recent_lossless_samples() {
    let cell_late = TestCell::new("late");
    let bus = Bus::open(&cell_late, "both").unwrap();
    let publisher = bus.publisher::<PlanTrajectory>().unwrap();
    for part_id in 0..5 {
        assert_eq!(publisher.send(&planned(part_id)).unwrap(), 0);
    }
    let plans = bus.subscriber::<PlanTrajectory>(WaitStrategy::Block).unwrap();
    publisher.update_connections().unwrap();
    let got: Vec<u64> = (0..5)
        .map(|_| plans.recv_timeout(Duration::from_secs(1)).unwrap().unwrap().part_id)
        .collect();
    assert_eq!(got, vec![0, 1, 2, 3, 4]);
}

#[test]
fn a_latest_wins_late_subscriber_gets_the_newest_sample() {
    let cell_late_s = TestCell::new("late-s");
    let bus = Bus::open(&cell_late_s, "both").unwrap();
    let publisher = bus.publisher::<ArmState>().unwrap();
    for seq in 0..3 {
        publisher.send(&state(seq)).unwrap();
    }
    let states = bus.subscriber::<ArmState>(WaitStrategy::Block).unwrap();
    publisher.update_connections().unwrap();
    let newest = states.recv_timeout(Duration::from_secs(1)).unwrap();
    assert_eq!(newest.map(|s| (s.tick, s.header.seq)), Some((2, 3)));
    assert_eq!(states.try_recv().unwrap(), None);
}

#[test]
fn a_nan_sample_is_refused_and_counted_while_an_onlooker_sees_it() {
    let cell_nan = TestCell::new("nan");
    let bus = Bus::open(&cell_nan, "both").unwrap();
    let publisher = bus.publisher::<ArmState>().unwrap();
    let states = bus.subscriber::<ArmState>(WaitStrategy::Spin).unwrap();
    let tool = bus.onlooker::<ArmState>(WaitStrategy::Spin).unwrap();
    let mut bad = state(1);
    bad.theta_dot = f64::NAN;
    publisher.send(&bad).unwrap();
    publisher.send(&state(2)).unwrap();
    let got = states.recv_timeout(Duration::from_secs(1)).unwrap();
    assert_eq!(got.map(|s| s.tick), Some(2), "the NaN sample is passed over");
    assert_eq!(bus.bad_samples().counts()["arm/state"].invalid, 1);
    let seen = tool.recv_timeout(Duration::from_secs(1)).unwrap().unwrap();
    let err = seen.validate().unwrap_err();
    assert!(err.to_string().contains("theta_dot"), "{err}");
}

#[test]
fn repeated_and_stale_numbers_are_refused_and_a_new_publisher_starts_afresh() {
    let cell = TestCell::new("order");
    let bus = Bus::open(&cell, "both").unwrap();
    let states = bus.subscriber::<ArmState>(WaitStrategy::Spin).unwrap();
    let ticks = |states: &throwcell_bus::Subscriber<ArmState>| {
        std::iter::from_fn(|| states.recv_timeout(Duration::from_millis(50)).unwrap())
            .map(|s| s.tick)
            .collect::<Vec<_>>()
    };
    {
        let publisher = bus.publisher::<ArmState>().unwrap();
        for seq in [5, 5, 4, 6] {
            publisher.send_as_is(&state(seq)).unwrap();
        }
        assert_eq!(ticks(&states), vec![5, 6]);
    }
    let counts = bus.bad_samples().counts()["arm/state"];
    assert_eq!((counts.repeated, counts.stale, counts.invalid), (1, 1, 0));
    // A publisher made again (a restarted process's) numbers from 1, and is heard.
    let again = bus.publisher::<ArmState>().unwrap();
    again.send(&state(1)).unwrap();
    assert_eq!(ticks(&states), vec![1]);
}

#[test]
fn bad_names_are_errors_not_panics() {
    assert!(matches!(
        Bus::open("no/slash", "n"),
        Err(BusError::InvalidPrefix { .. })
    ));
    let name = TestCell::new("names");
    assert!(matches!(Bus::open(&name, ""), Err(BusError::InvalidNodeName(_))));
    assert!(matches!(
        Bus::open(&name, &"n".repeat(1000)),
        Err(BusError::InvalidNodeName(_))
    ));
}

#[test]
fn a_finished_cell_leaves_no_files() {
    let name = TestCell::new("files");
    {
        let bus = Bus::open(&name, "both").unwrap();
        let publisher = bus.publisher::<ConveyorPart>().unwrap();
        let parts = bus.subscriber::<ConveyorPart>(WaitStrategy::default()).unwrap();
        publisher.send(&ConveyorPart::default()).unwrap();
        assert!(parts.recv_timeout(Duration::from_secs(1)).unwrap().is_some());
    }
    assert!(remove_cell_files(&name).unwrap() >= 1);
    let prefix = format!("tc_{}_", &*name);
    let left: Vec<_> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_stalled_onlooker_never_holds_a_lossless_publisher_but_a_stalled_subscriber_does() {
    let cell = TestCell::new("onlooker");
    let bus = Bus::open(&cell, "both").unwrap();
    let publisher = bus.publisher::<ConveyorPart>().unwrap();
    let reader = bus.subscriber::<ConveyorPart>(WaitStrategy::Spin).unwrap();
    // An operator's tool that stopped reading (say, paused in a terminal).
    let onlooker = bus.onlooker::<ConveyorPart>(WaitStrategy::Spin).unwrap();
    let part = |i: u64| ConveyorPart {
        header: Header::new(i, 0, i),
        part_id: i,
        ..ConveyorPart::default()
    };
    let buffer = ConveyorPart::DELIVERY.buffer() as u64;
    for i in 0..3 * buffer {
        publisher.send(&part(i)).unwrap_or_else(|e| panic!("send {i}: {e}"));
        assert_eq!(reader.try_recv().unwrap().map(|p| p.part_id), Some(i));
    }
    // The onlooker kept the first buffer's worth and missed the rest.
    let mut seen = Vec::new();
    while let Some(p) = onlooker.try_recv().unwrap() {
        seen.push(p.part_id);
    }
    assert_eq!(seen, (0..buffer).collect::<Vec<_>>());
    // A cell's subscriber that stops reading is waited for, then reported undelivered.
    drop(onlooker);
    for i in 0..buffer {
        publisher.send(&part(i)).unwrap();
    }
    assert!(matches!(
        publisher.send(&part(buffer)),
        Err(BusError::Undelivered { topic: "conveyor/part" })
    ));
}

/// Every file a cell makes in shared memory and iceoryx2's directory is its owner's alone.
#[test]
fn a_cells_files_are_owner_only() {
    use std::os::unix::fs::PermissionsExt;
    let cell = TestCell::new("modes");
    let bus = Bus::open(&cell, "modes").unwrap();
    let publisher = bus.publisher::<ConveyorPart>().unwrap();
    let subscriber = bus.subscriber::<ConveyorPart>(WaitStrategy::Spin).unwrap();
    let events = bus.publisher::<ArmState>().unwrap();
    publisher.send(&ConveyorPart::default()).unwrap();
    events.send(&state(1)).unwrap();
    assert!(subscriber.try_recv().unwrap().is_some());
    let files = throwcell_bus::cell_files(&cell).unwrap();
    assert!(files.len() >= 4, "{files:?}");
    let open: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let mode = std::fs::metadata(f).ok()?.permissions().mode() & 0o777;
            (mode & 0o077 != 0).then(|| format!("{} {mode:o}", f.display()))
        })
        .collect();
    assert!(open.is_empty(), "readable or writable by others: {open:#?}");
}

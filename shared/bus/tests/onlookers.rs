//! Room for onlookers: [`MAX_ONLOOKERS`] tools, each a node of its own, listen on one lossless
//! topic beside its busiest cell's set of subscribers; every one of them receives, and when the
//! onlookers stop reading the cell's subscribers still get every sample without the publisher
//! waiting.

use std::time::{Duration, Instant};

use throwcell_bus::topics::{Header, ThrowOutcome};
use throwcell_bus::{remove_cell_files, Bus, BusError, WaitStrategy, MAX_ONLOOKERS, MAX_SUBSCRIBERS};

/// The cell's own subscribers on its busiest topic (`throw/started`: scheduler, vision,
/// simulator, launcher, recorder).
const CELL_SUBSCRIBERS: usize = 5;

fn outcome(throw_id: u64) -> ThrowOutcome {
    ThrowOutcome {
        header: Header::new(0, throw_id * 1_000, throw_id),
        z: [0.0, 0.4, 0.8, 0.0],
        samples: 300,
        ..ThrowOutcome::default()
    }
}

#[test]
fn the_promised_onlookers_all_receive_while_the_cells_subscribers_keep_up() {
    let cell = format!("t{}-onlookers", std::process::id());
    let vision = Bus::open(&cell, "vision").unwrap();
    let outcomes = vision.publisher::<ThrowOutcome>().unwrap();
    let cell_buses: Vec<Bus> = (0..CELL_SUBSCRIBERS)
        .map(|i| Bus::open(&cell, &format!("process-{i}")).unwrap())
        .collect();
    let readers: Vec<_> = cell_buses
        .iter()
        .map(|b| b.subscriber::<ThrowOutcome>(WaitStrategy::default()).unwrap())
        .collect();
    let tool_buses: Vec<Bus> = (0..MAX_ONLOOKERS)
        .map(|i| Bus::open(&cell, &format!("tool-{i}")).unwrap())
        .collect();
    let tools: Vec<_> = tool_buses
        .iter()
        .map(|b| b.onlooker::<ThrowOutcome>(WaitStrategy::Block).unwrap())
        .collect();
    const { assert!(CELL_SUBSCRIBERS + MAX_ONLOOKERS <= MAX_SUBSCRIBERS) };
    assert_eq!(outcomes.subscribers(), CELL_SUBSCRIBERS + MAX_ONLOOKERS);

    // Fewer samples than a subscriber holds: everyone gets every one.
    for id in 1..=50 {
        assert_eq!(outcomes.send(&outcome(id)).unwrap(), CELL_SUBSCRIBERS + MAX_ONLOOKERS);
    }
    for sub in readers.iter().chain(tools.iter()) {
        let got: Vec<u64> = std::iter::from_fn(|| sub.try_recv().unwrap())
            .map(|o| o.header.throw_id)
            .collect();
        assert_eq!(got, (1..=50).collect::<Vec<_>>());
    }

    // The onlookers stop reading and fill up; the cell's subscribers read on, and no send waits
    // for an onlooker.
    let start = Instant::now();
    for id in 51..=200 {
        outcomes.send(&outcome(id)).unwrap();
        for r in &readers {
            assert_eq!(r.try_recv().unwrap().map(|o| o.header.throw_id), Some(id));
        }
    }
    assert!(start.elapsed() < Duration::from_secs(1), "{:?}", start.elapsed());
    for tool in &tools {
        let n = std::iter::from_fn(|| tool.try_recv().unwrap()).count();
        assert_eq!(n, 64, "a full onlooker holds its buffer's worth");
    }

    // The topic is full at MAX_SUBSCRIBERS.
    let more: Vec<_> = (CELL_SUBSCRIBERS + MAX_ONLOOKERS..MAX_SUBSCRIBERS)
        .map(|_| vision.onlooker::<ThrowOutcome>(WaitStrategy::Spin).unwrap())
        .collect();
    assert_eq!(outcomes.subscribers(), MAX_SUBSCRIBERS);
    assert!(matches!(
        vision.onlooker::<ThrowOutcome>(WaitStrategy::Spin),
        Err(BusError::CreateSubscriber { .. })
    ));
    drop((more, tools, tool_buses, readers, cell_buses, outcomes, vision));
    let _ = remove_cell_files(&cell);
}

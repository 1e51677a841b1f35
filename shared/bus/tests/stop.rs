//! A SIGTERM ends waiting. In its own test binary: the stop request is process-wide.

use std::process::Command;
use std::time::Duration;

use throwcell_bus::topics::ArmState;
use throwcell_bus::{remove_cell_files, stop_requested, Bus, BusError, WaitStrategy};

/// Removes the test cell's files when the test ends, passed or not.
struct Cleanup(String);

impl Drop for Cleanup {
    fn drop(&mut self) {
        let _ = remove_cell_files(&self.0);
    }
}

#[test]
fn sigterm_ends_every_wait_strategy() {
    let cell = Cleanup(format!("t{}-stop", std::process::id()));
    let bus = Bus::open(&cell.0, "waiter").unwrap();
    let strategies = [
        WaitStrategy::Block,
        WaitStrategy::Spin,
        WaitStrategy::SpinThenBlock { spin_us: 50 },
    ];
    let subscribers: Vec<_> = strategies
        .iter()
        .map(|&s| bus.subscriber::<ArmState>(s).unwrap())
        .collect();
    assert!(!stop_requested());

    // The signal arrives while the first subscriber sleeps.
    let pid = std::process::id().to_string();
    let killer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(100));
        let status = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
        assert!(status.success());
    });
    // A wait that timed out would return Ok(None): StopRequested is the signal's doing.
    let first = subscribers[0].recv_timeout(Duration::from_secs(20));
    assert!(matches!(first, Err(BusError::StopRequested)), "{first:?}");
    killer.join().unwrap();

    // The request stays: every later wait ends at once.
    assert!(bus.stop_requested());
    for subscriber in &subscribers {
        let got = subscriber.recv_timeout(Duration::from_secs(20));
        assert!(matches!(got, Err(BusError::StopRequested)), "{got:?}");
    }
}

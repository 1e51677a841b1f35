//! Listening in on a topic without disturbing the cell: a thread of its own takes every sample
//! off the bus as it arrives and hands it on through a channel, with the time it was received.
//! It subscribes as an onlooker, so a lossless publisher never waits for it even when the tool
//! is stopped.

use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};
use throwcell_bus::{Bus, BusError, RawSample, WaitStrategy};

/// A received sample and when it arrived (monotonic).
pub struct Tapped<T> {
    pub at: Instant,
    pub sample: T,
}

/// Subscribes to `T` on cell `cell` as node `node` from a new thread. The channel ends when a
/// stop is requested (SIGINT/SIGTERM), when the receiver is dropped, or with the bus error
/// that ended the thread (its last message).
pub fn tap<T: RawSample>(cell: &str, node: &str) -> Receiver<Result<Tapped<T>, BusError>> {
    let (tx, rx) = mpsc::channel();
    let (cell, node) = (cell.to_owned(), node.to_owned());
    std::thread::spawn(move || {
        let run = || -> Result<(), BusError> {
            let bus = Bus::open(&cell, &node)?;
            let sub = bus.onlooker::<T>(WaitStrategy::Block)?;
            loop {
                match sub.recv_timeout(Duration::from_millis(100)) {
                    Ok(Some(sample)) => {
                        if tx
                            .send(Ok(Tapped {
                                at: Instant::now(),
                                sample,
                            }))
                            .is_err()
                        {
                            return Ok(());
                        }
                    }
                    Ok(None) => {}
                    Err(BusError::StopRequested) => return Ok(()),
                    Err(e) => return Err(e),
                }
            }
        };
        if let Err(e) = run() {
            let _ = tx.send(Err(e));
        }
    });
    rx
}

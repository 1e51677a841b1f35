//! How a subscriber waits for its next sample.

use serde::{Deserialize, Serialize};

/// Spin duration of the default strategy, µs.
pub const DEFAULT_SPIN_US: u32 = 100;

/// How the bus's `Subscriber::recv_timeout` waits.
///
/// In TOML: `wait = "spin"`, `wait = "block"` or `wait = { spin_then_block = { spin_us = 100 } }`.
///
/// The default is `SpinThenBlock { spin_us: 100 }`. Measured with `cargo bench --bench
/// bus_latency` on the 2-core machine (round trip `ArmState` → `ArmCommand` between two
/// processes, p50 / p99 µs):
///
/// | | both ends on their own core | both ends on one core |
/// | --- | --- | --- |
/// | `Spin` | 1.9 / 3.6 | 8.2 / 16.7 |
/// | `Block` | 28.6 / 47.3 | 20.2 / 33.5 |
/// | `SpinThenBlock { spin_us: 100 }` | 2.2 / 6.6 | 6.6 / 10.0 |
/// | Unix socket, blocking | 13.8 / 27.9 | 7.8 / 16.0 |
/// | crossbeam channel, two threads | 1.1 / 9.9 | 8.2 / 15.1 |
///
/// `Block` pays a wake-up through the kernel per sample and is slower than a Unix socket.
/// `Spin` is fastest while each process has a core, but two spinning processes occupy both
/// cores. `SpinThenBlock` answers as fast as spinning whenever the next sample comes within
/// `spin_us` (the servo's lock-step with the simulator), yields the core between polls so a peer
/// on the same core can run, and sleeps for longer gaps (a planner waiting for requests), so an
/// idle process costs nothing. Shorter spin times (5 µs) lengthen the tail; longer ones (200,
/// 500 µs) gained nothing measurable but cost more processor time per wait. Polling without
/// pause for 1 µs first, as `Spin` does, brought `SpinThenBlock` to 1.9 µs on two cores but
/// 9.2 µs on one, slower than the socket: it yields from the first poll.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WaitStrategy {
    /// Poll the topic until a sample arrives or the timeout passes: about 1 µs without pause,
    /// then yielding the core between polls to whatever else is runnable on it.
    Spin,
    /// Sleep on the topic's wake-up event, which the publisher notifies after every send.
    Block,
    /// Poll for `spin_us` µs, yielding the core between polls, then sleep like `Block`.
    SpinThenBlock {
        /// Polling time before sleeping, µs.
        spin_us: u32,
    },
}

impl Default for WaitStrategy {
    fn default() -> Self {
        WaitStrategy::SpinThenBlock {
            spin_us: DEFAULT_SPIN_US,
        }
    }
}

impl WaitStrategy {
    /// Whether the strategy ever sleeps on the wake-up event (and so needs a listener port).
    pub const fn blocks(self) -> bool {
        !matches!(self, WaitStrategy::Spin)
    }

    /// The polling time before sleeping, µs (`None`: polls until the timeout).
    pub const fn spin_us(self) -> Option<u32> {
        match self {
            WaitStrategy::Spin => None,
            WaitStrategy::Block => Some(0),
            WaitStrategy::SpinThenBlock { spin_us } => Some(spin_us),
        }
    }

    /// A short name: `spin`, `block`, `spin_then_block`.
    pub const fn name(self) -> &'static str {
        match self {
            WaitStrategy::Spin => "spin",
            WaitStrategy::Block => "block",
            WaitStrategy::SpinThenBlock { .. } => "spin_then_block",
        }
    }
}

impl core::fmt::Display for WaitStrategy {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WaitStrategy::SpinThenBlock { spin_us } => write!(f, "spin_then_block({spin_us} µs)"),
            other => f.write_str(other.name()),
        }
    }
}

impl core::str::FromStr for WaitStrategy {
    type Err = String;

    /// Parses `spin`, `block`, `spin_then_block` (default spin time) or `spin_then_block:<µs>`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.split_once(':') {
            None => match s {
                "spin" => Ok(WaitStrategy::Spin),
                "block" => Ok(WaitStrategy::Block),
                "spin_then_block" => Ok(WaitStrategy::default()),
                _ => Err(format!(
                    "unknown wait strategy {s:?} (spin, block, spin_then_block[:µs])"
                )),
            },
            Some(("spin_then_block", us)) => us
                .parse()
                .map(|spin_us| WaitStrategy::SpinThenBlock { spin_us })
                .map_err(|_| format!("spin_then_block: {us:?} is not a whole number of µs")),
            Some(_) => Err(format!(
                "unknown wait strategy {s:?} (spin, block, spin_then_block[:µs])"
            )),
        }
    }
}

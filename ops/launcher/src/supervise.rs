//! Supervision: a process of the cell that dies is restarted by `[supervise]`'s policy while
//! the cell goes on, and `--chaos` kills each control process once to show it.
//!
//! What a restart needs is told to the new process: `--restarted` (it passes over what its
//! peers sent before it joined), and for vision the throws whose flight it lost (`--lost`).
//! The dead node's ports are removed from the bus at once, so that no lossless publisher waits
//! for a reader that is gone.

use crate::processes::{Process, Processes};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use rand::{RngExt, SeedableRng};
use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};
use throwcell_config::SuperviseConfig;
use throwcell_rundir::summary::Fault;

/// A salt that keeps the chaos stream apart from the simulator's, which has the same seed.
const CHAOS_STREAM: u64 = 0xC4A0_5EED;

/// The kills of `--chaos kill-each-once` in a run of `throws` throws: each control process once,
/// in a seeded order, spread evenly over the run by the throws started before each (the `k`-th
/// of n after k·throws/(n + 1)). A kill also waits until the one before has recovered, so that
/// how fast the machine runs the cell changes neither their order nor their spacing.
pub fn kill_each_once(seed: u64, throws: u64) -> VecDeque<(u64, Process)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ CHAOS_STREAM);
    let mut order = Process::CONTROL.to_vec();
    for i in (1..order.len()).rev() {
        order.swap(i, rng.random_range(0..=i));
    }
    let n = order.len() as u64;
    (1..).zip(order).map(|(k, name)| (k * throws / (n + 1), name)).collect()
}

/// A fault under way.
struct Open {
    fault: Fault,
    /// The kill (chaos) or the death seen.
    since: Instant,
}

/// What the supervisor decided for a process that died.
pub enum Verdict {
    /// It is started again after the policy's delay.
    Restarting,
    /// The cell stops: why.
    Stop(String),
}

/// Restarts the cell's processes by its policy, and kills them for `--chaos`.
pub struct Supervisor {
    policy: SuperviseConfig,
    started: Instant,
    cell: String,
    /// Chaos's kills to come, each with the throws started before it.
    chaos: VecDeque<(u64, Process)>,
    /// Processes killed by chaos and not seen dead yet, with when.
    killed: BTreeMap<Process, Instant>,
    /// Processes to start again, and when.
    due: Vec<(Instant, Process)>,
    /// Restarted processes not ready yet, with their fault's index.
    unready: BTreeMap<Process, usize>,
    /// Each process's restarts, s since the start.
    restarts: BTreeMap<Process, Vec<f64>>,
    faults: Vec<Open>,
}

impl Supervisor {
    /// Supervises the processes of `cell` from now on, with `chaos`'s kills.
    pub fn new(policy: SuperviseConfig, cell: &str, chaos: VecDeque<(u64, Process)>) -> Supervisor {
        Supervisor {
            policy,
            started: Instant::now(),
            cell: cell.to_owned(),
            chaos,
            killed: BTreeMap::new(),
            due: Vec::new(),
            unready: BTreeMap::new(),
            restarts: BTreeMap::new(),
            faults: Vec::new(),
        }
    }

    fn ms_since_start(&self, t: Instant) -> f64 {
        t.duration_since(self.started).as_secs_f64() * 1e3
    }

    /// Kills the process whose chaos turn has come, `throws` having started, once every
    /// process killed or died before serves again.
    pub fn chaos(&mut self, procs: &Processes, throws: u64) {
        let Some(&(after, process)) = self.chaos.front() else {
            return;
        };
        let recovered = self.killed.is_empty() && self.due.is_empty() && self.unready.is_empty();
        if throws < after || !recovered {
            return;
        }
        self.chaos.pop_front();
        let Some(pid) = procs.pid(process) else { return };
        let now = Instant::now();
        let name = process.name();
        match kill(Pid::from_raw(pid as i32), Signal::SIGKILL) {
            Ok(()) => {
                tracing::warn!(process = name, pid, "chaos: killed");
                self.killed.insert(process, now);
            }
            Err(e) => tracing::warn!(process = name, error = %e, "chaos: could not kill"),
        }
    }

    /// Chaos kills still to come.
    pub fn kills_left(&self) -> usize {
        self.chaos.len()
    }

    /// `p` died with `status`: the fault is recorded, its node's ports are removed from the
    /// bus, and it is restarted if the policy allows.
    pub fn died(&mut self, p: Process, status: std::process::ExitStatus) -> Verdict {
        let now = Instant::now();
        let killed = self.killed.remove(&p);
        let since = killed.unwrap_or(now);
        let fault = Fault {
            process: p.name().to_string(),
            cause: match killed {
                Some(_) => "chaos".into(),
                None => status.to_string(),
            },
            at_ms: self.ms_since_start(since),
            // Only a kill of its own tells the launcher when the process died.
            detected_ms: killed.map(|k| now.duration_since(k).as_secs_f64() * 1e3),
            recovered_ms: None,
        };
        tracing::warn!(process = p.name(), %status, detected_ms = ?fault.detected_ms, "a process died");
        self.faults.push(Open { fault, since });
        match throwcell_bus::remove_dead_nodes(&self.cell) {
            Ok(n) => tracing::info!(nodes = n, "removed the dead nodes' ports from the bus"),
            Err(e) => tracing::warn!(error = %e, "could not remove the dead nodes' ports"),
        }
        if p == Process::Sim {
            return Verdict::Stop("the simulator (the cell's world) ended".into());
        }
        let t = now.duration_since(self.started).as_secs_f64();
        let restarts = self.restarts.entry(p).or_default();
        if !self.policy.may_restart(restarts, t) {
            return Verdict::Stop(match self.policy.restart {
                true => format!(
                    "{} died {} times within {} s",
                    p.name(),
                    self.policy.max_restarts + 1,
                    self.policy.window
                ),
                false => format!("{} died ([supervise] restart = false)", p.name()),
            });
        }
        restarts.push(t);
        self.due
            .push((now + Duration::from_secs_f64(self.policy.restart_delay), p));
        Verdict::Restarting
    }

    /// Starts again the processes whose delay is over; `lost` gives the throws whose flight a
    /// dead vision was measuring.
    pub fn restart_due(&mut self, procs: &mut Processes, lost: impl Fn() -> Vec<u64>) -> Result<(), String> {
        let now = Instant::now();
        let (ready, waiting): (Vec<_>, Vec<_>) =
            std::mem::take(&mut self.due).into_iter().partition(|(t, _)| *t <= now);
        self.due = waiting;
        for (_, p) in ready {
            let lost = match p {
                Process::Vision => lost(),
                _ => Vec::new(),
            };
            tracing::warn!(process = p.name(), lost = ?lost, "restarted");
            procs.start(p, true, lost)?;
            if let Some(i) = self.faults.iter().rposition(|f| f.fault.process == p.name()) {
                self.unready.insert(p, i);
            }
        }
        Ok(())
    }

    /// `process` announced itself ready: a restarted process serves again.
    pub fn ready(&mut self, process: Process) {
        let name = process.name();
        let Some(i) = self.unready.remove(&process) else { return };
        let f = &mut self.faults[i];
        let ms = f.since.elapsed().as_secs_f64() * 1e3;
        f.fault.recovered_ms = Some(ms);
        tracing::warn!(process = name, recovered_ms = ms, "serving again");
    }

    /// Every fault, in order.
    pub fn faults(&self) -> Vec<Fault> {
        self.faults.iter().map(|f| f.fault.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chaos_kills_each_control_process_once_by_its_seed() {
        let kills = kill_each_once(7, 30);
        let mut names: Vec<Process> = kills.iter().map(|(_, n)| *n).collect();
        names.sort();
        let mut all = Process::CONTROL.to_vec();
        all.sort();
        assert_eq!(names, all);
        // Spread evenly over the run's throws.
        let after: Vec<u64> = kills.iter().map(|(a, _)| *a).collect();
        assert_eq!(after, [6, 12, 18, 24]);
        assert_eq!(kill_each_once(7, 30), kills);
        let orders: std::collections::BTreeSet<Vec<Process>> = (0..10)
            .map(|seed| kill_each_once(seed, 30).into_iter().map(|(_, p)| p).collect())
            .collect();
        assert!(orders.len() > 1, "the seed orders the kills");
    }
}

//! The cell's processes: what each is called, the command line it is started with, and
//! starting and stopping them. Each is started so that it is asked to stop (SIGTERM) when the
//! launcher dies, however it dies.

use crate::options::Scenario;
use crate::Args;
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use throwcell_rundir::RunDir;

/// A process the launcher starts (`throwcell-<name>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Process {
    /// The simulator: the plant, its camera and conveyor (the cell's world).
    Sim,
    Servo,
    Vision,
    Planner,
    Scheduler,
    /// The recorder (`--record`).
    Recorder,
}

/// The launcher's own name, as its log and its bus node are called.
pub const LAUNCHER: &str = "launch";

impl Process {
    /// The cell's processes, every run has them.
    pub const CELL: [Process; 5] = [
        Process::Sim,
        Process::Servo,
        Process::Vision,
        Process::Planner,
        Process::Scheduler,
    ];
    /// The control processes (`--chaos` kills each): the simulator stands in for the physical
    /// world, which does not crash.
    pub const CONTROL: [Process; 4] = [Process::Servo, Process::Vision, Process::Planner, Process::Scheduler];
    pub const ALL: [Process; 6] = [
        Process::Sim,
        Process::Servo,
        Process::Vision,
        Process::Planner,
        Process::Scheduler,
        Process::Recorder,
    ];

    /// Its name: of its executable (`throwcell-<name>`), its log, its node on the bus and the
    /// status it announces.
    pub fn name(self) -> &'static str {
        match self {
            Process::Sim => "sim",
            Process::Servo => "servo",
            Process::Vision => "vision",
            Process::Planner => "planner",
            Process::Scheduler => "scheduler",
            Process::Recorder => "record",
        }
    }

    /// The process called `name`.
    pub fn named(name: &str) -> Option<Process> {
        Process::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The command line of `self`'s incarnation `start` in the run `run`.
    pub fn command_line(self, run: &Run, start: &Start) -> Vec<String> {
        let mut a = Line::default();
        a.flag(self == Process::Planner, "serve");
        a.pair("--cell", &run.cell);
        a.pair("--log", run.dir.log(self.name()));
        if self == Process::Recorder {
            // It joins the cell by name and needs no configuration.
            a.pair("--out", run.dir.recording());
            a.flag(start.restarted, "--restarted");
            return a.0;
        }
        if let Some(c) = &run.config {
            a.pair("--config", c);
        }
        if matches!(self, Process::Planner | Process::Scheduler) && run.args.scenario.sorting() {
            a.pair("--curves", run.dir.curves());
        }
        match self {
            Process::Servo => a.flag(run.args.realtime, "--realtime"),
            Process::Scheduler => scheduler(&mut a, run),
            Process::Sim => sim(&mut a, run),
            _ => {}
        }
        a.pair("--stats", run.dir.stats(self.name(), start.incarnation));
        a.flag(start.restarted, "--restarted");
        if !start.lost.is_empty() {
            let list: Vec<String> = start.lost.iter().map(u64::to_string).collect();
            a.pair("--lost", list.join(","));
        }
        a.0
    }
}

/// A command line being built.
#[derive(Default)]
struct Line(Vec<String>);

impl Line {
    fn flag(&mut self, on: bool, flag: &str) {
        if on {
            self.0.push(flag.into());
        }
    }

    fn pair(&mut self, flag: &str, value: impl AsRef<std::ffi::OsStr>) {
        self.0.push(flag.into());
        self.0.push(Path::new(value.as_ref()).display().to_string());
    }
}

/// The scheduler's part of its command line: the goal and the scenario's job.
fn scheduler(a: &mut Line, run: &Run) {
    let args = &run.args;
    if !args.goal.is_empty() {
        a.0.push("--goal".into());
        a.0.extend(args.goal.iter().map(f64::to_string));
    }
    match args.scenario {
        Scenario::Learn => {
            a.flag(true, "--learn");
            a.pair("--trials", args.trials.to_string());
            if let Some(s) = args.strategy {
                a.pair("--strategy", s.name());
            }
            if let Some(f) = &args.state {
                a.pair("--state", absolute(f));
            }
        }
        Scenario::Sort | Scenario::Assemble => {
            a.0.extend(args.scenario.layout_flag().map(String::from));
            a.pair("--parts", args.parts.to_string());
            a.pair("--journal", run.dir.journal());
            a.pair("--state", run.dir.learned());
        }
        Scenario::Throw => a.pair("--throws", args.throws.to_string()),
    }
}

/// The simulator's part of its command line.
fn sim(a: &mut Line, run: &Run) {
    let args = &run.args;
    a.flag(args.realtime, "--realtime");
    // In lock-step the simulator keeps pace with the recorder, so the recording misses nothing.
    a.flag(args.record, "--recorder");
    a.0.extend(args.scenario.layout_flag().map(String::from));
    a.pair("--seed", args.seed.to_string());
    a.pair("--parts", part_count(args).to_string());
    if args.resume.is_some() {
        a.pair("--resume-from", run.dir.journal());
    }
}

/// The parts the simulator brings: in a learn run a part that comes while a trial is still
/// out passes unthrown, so in real time it brings three per trial.
pub fn part_count(args: &Args) -> u64 {
    match (args.scenario, args.realtime) {
        (Scenario::Learn, true) => 3 * args.trials,
        (Scenario::Learn, false) => args.trials,
        (Scenario::Sort | Scenario::Assemble, _) => args.parts,
        (Scenario::Throw, _) => args.throws,
    }
}

/// `path` made absolute, as the processes take it.
pub fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// What every command line of a run is made from.
pub struct Run {
    pub args: Args,
    /// The cell's bus name.
    pub cell: String,
    /// The run directory, absolute.
    pub dir: RunDir,
    /// The configuration file, absolute.
    pub config: Option<PathBuf>,
}

/// How one incarnation of a process is started.
#[derive(Debug, Default)]
pub struct Start {
    /// Its number among the process's incarnations in the run directory, from 1.
    pub incarnation: u32,
    /// Started again after it died.
    pub restarted: bool,
    /// For vision: the throws whose flight the dead one was measuring.
    pub lost: Vec<u64>,
}

/// One started process.
pub struct Started {
    pub process: Process,
    pub child: Child,
}

/// The cell's processes, stopped (SIGTERM, then SIGKILL after a grace period) when dropped.
pub struct Processes {
    pub run: Run,
    pub list: Vec<Started>,
    /// The last incarnation of each process (a resumed run counts on from its stats files).
    incarnations: BTreeMap<Process, u32>,
}

/// The directory holding the cell's executables: the launcher's own.
pub fn bin_dir() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the launcher's executable: {e}"))?;
    exe.parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| "the launcher's executable has no directory".to_string())
}

impl Processes {
    /// None started yet, for `run`.
    pub fn new(run: Run) -> Processes {
        let before = run.dir.incarnations();
        let incarnations = (Process::ALL.into_iter())
            .filter_map(|p| Some((p, *before.get(p.name())?)))
            .collect();
        Processes {
            run,
            list: Vec::new(),
            incarnations,
        }
    }

    /// Starts `process`'s next incarnation (`restarted`: after it died; `lost`: for vision,
    /// the throws whose flight the dead one was measuring), its output appended to
    /// its output file of the run directory; the pids file is rewritten.
    pub fn start(&mut self, process: Process, restarted: bool, lost: Vec<u64>) -> Result<(), String> {
        let name = process.name();
        let exe = bin_dir()?.join(format!("throwcell-{name}"));
        if !exe.exists() {
            return Err(format!(
                "{} is missing: build the workspace (cargo build --release --workspace --bins)",
                exe.display()
            ));
        }
        let n = self.incarnations.entry(process).or_insert(0);
        *n += 1;
        let start = Start {
            incarnation: *n,
            restarted,
            lost,
        };
        let args = process.command_line(&self.run, &start);
        let out = std::fs::File::options()
            .create(true)
            .append(true)
            .open(self.run.dir.output(name))
            .map_err(|e| e.to_string())?;
        let mut command = Command::new(&exe);
        command
            .args(&args)
            .stdin(Stdio::null())
            .stdout(out.try_clone().map_err(|e| e.to_string())?)
            .stderr(out);
        // SAFETY: between fork and exec the child only makes the prctl system call, which is
        // async-signal-safe, and allocates nothing.
        unsafe {
            command.pre_exec(|| nix::sys::prctl::set_pdeathsig(Signal::SIGTERM).map_err(std::io::Error::from));
        }
        let child = command
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        tracing::info!(
            process = name,
            pid = child.id(),
            incarnation = start.incarnation,
            "started"
        );
        self.list.push(Started { process, child });
        let pids: BTreeMap<&str, u32> = self.list.iter().map(|p| (p.process.name(), p.child.id())).collect();
        self.run.dir.write_pids(&pids).map_err(|e| e.to_string())
    }

    /// The first process that has exited, with its status; it is no longer in the list.
    pub fn take_exited(&mut self) -> Option<(Process, std::process::ExitStatus)> {
        let i = self
            .list
            .iter_mut()
            .position(|p| p.child.try_wait().ok().flatten().is_some())?;
        let mut p = self.list.remove(i);
        let status = p.child.wait().ok()?;
        Some((p.process, status))
    }

    /// The process id of `process`, while it runs.
    pub fn pid(&self, process: Process) -> Option<u32> {
        self.list.iter().find(|p| p.process == process).map(|p| p.child.id())
    }

    /// Asks every process to stop (SIGTERM) and waits up to `grace` for each; kills the rest.
    /// Returns the names of processes that did not exit cleanly.
    pub fn stop(&mut self, grace: Duration) -> Vec<String> {
        self.stop_where(grace, |_| true)
    }

    /// [`stop`](Self::stop) for the processes `which` accepts; the others go on.
    pub fn stop_where(&mut self, grace: Duration, which: impl Fn(Process) -> bool) -> Vec<String> {
        let (mut stopping, rest): (Vec<Started>, Vec<Started>) = self.list.drain(..).partition(|p| which(p.process));
        self.list = rest;
        for p in &stopping {
            let _ = kill(Pid::from_raw(p.child.id() as i32), Signal::SIGTERM);
        }
        let deadline = Instant::now() + grace;
        let mut unclean = Vec::new();
        for p in &mut stopping {
            let name = p.process.name();
            loop {
                match p.child.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() {
                            unclean.push(format!("{name} ({status})"));
                        }
                        break;
                    }
                    Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
                    _ => {
                        let _ = p.child.kill();
                        let _ = p.child.wait();
                        unclean.push(format!("{name} (killed)"));
                        break;
                    }
                }
            }
        }
        unclean
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        if !self.list.is_empty() {
            self.stop(Duration::from_secs(3));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn run(argv: &[&str]) -> Run {
        let args = Args::try_parse_from([&["throwcell-launch"], argv].concat()).unwrap();
        Run {
            args,
            cell: "c-1".into(),
            dir: RunDir::new("/r"),
            config: Some("/c.toml".into()),
        }
    }

    #[test]
    fn command_lines_are_built_from_the_typed_options() {
        let sort = run(&["--scenario", "sort", "--parts", "4", "--realtime", "--record"]);
        let d = &sort.dir;
        let p = |path: PathBuf| path.display().to_string();
        let first = Start {
            incarnation: 1,
            ..Start::default()
        };
        let line = |process: Process, start: &Start| process.command_line(&sort, start).join(" ");
        assert_eq!(
            line(Process::Sim, &first),
            format!(
                "--cell c-1 --log {} --config /c.toml --realtime --recorder --sort --seed 1 --parts 4 --stats {}",
                p(d.log("sim")),
                p(d.stats("sim", 1))
            )
        );
        assert_eq!(
            line(Process::Scheduler, &first),
            format!(
                "--cell c-1 --log {} --config /c.toml --curves {} --sort --parts 4 --journal {} --state {} --stats {}",
                p(d.log("scheduler")),
                p(d.curves()),
                p(d.journal()),
                p(d.learned()),
                p(d.stats("scheduler", 1))
            )
        );
        assert_eq!(
            line(Process::Recorder, &first),
            format!("--cell c-1 --log {} --out {}", p(d.log("record")), p(d.recording()))
        );
        let again = Start {
            incarnation: 2,
            restarted: true,
            lost: vec![3, 4],
        };
        assert_eq!(
            line(Process::Vision, &again),
            format!(
                "--cell c-1 --log {} --config /c.toml --stats {} --restarted --lost 3,4",
                p(d.log("vision")),
                p(d.stats("vision", 2))
            )
        );
        let learn = run(&[
            "--scenario",
            "learn",
            "--goal",
            "0",
            "0.4",
            "50",
            "0",
            "--strategy",
            "paper",
        ]);
        let line = Process::Scheduler.command_line(&learn, &first).join(" ");
        assert!(
            line.contains("--goal 0 0.4 50 0 --learn --trials 10 --strategy paper"),
            "{line}"
        );
        assert_eq!(Process::Planner.command_line(&learn, &first)[0], "serve");
        assert!(Process::ALL.iter().all(|p| Process::named(p.name()) == Some(*p)));
    }
}

//! `throwcell-planner`: plans throws. `once` plans one throw and prints it; `reach` prints the
//! orientations a landing point can be reached with, `study` compares them over stopper
//! heights; `serve` is the cell's planner process on the bus.

mod output;
mod reach;
mod serve;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use throwcell_model::{Goal, ReachError};
use throwcell_plan::{Objective, PlanError, Planner};
use throwcell_process::finite_f64;

#[derive(Parser)]
#[command(
    name = "throwcell-planner",
    version,
    about = "Plans throws of a one-joint throwing arm"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan one throw to a goal and print the plan.
    Once(OnceArgs),
    /// Print the orientations φ the cell can land a part with at a landing point.
    Reach(reach::ReachArgs),
    /// Compare the reachable orientations of a few landing points over stopper heights.
    Study(reach::StudyArgs),
    /// Run as the cell's planner: plan/request in, plan/trajectory out.
    Serve(serve::ServeArgs),
}

#[derive(clap::Args)]
struct OnceArgs {
    /// Goal: x (m), y (m), φ (degrees), ẏ (m/s) of the part's centre of mass on arrival.
    #[arg(long, num_args = 4, value_names = ["X", "Y", "PHI_DEG", "YDOT"], allow_negative_numbers = true,
          value_parser = finite_f64, required = true)]
    goal: Vec<f64>,
    /// Random initial guesses (overrides planner.starts).
    #[arg(long)]
    starts: Option<usize>,
    /// Seed of the initial guesses (overrides planner.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads, 0 for every core (overrides planner.threads).
    #[arg(long)]
    threads: Option<usize>,
    /// Objective (overrides planner.objective).
    #[arg(long, value_enum)]
    objective: Option<ObjectiveArg>,
    /// Cell configuration (TOML); without it, the built-in paper cell (ops/cell.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum ObjectiveArg {
    /// ½dᵀWd, the paper's (eq 22).
    Paper,
    /// The smallest normalised margin.
    MaxMin,
}

/// Exit codes: 0 planned, 1 internal failure, 2 bad input, 3 the goal is out of reach.
pub(crate) const EXIT_BAD_INPUT: u8 = 2;
pub(crate) const EXIT_UNREACHABLE: u8 = 3;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Once(args) => once(args),
        Command::Reach(args) => reach::reach(args),
        Command::Study(args) => reach::study(args),
        Command::Serve(args) => serve::run(args),
    }
}

fn once(args: OnceArgs) -> ExitCode {
    let json = args.json;
    let fail = |code: u8, kind: &str, message: String| {
        output::error(json, kind, &message);
        ExitCode::from(code)
    };
    let mut config = match throwcell_process::load_config(args.config.as_deref()) {
        Ok(c) => c,
        Err(e) => return fail(EXIT_BAD_INPUT, "config", e.to_string()),
    };
    if let Some(s) = args.starts {
        config.planner.starts = s;
    }
    if let Some(s) = args.seed {
        config.planner.seed = s;
    }
    if let Some(t) = args.threads {
        config.planner.threads = t;
    }
    let cell = match config.cell() {
        Ok(c) => c,
        Err(e) => return fail(EXIT_BAD_INPUT, "config", e.to_string()),
    };
    let mut settings = config.planner.clone();
    match args.objective {
        Some(ObjectiveArg::Paper) => settings.objective = Objective::PaperQuadratic,
        Some(ObjectiveArg::MaxMin) => settings.objective = Objective::MaxMinNormalized,
        None => {}
    }
    let model = match config.flight_model(&cell) {
        Ok(m) => m,
        Err(e) => return fail(EXIT_BAD_INPUT, "config", e.to_string()),
    };
    let planner = match Planner::new(&cell, model.as_ref(), settings) {
        Ok(p) => p,
        Err(e) => return fail(EXIT_BAD_INPUT, e.kind(), e.to_string()),
    };
    let goal = Goal {
        x: args.goal[0],
        y: args.goal[1],
        phi: args.goal[2].to_radians(),
        y_dot: args.goal[3],
    };
    let started = Instant::now();
    let result = planner.plan(&goal);
    let solve_ms = started.elapsed().as_secs_f64() * 1e3;
    match result {
        Ok(plan) => {
            output::plan(json, &plan, planner.settings(), &cell, solve_ms);
            ExitCode::SUCCESS
        }
        Err(e) if e.is_unreachable() => fail(EXIT_UNREACHABLE, e.kind(), describe(&e, &goal)),
        Err(e @ (PlanError::Unreachable(_) | PlanError::Settings { .. })) => {
            fail(EXIT_BAD_INPUT, e.kind(), e.to_string())
        }
        Err(e) => fail(1, e.kind(), e.to_string()),
    }
}

/// The error, with the goal it was about.
fn describe(e: &PlanError, goal: &Goal) -> String {
    if let PlanError::Unreachable(ReachError::OrientationOutOfReach { .. }) = e {
        return e.to_string();
    }
    format!(
        "goal (x {:.3} m, y {:.3} m, φ {:.1}°, ẏ {:.3} m/s) is out of reach: {e}",
        goal.x,
        goal.y,
        goal.phi.to_degrees(),
        goal.y_dot
    )
}

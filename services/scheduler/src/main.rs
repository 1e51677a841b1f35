//! `throwcell-scheduler`: for each part on `conveyor/part` it chooses the goal (here: a fixed
//! list of throws) and sends `plan/request`; once the part's `plan/trajectory` is in it routes
//! the part on `conveyor/route` (thrown, or rejected when there is no plan; recirculated when
//! no throw is left for it). It follows `throw/outcome` to keep the journal of every part.
//!
//! Before it decides on a part it reads every outcome already sent: in lock-step the simulator
//! sends the next part only after the last flight's outcome, so each decision sees the same
//! outcomes in every run.

use clap::Parser;
use std::process::ExitCode;
use std::time::Duration;
use throwcell_bus::topics::{
    CellStatus, ConveyorPart, ConveyorRoute, Header, PlanRefusal, PlanRequest, PlanStatus, PlanTrajectory,
    ProcessState, Route, ThrowOutcome,
};
use throwcell_bus::{Bus, BusError, Subscriber};
use throwcell_config::CellConfig;
use throwcell_model::{orientation::describe, Goal, PhiInterval};
use throwcell_process::{finite_f64, CommonArgs};
use throwcell_schedule::ThrowList;

#[derive(Parser)]
#[command(name = "throwcell-scheduler", version, about = "Assigns parts to goals")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// The goal of every throw: x (m), y (m), φ (degrees), ẏ (m/s).
    #[arg(long, num_args = 4, value_names = ["X", "Y", "PHI_DEG", "YDOT"], allow_negative_numbers = true,
          value_parser = finite_f64, required = true)]
    goal: Vec<f64>,
    /// Number of throws.
    #[arg(long, default_value_t = 1)]
    throws: usize,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let goal = Goal {
        x: args.goal[0],
        y: args.goal[1],
        phi: args.goal[2].to_radians(),
        y_dot: args.goal[3],
    };
    match args.common.start("scheduler") {
        Ok(s) => throwcell_process::finish(
            "scheduler",
            run(&s.config, &s.cell, ThrowList::repeat(goal, args.throws)),
        ),
        Err(code) => code,
    }
}

fn run(config: &CellConfig, cell_name: &str, mut list: ThrowList) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "scheduler")?;
    let parts = bus.subscriber::<ConveyorPart>(config.bus.wait)?;
    let plans = bus.subscriber::<PlanTrajectory>(config.bus.wait)?;
    let outcomes = bus.subscriber::<ThrowOutcome>(config.bus.wait)?;
    let requests = bus.publisher::<PlanRequest>()?;
    let routes = bus.publisher::<ConveyorRoute>()?;
    let status = bus.publisher::<CellStatus>()?;
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "scheduler", ProcessState::Ready) {
        status.send(&s)?;
    }
    tracing::info!(cell = cell_name, "scheduler ready");
    let (mut seq, mut route_seq) = (0, 0);
    let mut send_route = |part: u64, time_ns: u64, route: Route| {
        route_seq += 1;
        routes.send(&ConveyorRoute {
            header: Header::new(route_seq, time_ns, part),
            part_id: part,
            route: route.code(),
            _pad: 0,
        })
    };
    let mut announced_done = false;
    loop {
        match parts.recv_timeout(Duration::from_millis(10)) {
            Ok(Some(part)) => {
                read_outcomes(&outcomes, &mut list)?;
                match list.assign(part.part_id) {
                    Some(goal) => {
                        seq += 1;
                        let request = PlanRequest {
                            header: Header::new(seq, part.header.time_ns, part.part_id),
                            part_id: part.part_id,
                            goal: [goal.x, goal.y, goal.phi, goal.y_dot],
                        };
                        requests.send(&request)?;
                        tracing::info!(
                            part = part.part_id,
                            x = goal.x,
                            y = goal.y,
                            phi_deg = goal.phi.to_degrees(),
                            y_dot = goal.y_dot,
                            "part assigned"
                        );
                    }
                    None => {
                        tracing::info!(part = part.part_id, "no throw left for this part: recirculated");
                        send_route(part.part_id, part.header.time_ns, Route::Recirculate)?;
                    }
                }
            }
            Ok(None) => {
                requests.update_connections()?;
                routes.update_connections()?;
            }
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e),
        }
        while let Some(plan) = plans.try_recv()? {
            if plan.status() == Some(PlanStatus::Planned) {
                send_route(plan.part_id, plan.header.time_ns, Route::Throw)?;
                continue;
            }
            if !list.rejected(plan.part_id) {
                tracing::warn!(part = plan.part_id, "plan of a part not in the journal");
            }
            let reason = plan.refusal().map_or("unknown", PlanRefusal::name);
            // The orientations the landing point can be reached with, when that is the reason.
            let band: Vec<PhiInterval> = plan
                .reach_band()
                .unwrap_or_default()
                .iter()
                .map(|&[min, max]| PhiInterval { min, max })
                .collect();
            let reachable = (!band.is_empty()).then(|| describe(&band));
            tracing::warn!(
                part = plan.part_id,
                status = plan.status,
                reason,
                reachable = reachable.as_deref(),
                "part rejected: no plan"
            );
            send_route(plan.part_id, plan.header.time_ns, Route::Reject)?;
        }
        read_outcomes(&outcomes, &mut list)?;
        if list.done() && !announced_done {
            announced_done = true;
            tracing::info!(
                event = "schedule_done",
                parts = list.journal().len(),
                "every throw measured"
            );
        }
    }
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "scheduler", ProcessState::Stopping) {
        let _ = status.send(&s);
    }
    Ok(())
}

/// Journals every outcome sent so far.
fn read_outcomes(outcomes: &Subscriber<ThrowOutcome>, list: &mut ThrowList) -> Result<(), BusError> {
    while let Some(o) = outcomes.try_recv()? {
        if !list.measured(o.header.throw_id, o.z) {
            tracing::warn!(part = o.header.throw_id, "outcome of a part not in the journal");
        }
    }
    Ok(())
}

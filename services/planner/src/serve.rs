//! The planner process: reads `plan/request`, plans, writes `plan/trajectory`.

use std::process::ExitCode;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{CellStatus, Header, PlanRequest, PlanStatus, PlanTrajectory, ProcessState};
use throwcell_bus::{Bus, BusError, Publisher, Topic};
use throwcell_config::CellConfig;
use throwcell_model::Goal;
use throwcell_plan::{Plan, PlanError, Planner};
use throwcell_process::CommonArgs;

#[derive(clap::Args)]
pub struct ServeArgs {
    #[command(flatten)]
    common: CommonArgs,
}

pub fn run(args: ServeArgs) -> ExitCode {
    match args.common.start("planner") {
        Ok(s) => throwcell_process::finish("planner", serve(&s.config, &s.cell)),
        Err(code) => code,
    }
}

fn serve(config: &CellConfig, cell_name: &str) -> Result<(), String> {
    let cell = config.cell().map_err(|e| e.to_string())?;
    let model = config.flight_model(&cell).map_err(|e| e.to_string())?;
    let planner = Planner::new(&cell, model.as_ref(), config.planner.clone()).map_err(|e| e.to_string())?;
    let bus = Bus::open(cell_name, "planner").map_err(|e| e.to_string())?;
    let requests = bus
        .subscriber::<PlanRequest>(config.bus.wait)
        .map_err(|e| e.to_string())?;
    let plans = bus.publisher::<PlanTrajectory>().map_err(|e| e.to_string())?;
    let status = bus.publisher::<CellStatus>().map_err(|e| e.to_string())?;
    announce(&status, ProcessState::Ready);
    tracing::info!(cell = cell_name, flight_model = model.name(), "planner ready");
    let mut seq = 0;
    loop {
        let request = match requests.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(r)) => r,
            Ok(None) => {
                plans.update_connections().map_err(|e| e.to_string())?;
                continue;
            }
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e.to_string()),
        };
        seq += 1;
        let mut out = PlanTrajectory {
            header: Header::new(seq, request.header.time_ns, request.part_id),
            part_id: request.part_id,
            ..Default::default()
        };
        if let Err(e) = request.validate() {
            tracing::warn!(part = request.part_id, error = %e, "rejected a plan request");
            out.status = PlanStatus::BadInput.code();
        } else {
            let [x, y, phi, y_dot] = request.goal;
            let started = Instant::now();
            let result = planner.plan(&Goal { x, y, phi, y_dot });
            let solve_ms = started.elapsed().as_secs_f64() * 1e3;
            match result {
                Ok(plan) => {
                    fill(&mut out, &plan);
                    tracing::info!(
                        event = "plan",
                        part = request.part_id,
                        solve_ms,
                        theta_t = plan.release.theta,
                        theta_dot_t = plan.release.theta_dot,
                        radius = plan.release.radius,
                        objective = plan.objective,
                        "planned"
                    );
                }
                Err(e) => {
                    out.status = if e.is_unreachable() {
                        PlanStatus::OutOfReach
                    } else {
                        PlanStatus::BadInput
                    }
                    .code();
                    out.error_kind = error_code(&e);
                    tracing::warn!(event = "plan", part = request.part_id, solve_ms, kind = e.kind(), error = %e, "no plan");
                }
            }
        }
        if let Err(e) = plans.send(&out) {
            tracing::error!(part = request.part_id, error = %e, "could not deliver the plan");
        }
    }
    announce(&status, ProcessState::Stopping);
    tracing::info!("planner stopped");
    Ok(())
}

fn fill(out: &mut PlanTrajectory, plan: &Plan) {
    out.status = PlanStatus::Planned.code();
    out.set_control_points(&plan.control_points);
    out.dt = plan.dt;
    out.theta0 = plan.theta0;
    let r = &plan.release;
    out.release = [r.theta, r.theta_dot, r.radius, r.flight_time];
    out.braking_deceleration = plan.braking.deceleration;
    out.release_time = plan.release_time;
}

/// A small stable number for the kind of failure (0: none).
fn error_code(e: &PlanError) -> u32 {
    match e.kind() {
        "radius_beyond_arm" => 1,
        "radius_inside_hub" => 2,
        "speed_beyond_limit" => 3,
        "angle_beyond_limit" => 4,
        "no_flight" => 5,
        "no_feasible_plan" => 6,
        "no_separation" => 7,
        "non_finite_goal" => 8,
        _ => 99,
    }
}

fn announce(status: &Publisher<CellStatus>, state: ProcessState) {
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "planner", state) {
        let _ = status.send(&s);
    }
}

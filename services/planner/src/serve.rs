//! The planner process: reads `plan/request`, plans, writes `plan/trajectory`.

use std::process::ExitCode;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{Header, PlanRefusal, PlanRequest, PlanStatus, PlanTrajectory, ProcessState};
use throwcell_bus::{Bus, BusError};
use throwcell_config::{CellConfig, Lying};
use throwcell_model::{Cell, FlightModel, Goal, LandingPoint, ReachError, TracedCurves};
use throwcell_plan::{Plan, PlanError, Planner};
use throwcell_process::{main_of, CommonArgs};

#[derive(clap::Args)]
pub struct ServeArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// The landing curves at the nests, traced by the launcher (`curves.json`): the planners
    /// start from them instead of tracing their own.
    #[arg(long)]
    curves: Option<std::path::PathBuf>,
}

pub fn run(args: ServeArgs) -> ExitCode {
    main_of("throwcell-planner", || {
        let s = args.common.start("planner")?;
        let traced = throwcell_process::curves::read_or_trace(args.curves.as_deref());
        serve(&s.config, &s.cell, s.restarted, &traced).map_err(throwcell_process::failed("planner"))
    })
}

/// The ways parts lie, with their cells and flight models, index by index.
type Presented = (Vec<Lying>, Vec<Cell>, Vec<Box<dyn FlightModel>>);

/// Each kind of part and way it lies on the arm, by the requests' kind and presentation
/// indices, with its cell and flight model.
fn presented(config: &CellConfig) -> Result<Presented, String> {
    let lying = config.lyings();
    let cells = lying
        .iter()
        .map(|l| config.cell_presented(l.kind as usize, l.presentation as usize))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let models = lying
        .iter()
        .zip(&cells)
        .map(|(l, cell)| config.flight_model_presented(l.kind as usize, l.presentation as usize, cell))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    Ok((lying, cells, models))
}

/// The landing points a goal near them is solved on: every nest of the sort and every site of
/// the assembly, at each ẏ the scheduler may choose.
fn anchors(config: &CellConfig) -> Vec<LandingPoint> {
    let y_dots = config.sort.y_dot.values().unwrap_or_default();
    let layouts = [config.layout().ok(), config.assembly().ok()];
    let nests = layouts
        .iter()
        .flatten()
        .flat_map(|l| l.pallets.iter().flat_map(|p| &p.nests));
    nests.flat_map(|n| n.landing_points(&y_dots)).collect()
}

/// Serves requests until a stop is requested. A restarted planner serves none sent before it
/// joined: the scheduler sends again what it still waits for when it hears the planner is ready.
fn serve(config: &CellConfig, cell_name: &str, restarted: bool, traced: &TracedCurves) -> Result<(), String> {
    // One planner per kind of part and way it lies on the arm.
    let (lying, cells, models) = presented(config)?;
    let planners = (lying.iter().zip(&cells).zip(&models))
        .map(|((&l, cell), model)| {
            let given = traced.of(l).map(|c| (c.braking, c.at, c.branches.clone()));
            Planner::new(cell, model.as_ref(), config.planner.clone())
                .map(|p| p.with_anchors(anchors(config)).with_traced(given))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let model = &models[0];
    let bus = Bus::open(cell_name, "planner").map_err(|e| e.to_string())?;
    let requests = bus
        .subscriber::<PlanRequest>(config.bus.wait)
        .map_err(|e| e.to_string())?;
    let plans = bus.publisher::<PlanTrajectory>().map_err(|e| e.to_string())?;
    if restarted {
        let passed = requests
            .pass_over(throwcell_process::HISTORY_WITHIN)
            .map_err(|e| e.to_string())?;
        tracing::info!(passed, "requests sent before the restart passed over");
    }
    bus.announce(ProcessState::Ready).map_err(|e| e.to_string())?;
    tracing::info!(cell = cell_name, flight_model = model.name(), "planner ready");
    loop {
        // Idle, it hands late subscribers the latest plans every 20 ms.
        let request = match requests.recv_timeout(Duration::from_millis(20)) {
            Ok(Some(r)) => r,
            Ok(None) => {
                plans.update_connections().map_err(|e| e.to_string())?;
                continue;
            }
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e.to_string()),
        };
        let mut out = PlanTrajectory {
            header: Header::new(0, request.header.time_ns, request.part_id),
            part_id: request.part_id,
            intent: request.intent,
            kind: request.kind,
            presentation: request.presentation,
            ..Default::default()
        };
        let planner = lying
            .iter()
            .position(|&l| l == Lying::new(request.kind, request.presentation))
            .map(|i| &planners[i]);
        if planner.is_none() {
            tracing::warn!(
                part = request.part_id,
                kind = request.kind,
                presentation = request.presentation,
                "a plan request for a kind of part (or a way it lies) the cell does not have"
            );
            out.refuse(PlanRefusal::InvalidRequest, &[]);
        } else if let Some(planner) = planner {
            let [x, y, phi, y_dot] = request.goal;
            let started = Instant::now();
            let first = (request.braking > 0.0).then_some(request.braking);
            let result = planner.plan_trying_first(&Goal { x, y, phi, y_dot }, first);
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
                    let (refusal, band) = refusal(&e);
                    out.refuse(refusal, &band);
                    tracing::warn!(event = "plan", part = request.part_id, solve_ms, kind = refusal.name(), error = %e, "no plan");
                }
            }
        }
        if let Err(e) = plans.send(&out) {
            tracing::error!(part = request.part_id, error = %e, "could not deliver the plan");
        }
    }
    let _ = bus.announce(ProcessState::Stopping);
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

/// The refusal that travels on `plan/trajectory` for a planner error, with the reachable band
/// ((min, max) of φ, rad) when the orientation is the reason. The one mapping from the
/// planner's errors to the wire: every variant is named, so a new one cannot go unmapped.
pub fn refusal(e: &PlanError) -> (PlanRefusal, Vec<[f64; 2]>) {
    let code = match e {
        PlanError::Unreachable(r) => match r {
            ReachError::NonFiniteGoal { .. } => PlanRefusal::NonFiniteGoal,
            ReachError::RadiusBeyondArm { .. } => PlanRefusal::RadiusBeyondArm,
            ReachError::RadiusInsideHub { .. } => PlanRefusal::RadiusInsideHub,
            ReachError::SpeedBeyondLimit { .. } => PlanRefusal::SpeedBeyondLimit,
            ReachError::AngleBeyondLimit { .. } => PlanRefusal::AngleBeyondLimit,
            ReachError::NoFlight => PlanRefusal::NoFlight,
            ReachError::OrientationOutOfReach { intervals, .. } => {
                let band = intervals.iter().map(|i| [i.min, i.max]).collect();
                return (PlanRefusal::OrientationOutOfReach, band);
            }
        },
        PlanError::NoFeasiblePlan { .. } => PlanRefusal::NoFeasiblePlan,
        PlanError::NoSeparation { .. } => PlanRefusal::NoSeparation,
        // The planner's own settings and cell are checked when it starts; these and a solver
        // that cannot be set up are its own failures, not the request's.
        PlanError::Settings { .. } | PlanError::Cell(_) | PlanError::BrakingTorque { .. } | PlanError::Sqp(_) => {
            PlanRefusal::Internal
        }
    };
    (code, Vec::new())
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::Topic;
    use throwcell_model::PhiInterval;

    #[test]
    fn orientation_refusals_carry_the_band() {
        let e = PlanError::Unreachable(ReachError::OrientationOutOfReach {
            phi_deg: 150.0,
            x: 0.0,
            y: 0.4,
            y_dot: 0.0,
            intervals: vec![PhiInterval { min: 0.5, max: 1.5 }, PhiInterval { min: 2.0, max: 2.5 }],
        });
        let (refusal, band) = refusal(&e);
        assert_eq!(refusal, PlanRefusal::OrientationOutOfReach);
        assert_eq!(refusal.status(), PlanStatus::OutOfReach);
        assert_eq!(band, vec![[0.5, 1.5], [2.0, 2.5]]);
        let mut out = PlanTrajectory::default();
        out.refuse(refusal, &band);
        assert!(out.validate().is_ok());
        assert_eq!(out.refusal(), Some(PlanRefusal::OrientationOutOfReach));
        assert_eq!(out.reach_band(), Some(&band[..]));
    }

    #[test]
    fn limits_keep_their_codes() {
        let speed = PlanError::Unreachable(ReachError::SpeedBeyondLimit {
            needed: 20.0,
            max: 12.0,
        });
        assert_eq!(refusal(&speed), (PlanRefusal::SpeedBeyondLimit, vec![]));
        assert_eq!(PlanRefusal::SpeedBeyondLimit.code(), 3);
        let goal = PlanError::Unreachable(ReachError::NonFiniteGoal { field: "x" });
        assert_eq!(refusal(&goal).0.status(), PlanStatus::BadInput);
        let none = PlanError::NoFeasiblePlan {
            starts: 32,
            least_violation: 0.1,
        };
        assert_eq!(refusal(&none).0, PlanRefusal::NoFeasiblePlan);
    }
}

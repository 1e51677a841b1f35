//! The paper's goal (0 m, 0.4 m, 150°, 0 m/s) with the paper's cell and settings.

use throwcell_model::{Cell, Goal, IdealFlight};
use throwcell_plan::{Plan, Planner, PlannerSettings};

fn paper_plan(settings: PlannerSettings) -> Plan {
    let cell = Cell::paper();
    let model = IdealFlight::new(&cell);
    let planner = Planner::new(&cell, &model, settings).unwrap();
    planner
        .plan(&Goal {
            x: 0.0,
            y: 0.4,
            phi: 150f64.to_radians(),
            y_dot: 0.0,
        })
        .unwrap()
}

#[test]
fn paper_goal_lands_in_the_papers_ranges() {
    let t = std::time::Instant::now();
    let p = paper_plan(PlannerSettings::default());
    eprintln!("{:?} ms", t.elapsed().as_secs_f64() * 1e3);
    eprintln!("{p:#?}");
    assert!(
        (0.34..=0.375).contains(&p.release.theta),
        "θ_t = {}",
        p.release.theta
    );
    assert!(
        (9.2..=9.4).contains(&p.release.theta_dot),
        "θ̇_t = {}",
        p.release.theta_dot
    );
    assert!((-0.65..=-0.50).contains(&p.theta0), "θ_0 = {}", p.theta0);
    assert!(
        (0.18..=0.21).contains(&p.release_time),
        "t_t = {}",
        p.release_time
    );
}

use throwcell_model::{Cell, Goal, IdealFlight};
use throwcell_plan::{Planner, PlannerSettings};
#[test]
fn dbg() {
    let cell = Cell::paper();
    let model = IdealFlight::new(&cell);
    let goal = Goal { x: 0.0, y: 0.4, phi: 150f64.to_radians(), y_dot: 0.0 };
    for threads in [1, 2] {
        let planner = Planner::new(&cell, &model, PlannerSettings { threads, ..Default::default() }).unwrap();
        let mut ts = vec![];
        let mut p = None;
        for _ in 0..7 {
            let t = std::time::Instant::now();
            p = Some(planner.plan(&goal).unwrap());
            ts.push(t.elapsed().as_secs_f64() * 1e3);
        }
        ts.sort_by(|a, b| a.total_cmp(b));
        let p = p.unwrap();
        eprintln!("threads {threads}: median {:.1} ms min {:.1} obj {} sqp {} qp {}", ts[3], ts[0], p.objective, p.sqp_iterations, p.qp_iterations);
    }
}

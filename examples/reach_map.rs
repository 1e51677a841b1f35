//! Scratch: where can kind K land with φ = PHI (deg)?
use throwcell_config::CellConfig;
use throwcell_model::LandingPoint;
use throwcell_plan::Planner;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let kind: usize = a[1].parse().unwrap();
    let phi: f64 = a[2].parse::<f64>().unwrap().to_radians();
    let config = CellConfig::default();
    let cell = config.cell_for(kind).unwrap();
    let model = config.flight_model_for(kind, &cell).unwrap();
    let planner = Planner::new(&cell, model.as_ref(), config.planner.clone()).unwrap();
    for y in [0.15, 0.2, 0.25, 0.3, 0.35, 0.4] {
        let mut line = format!("y {y:.2}:");
        for x in [-0.35, -0.4, -0.45, -0.5, -0.55, -0.6] {
            let mut s = String::new();
            for y_dot in [-0.5, -1.0, -1.5, -2.0, -2.5] {
                let band = planner.reach(&LandingPoint { x, y, y_dot });
                let ok = band
                    .iter()
                    .any(|i| (-2..=2).any(|k| i.contains(phi + k as f64 * std::f64::consts::TAU)));
                s.push(if ok { '#' } else { '.' });
            }
            line += &format!(" x{x:.2} {s}");
        }
        println!("{line}");
    }
}

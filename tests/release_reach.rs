//! The orientations the release model says a landing point can be reached with contain what
//! the simulated plant produces there, for a sample of commands inside the arm's limits.

use throwcell_model::{
    orientation, reachable_orientations, Cell, LandingPoint, PartShape, ReleaseFlight, ReleaseParams, SearchOptions,
};
use throwcell_plant::{DrivenThrow, PlantParams};

#[test]
fn reachable_band_contains_the_plants_outcomes() {
    let cell = Cell::paper();
    let shape = PartShape::Rectangle {
        width: 0.06,
        height: 0.03,
    };
    let braking = 250.0;
    let model = ReleaseFlight::new(&cell, &shape, &ReleaseParams::default(), braking).unwrap();
    let params = PlantParams {
        nests: Vec::new(),
        ..PlantParams::default()
    };
    let tolerance = 3f64.to_radians();
    for (theta, theta_dot, radius) in [
        (0.35, 8.0, 0.25),
        (0.2, 10.0, 0.2),
        (0.5, 7.0, 0.27),
        (0.3, 11.0, 0.18),
        (0.1, 9.0, 0.22),
        (0.4, 6.0, 0.15),
    ] {
        let throw = DrivenThrow {
            theta,
            theta_dot,
            radius,
            braking,
            accel: 60.0,
        };
        let out = throw.run(&params, 0.2).expect("the part flies");
        let s = out.state;
        let at = LandingPoint {
            x: s.pose.x,
            y: s.pose.y,
            y_dot: s.velocity.y_dot,
        };
        let band = reachable_orientations(&model, &cell, &at, &SearchOptions::default());
        let widened: Vec<_> = band
            .iter()
            .map(|i| orientation::PhiInterval {
                min: i.min - tolerance,
                max: i.max + tolerance,
            })
            .collect();
        eprintln!(
            "θ_t {theta} θ̇_t {theta_dot} r {radius}: plant φ {:.1}° at ({:.3}, {:.3}, ẏ {:.3}); band {}",
            s.pose.phi.to_degrees(),
            at.x,
            at.y,
            at.y_dot,
            orientation::describe(&band)
        );
        assert!(
            widened.iter().any(|i| i.contains(s.pose.phi)),
            "plant φ {:.1}° outside {}",
            s.pose.phi.to_degrees(),
            orientation::describe(&band)
        );
    }
}

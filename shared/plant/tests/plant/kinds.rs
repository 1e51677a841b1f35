//! The part kinds: polygons on the plate with the polygon's mass properties, thrown like the block.

use crate::fit;
use crate::flight::reference_throw;
use crate::throw::run_part;
use throwcell_model::PartShape;
use throwcell_plant::{PartParams, Plant, PlantParams, Presentation};

fn kinds() -> [(&'static str, PartParams); 3] {
    [
        ("block", PartParams::block()),
        ("H", crate::h_part()),
        ("T", crate::t_part()),
    ]
}

/// The model's shape of a kind, for an independent check of the mass properties.
fn model_shape(p: &PartParams) -> PartShape {
    match p.outline.is_empty() {
        true => PartShape::Rectangle {
            width: p.length,
            height: p.height,
        },
        false => PartShape::Polygon {
            vertices: p.outline.clone(),
        },
    }
}

#[test]
fn kinds_rest_against_the_stopper_with_their_polygons_mass_properties() {
    for (name, part) in kinds() {
        let model = model_shape(&part).mass_properties(part.mass).unwrap();
        assert!(
            (part.inertia() - model.inertia).abs() < 1e-12 * model.inertia.max(1.0),
            "{name}"
        );
        assert!((part.com_height() - model.d).abs() < 1e-12, "{name}");
        for presentation in [Presentation::Upright, Presentation::Mirrored] {
            for theta0 in [0.0, 0.3] {
                let mut plant = Plant::new(&PlantParams::default()).unwrap();
                let radius = 0.15;
                plant.load_part_as(&part, presentation, radius, theta0, None).unwrap();
                let (mass, inertia) = plant.part_mass_properties().unwrap();
                assert!((mass - part.mass).abs() < 1e-9, "{name}: mass {mass}");
                assert!(
                    (inertia - model.inertia).abs() < 1e-6 * model.inertia,
                    "{name}: inertia {inertia} vs {}",
                    model.inertia
                );
                let (s, c) = theta0.sin_cos();
                let mut reading = plant.arm();
                for _ in 0..500 {
                    let g = part.mass * 9.81 * (radius * c - model.d * s);
                    reading = plant.step(g + 400.0 * (theta0 - reading.theta) - 12.0 * reading.theta_dot);
                }
                let p = plant.part_pose().unwrap();
                let (along, across) = (c * p.x + s * p.y, -s * p.x + c * p.y);
                assert!(
                    (along - radius).abs() < 0.3e-3 && (across - model.d).abs() < 0.3e-3,
                    "{name} {presentation:?} θ0 {theta0}: rests at {along}, {across} (d {})",
                    model.d
                );
                assert!((p.phi - theta0).abs() < 1e-3, "{name}: turned to {}", p.phi);
                assert_eq!(plant.released_at(), None, "{name} left the arm");
            }
        }
    }
}

#[test]
fn an_h_and_a_t_are_thrown_and_fly() {
    let params = PlantParams::default();
    for (name, part) in kinds().into_iter().skip(1) {
        let out = run_part(&params, &part, &reference_throw(), 0.5);
        let plant = &out.plant;
        let released = plant.released_at().expect("the part left the arm");
        assert!(released - out.brake_time < 20e-3, "{name}: released {released}");
        let touchdown = plant.touchdown_at().unwrap_or(plant.time());
        let (t0, t1) = (released + 2e-3, touchdown - 2e-3);
        let flight: Vec<_> = plant
            .trajectory()
            .iter()
            .filter(|s| s.time >= t0 && s.time <= t1)
            .collect();
        assert!(flight.len() > 100, "{name}: flew {} ticks", flight.len());
        let t: Vec<f64> = flight.iter().map(|s| s.time - t0).collect();
        let x: Vec<f64> = flight.iter().map(|s| s.pose.x).collect();
        let phi: Vec<f64> = flight.iter().map(|s| s.pose.phi).collect();
        let (_, vx, rx) = fit::line(&t, &x);
        let (_, spin, rphi) = fit::line(&t, &phi);
        eprintln!("{name}: vx {vx:.3} m/s, spin {spin:.3} rad/s");
        assert!(
            fit::max_abs(&rx) < 0.5e-3 && fit::max_abs(&rphi) < 1e-3,
            "{name}: not ballistic"
        );
        assert!(
            vx < 0.0 && spin > 0.0 && spin < reference_throw().release_speed,
            "{name}"
        );
    }
}

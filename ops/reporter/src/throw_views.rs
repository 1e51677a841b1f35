//! One throw's recording turned into what its figures show.

use crate::run_data::ThrowData;
use crate::scene::{self, Polygon, Scene};
use crate::series::{self, ArmSeries};
use throwcell_config::CellConfig;
use throwcell_control::ThrowReference;
use throwcell_fit::Pose;
use throwcell_model::Cell;
use throwcell_plant::PlantParams;

/// A throw's series and scene.
#[derive(Debug, Clone)]
pub struct ThrowView {
    pub part: u64,
    pub planned: ArmSeries,
    pub measured: ArmSeries,
    /// Planned release time, s from the motion's start.
    pub release: f64,
    pub scene: Scene,
}

/// Seconds shown before the motion's start and after the arm's planned rest.
const LEAD: f64 = 0.05;

/// The view of `throw` in a cell with pallet nests `nests`; `None` when it was not planned or
/// never started.
pub fn view(throw: &ThrowData, config: &CellConfig, cell: &Cell, nests: &[Polygon]) -> Option<ThrowView> {
    let plan = throw.planned()?;
    let started = throw.started?;
    let motion = ThrowReference {
        control: plan.control_points()?.to_vec(),
        dt: plan.dt,
        braking_deceleration: plan.braking_deceleration,
        radius: throw.radius.unwrap_or(plan.release[2]),
    };
    let planned = series::planned_series(cell, &motion, 1e-3);
    let start = started.start_ns as f64 * 1e-9;
    let release = (started.release_ns.saturating_sub(started.start_ns)) as f64 * 1e-9;
    let end = planned.t.last().copied().unwrap_or(release) + LEAD;
    let measured = series::measured_series(cell, &throw.states, start, (-LEAD, end), release, motion.radius);
    Some(ThrowView {
        part: throw.part,
        scene: throw_scene(throw, config, cell, (start, release, motion.radius), nests),
        planned,
        measured,
        release,
    })
}

/// The scene of a throw: the arm every 20 ms from the motion's start to release (`motion`:
/// start, cell time s; release, s from the start; the part's radius, m), the part every 10th
/// camera frame, the goal pose and the nests.
pub fn throw_scene(
    throw: &ThrowData,
    config: &CellConfig,
    cell: &Cell,
    motion: (f64, f64, f64),
    nests: &[Polygon],
) -> Scene {
    let (start, release, radius) = motion;
    // The configuration was validated when it was read: its outline has a centre of mass.
    let outline = config.part.shape.outline_about_com().unwrap_or_default();
    let reach = cell.arm.reach;
    let moving: Vec<_> = throw
        .states
        .iter()
        .filter(|s| s.t >= start && s.t <= start + release)
        .copied()
        .collect();
    let snapshots = scene::thinned(&moving, 20);
    let poses: Vec<Pose> = throw
        .frames
        .iter()
        .filter_map(|f| throwcell_fit::pose(&config.part.markers, f.valid_markers()?))
        .collect();
    let goal = throw.record.as_ref().map(|r| r.goal).map(|g| Pose {
        x: g[0],
        y: g[1],
        phi: g[2].to_radians(),
    });
    Scene {
        arm: snapshots.iter().map(|s| scene::arm_at(s.theta, reach)).collect(),
        part_on_arm: snapshots
            .iter()
            .map(|s| scene::placed(&outline, &scene::on_arm(s.theta, radius, cell.part.d)))
            .collect(),
        flight: scene::thinned(&poses, 10)
            .iter()
            .map(|p| scene::placed(&outline, p))
            .collect(),
        path: poses.iter().map(|p| [p.x, p.y]).collect(),
        goal: goal.map(|g| scene::placed(&outline, &g)).unwrap_or_default(),
        nests: nests.to_vec(),
    }
}

/// The outlines of the simulated cell's nests.
pub fn nests(plant: &PlantParams) -> Vec<Polygon> {
    plant
        .nests
        .iter()
        .map(|n| scene::nest_outline(n.x, n.y, n.angle, n.inner_width, n.wall_height, n.thickness))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::series::StateSample;
    use throwcell_bus::topics::{PlanStatus, PlanTrajectory, ThrowStarted};

    #[test]
    fn a_planned_throw_has_both_series_and_a_scene() {
        let config = CellConfig::default();
        let cell = config.cell().unwrap();
        let mut plan = PlanTrajectory {
            status: PlanStatus::Planned.code(),
            dt: 0.02,
            braking_deceleration: 250.0,
            release: [0.3, 5.0, 0.25, 0.3],
            ..PlanTrajectory::default()
        };
        let control: Vec<f64> = (0..13)
            .map(|j| -0.5 + 0.01 * (j as f64 - 1.0).max(0.0).powi(2))
            .collect();
        assert!(plan.set_control_points(&control));
        let throw = ThrowData {
            part: 1,
            plan: Some(plan),
            started: Some(ThrowStarted {
                start_ns: 1_000_000_000,
                release_ns: 1_200_000_000,
                goal_ns: 1_500_000_000,
                ..ThrowStarted::default()
            }),
            states: (0..600)
                .map(|k| StateSample {
                    t: 0.9 + k as f64 * 1e-3,
                    theta: -0.5,
                    theta_dot: 0.0,
                    tau: 0.0,
                })
                .collect(),
            ..ThrowData::default()
        };
        let plant = PlantParams::from_sim_table(&config.sim, &config.part.markers, None).unwrap();
        let nests = nests(&plant);
        assert_eq!(nests.len(), plant.nests.len());
        let v = view(&throw, &config, &cell, &nests).unwrap();
        assert!((v.release - 0.2).abs() < 1e-12);
        assert!(v.planned.len() > 200 && v.measured.len() > 200);
        assert_eq!(v.scene.arm.len(), v.scene.part_on_arm.len());
        assert!(v.scene.arm.len() >= 10);
        assert_eq!(v.scene.nests, nests);
        assert!(view(&ThrowData::default(), &config, &cell, &nests).is_none());
    }
}

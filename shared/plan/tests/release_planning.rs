//! Planning under the release model: the braking shapes the release, so a goal out of reach
//! at the preferred deceleration is planned at another one within the torque limit; and where
//! release states on both sides of the spin's peak reach a goal, the plan takes the one whose
//! outcome turns with the command.

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test's panic

use throwcell_model::{Cell, FlightModel, Goal, LandingPoint, PartShape, ReleaseFlight, ReleaseParams};
use throwcell_plan::{Planner, PlannerSettings};

fn release(braking: f64) -> ReleaseFlight {
    let shape = PartShape::Rectangle {
        width: 0.06,
        height: 0.03,
    };
    ReleaseFlight::new(&Cell::paper(), &shape, &ReleaseParams::default(), braking).unwrap()
}

#[test]
fn goal_out_of_reach_at_the_preferred_braking_is_planned_at_another() {
    let cell = Cell::paper();
    let settings = PlannerSettings {
        starts: 8,
        ..PlannerSettings::default()
    };
    let model = release(settings.braking_deceleration);
    let planner = Planner::new(&cell, &model, settings.clone()).unwrap();
    let at = LandingPoint {
        x: 0.0,
        y: 0.4,
        y_dot: 0.0,
    };
    let band_preferred = throwcell_model::reachable_orientations(&model, &cell, &at, &Default::default());
    let band_any = planner.reach(&at);
    // φ = 0° lies outside the band at 250 rad/s² but inside the union over the brakings.
    assert!(!band_preferred.iter().any(|i| i.contains(0.0)), "{band_preferred:?}");
    assert!(band_any.iter().any(|i| i.contains(0.0)), "{band_any:?}");
    let goal = Goal {
        x: 0.0,
        y: 0.4,
        phi: 0.0,
        y_dot: 0.0,
    };
    let plan = planner.plan(&goal).unwrap();
    let b = plan.braking.deceleration;
    assert!(
        b != settings.braking_deceleration && (settings.braking_min..=300.0).contains(&b),
        "{b}"
    );
    assert!(plan.braking.peak_torque < cell.arm.tau_max);
    // The plan's release reaches the goal under the release model braking as planned.
    let z = release(b).value(&plan.release);
    let dphi = z[2] - std::f64::consts::TAU * (z[2] / std::f64::consts::TAU).round();
    assert!(
        z[0].abs() < 1e-3 && (z[1] - 0.4).abs() < 1e-3 && dphi.abs() < 0.01 && z[3].abs() < 0.01,
        "{z:?}"
    );
}

#[test]
fn where_both_branches_reach_the_goal_the_rising_one_is_planned() {
    let cell = Cell::paper();
    let settings = PlannerSettings {
        starts: 8,
        ..PlannerSettings::default()
    };
    let model = release(settings.braking_deceleration);
    let planner = Planner::new(&cell, &model, settings).unwrap();
    // A low, slow throw: one release below the spin's peak (rising), one above it (falling).
    let goal = Goal {
        x: 0.15,
        y: 0.15,
        phi: 60f64.to_radians(),
        y_dot: -0.5,
    };
    let branches = planner.release_states(&goal).unwrap();
    assert!(
        branches.iter().any(|b| b.rising()) && branches.iter().any(|b| !b.rising()),
        "{branches:?}"
    );
    assert!(branches[0].rising(), "rising solutions come first: {branches:?}");
    let plan = planner.plan(&goal).unwrap();
    assert_eq!(plan.branch, "rising");
    assert!(plan.branch_slope > 0.0);
}

#[test]
fn a_goal_near_an_anchor_is_solved_on_its_curve_whatever_was_planned_before() {
    let cell = Cell::paper();
    let settings = PlannerSettings {
        starts: 4,
        ..PlannerSettings::default()
    };
    let model = release(settings.braking_deceleration);
    let anchor = LandingPoint {
        x: 0.0,
        y: 0.4,
        y_dot: 0.0,
    };
    let anchored = || {
        Planner::new(&cell, &model, settings.clone())
            .unwrap()
            .with_anchors(vec![anchor])
    };
    // A learned virtual goal 3 mm from its nest, turned a little.
    let goal = Goal {
        x: 0.002,
        y: 0.3978,
        phi: 52f64.to_radians(),
        y_dot: -0.01,
    };
    let on_anchor = anchored().plan(&goal).unwrap();
    let own = Planner::new(&cell, &model, settings.clone())
        .unwrap()
        .plan(&goal)
        .unwrap();
    // Both reach the goal under the model; their release states are the same up to the
    // crossing's tolerance.
    for plan in [&on_anchor, &own] {
        let z = model.value(&plan.release);
        let dphi = z[2] - goal.phi - std::f64::consts::TAU * ((z[2] - goal.phi) / std::f64::consts::TAU).round();
        assert!(
            (z[0] - goal.x).abs() < 1e-4
                && (z[1] - goal.y).abs() < 1e-4
                && dphi.abs() < 1e-3
                && (z[3] - goal.y_dot).abs() < 1e-3,
            "{z:?}"
        );
    }
    let du = on_anchor.release.to_vector() - own.release.to_vector();
    assert!(du.amax() < 1e-3, "{du:?}");
    // The goal's plan does not depend on what the planner planned before, nor on whether the
    // anchor's curve was kept.
    let planner = anchored();
    let nest = Goal {
        x: anchor.x,
        y: anchor.y,
        phi: 50f64.to_radians(),
        y_dot: anchor.y_dot,
    };
    planner.plan(&nest).unwrap();
    planner.plan(&Goal { x: -0.001, ..goal }).unwrap();
    assert_eq!(planner.plan(&goal).unwrap(), on_anchor);
    // The anchor itself, and a goal beyond the anchor's reach, are solved on their own curves.
    let alone = Planner::new(&cell, &model, settings.clone()).unwrap();
    assert_eq!(planner.plan(&nest).unwrap(), alone.plan(&nest).unwrap());
    let far = Goal { x: 0.01, ..goal };
    assert_eq!(planner.plan(&far).unwrap(), alone.plan(&far).unwrap());
}

//! Checks of [`PlantParams`]: the first bad field is named in the error.

use crate::error::PlantError;
use crate::nest::{check_tilt, wrap_symmetric, NestParams, NestStyle};
use crate::outline::{Outline, Presentation};
use crate::params::{PartParams, PlantParams};
use crate::solver::SolverParams;

type Check = Result<(), PlantError>;

impl PlantParams {
    /// Checks every field; the error names the first bad one by its path (`arm.tau_max`,
    /// `nests[0].inner_width`, …).
    pub fn validate(&self) -> Result<(), PlantError> {
        let a = &self.arm;
        positive("arm.length", a.length)?;
        positive("arm.width", a.width)?;
        positive("arm.thickness", a.thickness)?;
        positive("arm.density", a.density)?;
        non_negative("arm.motor_inertia", a.motor_inertia)?;
        within("arm.torque_constant_error", a.torque_constant_error, -0.5, 0.5)?;
        positive("arm.tau_max", a.tau_max)?;
        non_negative("arm.viscous_friction", a.viscous_friction)?;
        non_negative("arm.plate_friction", a.plate_friction)?;
        within("arm.watchdog", a.watchdog, 0.0, 10.0)?;
        positive("arm.watchdog_deceleration", a.watchdog_deceleration)?;

        let p = &self.part;
        check_part(p, self, "part")?;

        let s = &self.stoppers;
        positive("stoppers.height", s.height)?;
        if s.height >= p.height {
            return Err(PlantError::param(
                "stoppers.height",
                s.height,
                "must be lower than the part",
            ));
        }
        positive("stoppers.width", s.width)?;
        non_negative("stoppers.friction", s.friction)?;
        non_negative("stoppers.outer_clearance", s.outer_clearance)?;
        non_negative("stoppers.inner_clearance", s.inner_clearance)?;

        let v = &self.solver;
        check_solver(v)?;

        let c = &self.camera;
        non_negative("camera.noise_sigma", c.noise_sigma)?;
        finite("camera.offset_x", c.offset_x)?;
        finite("camera.offset_y", c.offset_y)?;
        within("camera.frame_rate", c.frame_rate, 1.0e-3, 1.0 / v.tick * (1.0 + 1.0e-9))?;
        check_markers(c)?;

        for (k, n) in self.nests.iter().enumerate() {
            check_nest(n, &format!("nests[{k}]"))?;
        }
        for (k, pallet) in self.pallets.iter().enumerate() {
            if !pallet.outline.is_empty() {
                Outline::new(&pallet.outline, Presentation::Upright, &format!("pallets[{k}].outline"))?;
            }
            for (j, n) in pallet.nests.iter().enumerate() {
                check_nest(n, &format!("pallets[{k}].nests[{j}]"))?;
            }
        }

        finite("floor_y", self.floor_y)?;
        if self.floor_y >= -a.reach() {
            return Err(PlantError::param(
                "floor_y",
                self.floor_y,
                "the floor must lie below the arm's reach",
            ));
        }
        non_negative("floor_friction", self.floor_friction)?;
        positive("gravity", self.gravity)?;
        Ok(())
    }
}

/// Checks a part's fields (named `{prefix}.mass`, …) against the cell's arm: positive sizes
/// and mass, a simple outline whose extents are `length` × `height` (within 0.1 mm) with its
/// centre of mass above its resting edge, a symmetry order from 1 to 12.
pub(crate) fn check_part(p: &PartParams, cell: &PlantParams, prefix: &str) -> Check {
    positive(&format!("{prefix}.mass"), p.mass)?;
    positive(&format!("{prefix}.length"), p.length)?;
    positive(&format!("{prefix}.height"), p.height)?;
    within(&format!("{prefix}.restitution"), p.restitution, 0.0, 1.0)?;
    within(&format!("{prefix}.symmetry"), f64::from(p.symmetry), 1.0, 12.0)?;
    if p.length >= cell.arm.length {
        return Err(PlantError::param(
            format!("{prefix}.length"),
            p.length,
            "the part must be shorter than the arm",
        ));
    }
    if p.outline.is_empty() {
        return Ok(());
    }
    let o = Outline::new(&p.outline, Presentation::Upright, &format!("{prefix}.outline"))?;
    let [u0, u1, v0, v1] = o.bounds();
    for (field, size, extent) in [("length", p.length, u1 - u0), ("height", p.height, v1 - v0)] {
        if (size - extent).abs() > 1.0e-4 {
            let why = format!("must be the outline's extent, {extent:.4} m");
            return Err(PlantError::param(format!("{prefix}.{field}"), size, why));
        }
    }
    let (lo, hi) = o.resting_edge();
    if !(lo < 0.0 && 0.0 < hi) {
        let why = "the centre of mass must lie above the resting edge (the lowest vertices)";
        return Err(PlantError::param(format!("{prefix}.outline"), o.centroid[0], why));
    }
    Ok(())
}

/// Checks a nest's fields, named `{prefix}.x`, …; a pocket needs a goal and a tilt at which
/// it holds a part.
fn check_nest(n: &NestParams, prefix: &str) -> Check {
    finite(&format!("{prefix}.x"), n.x)?;
    finite(&format!("{prefix}.y"), n.y)?;
    finite(&format!("{prefix}.angle"), n.angle)?;
    positive(&format!("{prefix}.thickness"), n.thickness)?;
    non_negative(&format!("{prefix}.friction"), n.friction)?;
    if let Some(g) = n.goal {
        for (k, value) in g.iter().enumerate() {
            finite(&format!("{prefix}.goal[{k}]"), *value)?;
        }
    }
    match n.style {
        NestStyle::Site => {
            if n.goal.is_none() {
                return Err(PlantError::param(
                    format!("{prefix}.goal"),
                    f64::NAN,
                    "a site needs a goal",
                ));
            }
            positive(&format!("{prefix}.mouth_radius"), n.mouth_radius)?;
            positive(&format!("{prefix}.capture"), n.capture)?;
        }
        NestStyle::Box => {
            positive(&format!("{prefix}.inner_width"), n.inner_width)?;
            positive(&format!("{prefix}.wall_height"), n.wall_height)?;
        }
        NestStyle::Pocket => {
            if n.goal.is_none() {
                return Err(PlantError::param(
                    format!("{prefix}.goal"),
                    f64::NAN,
                    "a pocket needs a goal",
                ));
            }
            let tilt = wrap_symmetric(n.angle, 1);
            check_tilt(&format!("{prefix}.angle"), tilt)?;
            if n.friction >= tilt.tan() {
                let why = "a pocket's friction must be below tan(angle), so that the part slides into the seat";
                return Err(PlantError::param(format!("{prefix}.friction"), n.friction, why));
            }
            positive(&format!("{prefix}.floor_length"), n.floor_length)?;
            positive(&format!("{prefix}.backstop_height"), n.backstop_height)?;
            non_negative(&format!("{prefix}.lip_height"), n.lip_height)?;
            positive(&format!("{prefix}.mouth_radius"), n.mouth_radius)?;
        }
    }
    Ok(())
}

fn finite(field: &str, value: f64) -> Check {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlantError::param(field, value, "must be a finite number"))
    }
}

fn positive(field: &str, value: f64) -> Check {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(PlantError::param(field, value, "must be positive"))
    }
}

fn non_negative(field: &str, value: f64) -> Check {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(PlantError::param(field, value, "must not be negative"))
    }
}

/// Checks the time stepping.
fn check_solver(v: &SolverParams) -> Check {
    within("solver.tick", v.tick, 1.0e-5, 0.02)?;
    within("solver.steps_per_tick", f64::from(v.steps_per_tick), 1.0, 64.0)?;
    within(
        "solver.release_steps_per_tick",
        f64::from(v.release_steps_per_tick),
        1.0,
        1024.0,
    )?;
    within(
        "solver.edge_steps_per_tick",
        f64::from(v.edge_steps_per_tick),
        f64::from(v.release_steps_per_tick),
        16384.0,
    )?;
    if !v.edge_steps_per_tick.is_multiple_of(v.release_steps_per_tick.max(1)) {
        return Err(PlantError::param(
            "solver.edge_steps_per_tick",
            f64::from(v.edge_steps_per_tick),
            "must be a multiple of solver.release_steps_per_tick",
        ));
    }
    within("solver.edge_band", v.edge_band, 0.0, 1.0e-3)?;
    within(
        "solver.slide_steps_per_tick",
        f64::from(v.slide_steps_per_tick),
        1.0,
        f64::from(v.release_steps_per_tick),
    )?;
    within("solver.liftoff_time", v.liftoff_time, 0.0, v.tick)?;
    within("solver.liftoff_push", v.liftoff_push, 0.0, 1.0)?;
    within(
        "solver.touch_steps_per_tick",
        f64::from(v.touch_steps_per_tick),
        1.0,
        f64::from(v.release_steps_per_tick),
    )?;
    within(
        "solver.rest_steps_per_tick",
        f64::from(v.rest_steps_per_tick),
        1.0,
        f64::from(v.steps_per_tick),
    )?;
    within("solver.substeps", f64::from(v.substeps), 1.0, 64.0)?;
    positive("solver.contact_frequency", v.contact_frequency)?;
    non_negative("solver.contact_damping_ratio", v.contact_damping_ratio)?;
    within("solver.allowed_penetration", v.allowed_penetration, 0.0, 1.0e-3)?;
    within("solver.contact_prediction", v.contact_prediction, 1.0e-4, 0.1)?;
    Ok(())
}

fn within(field: &str, value: f64, min: f64, max: f64) -> Check {
    finite(field, value)?;
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(PlantError::param(
            field,
            value,
            format!("must lie within [{min}, {max}]"),
        ))
    }
}

/// The camera's markers: finite, and at least two 0.1 mm or more apart.
pub(crate) fn check_markers(c: &crate::CameraParams) -> Result<(), PlantError> {
    for (k, m) in c.markers.iter().enumerate() {
        finite(&format!("camera.markers[{k}][0]"), m[0])?;
        finite(&format!("camera.markers[{k}][1]"), m[1])?;
    }
    let spread = c
        .markers
        .iter()
        .any(|m| c.markers.iter().any(|n| (m[0] - n[0]).hypot(m[1] - n[1]) > 1.0e-4));
    if c.markers.len() < 2 || !spread {
        let why = "needs at least two markers 0.1 mm or more apart, so that orientation is observable";
        return Err(PlantError::param("camera.markers", c.markers.len() as f64, why));
    }
    Ok(())
}

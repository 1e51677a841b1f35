//! A nest: an open box (a floor and two side walls), or a pocket that catches a thrown part
//! and seats it at a goal pose.

use crate::error::PlantError;
use crate::outline::Presentation;
use crate::params::PartParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Tilts φ (modulo 2π / symmetry) at which a pocket seats a part, rad: from 12°, where
/// gravity along the floor (tan φ) beats the liner's friction (μ 0.15) so that the part slides
/// down into the seat wherever it stopped, to 50°, beyond which a part arriving steeply enough
/// to meet the floor comes nearly straight down onto the backstop.
pub const POCKET_TILT: (f64, f64) = (12.0 * std::f64::consts::PI / 180.0, 50.0 * std::f64::consts::PI / 180.0);

/// Friction coefficient of a pocket's liner made by [`NestParams::seated`].
pub const POCKET_FRICTION: f64 = 0.15;

/// What a nest is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NestStyle {
    /// A floor between two walls `inner_width` apart, `wall_height` high; the frame's origin is
    /// the centre of the floor's top surface.
    #[default]
    Box,
    /// A catching pocket: a floor `floor_length` long (along the frame's first axis) with a
    /// backstop `backstop_height` high at its start and an optional lip at its open end; the
    /// frame's origin is the corner where the floor's top meets the backstop's face.
    ///
    /// A thrown part arrives moving along −u (left and down) and onto the floor: the
    /// backstop stops it where its −u end touches the backstop, and since the pocket tilts up
    /// to the right (φ > 0, [`POCKET_TILT`]) the backstop is the floor's downhill end, so
    /// gravity slides the part back into the seat after any rebound. The floor, twice the
    /// part's length, is the open mouth's lead-in: a part arriving low lands on it and slides
    /// into the seat. The liner has no restitution and little friction (μ 0.15), so that the
    /// part slides rather than tips over a corner.
    ///
    /// The arrival must come into the floor: its descent angle atan(−ẏ / −ẋ) must exceed the
    /// tilt by an approach angle α. Measured (`tests/plant/pocket.rs`, launches 40 ms before
    /// the goal, every combination of position ±5 mm in x and y, orientation ±3°, speed ±10 %,
    /// spin 0 and 6 rad/s: 108 arrivals a case; seated = within 5° and 3 mm of the goal):
    ///
    /// | α | tilt 12°, ẋ −2 m/s | 15°, ẋ −2 | 30°, ẋ −1.5 | 45°, ẋ −1 |
    /// |---|---|---|---|---|
    /// | 3° | 105 / 66 / 77 | 103 / 69 / 80 | 107 / 84 / 91 | 108 / 107 / 96 |
    /// | 6° | 108 / 79 / 99 | 108 / 80 / 98 | 108 / 93 / 107 | 108 / 108 / 108 |
    /// | 10° | 108 / 107 / 106 | 108 / 106 / 107 | 108 / 106 / 108 | 108 / 108 / 108 |
    /// | 20° | 108 / 108 / 108 | 108 / 108 / 108 | 108 / 108 / 108 | 103 / 108 / 106 |
    ///
    /// (seated of 108 for the block / H / T).
    ///
    /// With the cell's accuracy (±3 mm, ±1°, same speeds and spins) every arrival with α of
    /// 10° or 20° at tilts 15° and 30° is seated, for all three kinds. At tilt 15° and
    /// ẋ −2 m/s, α 10° is ẏ −0.93 m/s and α 20° is ẏ −1.40 m/s; ẏ −0.5 m/s (α ≈ −1°, grazing
    /// the floor) seats 84 / 52 / 36 of 108, and ẏ ≥ 0 comes at the floor from below, which
    /// no tilt that seats a part (φ > 0) can catch.
    Pocket,
    /// A place on a stack of parts (the assemble scenario): no body of its own, the parts
    /// below hold the part. A part at rest with its centre of mass within `capture` of the
    /// goal is in it; the clearance check ends within `mouth_radius`.
    ///
    /// The shipped H and T are designed for it: the T's 36 × 9 mm stem fits the H's 40 × 10 mm
    /// slots with 2 mm on each side and 1 mm at its end, so the H, its posts on the T's bar,
    /// is held within 2 mm, and the T turned over, its bar on the H's posts, likewise. Measured
    /// (`tests/plant/stack.rs`, launches 40 ms before the goal at ẋ −0.9 m/s, ẏ −2.5 m/s and a
    /// spin of 12 rad/s, each ×0.9 / 1 / 1.1; seated of 15 over y ±2 mm and φ −3°…3°):
    ///
    /// | x off the goal | −3 mm | −2 | −1 | 0 | +1 | +2 | +3 mm |
    /// |---|---|---|---|---|---|---|---|
    /// | H onto the T | 15 15 15 | 15 15 15 | 15 15 15 | 15 15 15 | 15 14 15 | 8 7 7 | 1 1 0 |
    /// | T onto the H | 15 15 15 | 15 15 15 | 15 15 15 | 15 15 15 | 15 15 15 | 15 15 15 | 15 15 15 |
    ///
    /// The H lands moving to −x: arriving past the goal, its trailing post lands on the stem's
    /// top. It seats from 3 mm short of the goal to 1 mm past it, and the T within ±3 mm.
    Site,
}

/// One nest. Its frame has its first axis along the floor; `angle` turns it counter-clockwise
/// from the cell's x axis; the origin depends on the [`NestStyle`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NestParams {
    /// x of the centre of the floor's top surface, m.
    pub x: f64,
    /// y of the centre of the floor's top surface, m.
    pub y: f64,
    /// Orientation of the nest, rad, counter-clockwise.
    pub angle: f64,
    /// Distance between the walls' inner faces, m.
    pub inner_width: f64,
    /// Height of the walls above the floor's top surface, m.
    pub wall_height: f64,
    /// Thickness of the floor and of the walls, m.
    pub thickness: f64,
    /// Friction coefficient of the nest against the part.
    pub friction: f64,
    /// Box or pocket.
    pub style: NestStyle,
    /// The pose (x, y, φ) of the part's centre of mass seated in the nest, m, m, rad: what a
    /// throw into it aims at; `None` for a box.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal: Option<[f64; 3]>,
    /// Pocket: length of the floor from the backstop's face, m.
    pub floor_length: f64,
    /// Pocket: height of the backstop above the floor, m.
    pub backstop_height: f64,
    /// Pocket: height of the lip at the floor's open end, m (0: none).
    pub lip_height: f64,
    /// Pocket or site: a part whose centre of mass is within this distance of the goal is in
    /// the nest's mouth, m.
    pub mouth_radius: f64,
    /// Site: a part at rest with its centre of mass within this distance of the goal is in it, m.
    pub capture: f64,
}

impl Default for NestParams {
    /// A level nest at the nominal goal (x 0, y 0.4), 90 mm wide inside with 25 mm walls:
    /// room for the 60 × 30 mm block lying in it in either direction.
    fn default() -> Self {
        NestParams {
            x: 0.0,
            y: 0.4,
            angle: 0.0,
            inner_width: 0.09,
            wall_height: 0.025,
            thickness: 0.005,
            friction: 0.4,
            style: NestStyle::Box,
            goal: None,
            floor_length: 0.0,
            backstop_height: 0.0,
            lip_height: 0.0,
            mouth_radius: 0.0,
            capture: 0.0,
        }
    }
}

/// A box of the nest in the nest's frame: centre (u, v) and half extents, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NestBox {
    pub centre: [f64; 2],
    pub half: [f64; 2],
}

/// `angle` wrapped into [−π/n, π/n), rad, for an n-fold symmetric part: the tilt a pocket
/// seats it at is this of its goal's φ.
pub fn wrap_symmetric(angle: f64, symmetry: u32) -> f64 {
    let period = TAU / f64::from(symmetry.max(1));
    angle - period * ((angle + 0.5 * period) / period).floor()
}

impl NestParams {
    /// A pocket that seats `part`, presented as `presentation`, with its centre of mass at
    /// `goal` = (x, y, φ), m, m, rad. Fails if the part's outline is bad or no pocket holds a
    /// part at the tilt φ modulo 2π / symmetry ([`POCKET_TILT`]).
    pub fn seated(goal: [f64; 3], part: &PartParams, presentation: Presentation) -> Result<NestParams, PlantError> {
        if let Some(k) = goal.iter().position(|g| !g.is_finite()) {
            return Err(PlantError::param(
                format!("goal[{k}]"),
                goal[k],
                "must be a finite number",
            ));
        }
        let body = part.body(presentation)?;
        let tilt = wrap_symmetric(goal[2], part.symmetry);
        check_tilt("goal[2]", tilt)?;
        let [u_min, u_max, v_min, v_max] = body.outline.bounds();
        let (length, height) = (u_max - u_min, v_max - v_min);
        let mut nest = NestParams {
            angle: tilt,
            friction: POCKET_FRICTION,
            style: NestStyle::Pocket,
            goal: Some(goal),
            floor_length: 2.0 * length,
            backstop_height: 1.5 * height,
            lip_height: 0.0,
            mouth_radius: body.outline.reach() + 0.01,
            ..NestParams::default()
        };
        // The seated centre of mass is at (−u_min, −v_min) in the nest's frame.
        let (s, c) = tilt.sin_cos();
        let (cu, cv) = (-u_min, -v_min);
        nest.x = goal[0] - (c * cu - s * cv);
        nest.y = goal[1] - (s * cu + c * cv);
        Ok(nest)
    }

    /// A site on a stack seating a part at `goal` = (x, y, φ), m, m, rad: one at rest within
    /// `capture` of it is in the site, and one within `mouth`, m, in its mouth.
    pub fn site(goal: [f64; 3], capture: f64, mouth: f64) -> NestParams {
        NestParams {
            x: goal[0],
            y: goal[1],
            angle: goal[2],
            style: NestStyle::Site,
            goal: Some(goal),
            mouth_radius: mouth,
            capture,
            ..NestParams::default()
        }
    }

    /// The nest's boxes in its frame: a box's floor and two walls, or a pocket's floor,
    /// backstop and lip; a site has none.
    pub(crate) fn boxes(&self) -> Vec<NestBox> {
        let t = self.thickness;
        if self.style == NestStyle::Site {
            return Vec::new();
        }
        if self.style == NestStyle::Pocket {
            let mut boxes = vec![
                NestBox {
                    centre: [0.5 * (self.floor_length - t), -0.5 * t],
                    half: [0.5 * (self.floor_length + t), 0.5 * t],
                },
                NestBox {
                    centre: [-0.5 * t, 0.5 * self.backstop_height],
                    half: [0.5 * t, 0.5 * self.backstop_height],
                },
            ];
            if self.lip_height > 0.0 {
                boxes.push(NestBox {
                    centre: [self.floor_length - 0.5 * t, 0.5 * self.lip_height],
                    half: [0.5 * t, 0.5 * self.lip_height],
                });
            }
            return boxes;
        }
        let half_outer = 0.5 * self.inner_width + t;
        let floor = NestBox {
            centre: [0.0, -0.5 * t],
            half: [half_outer, 0.5 * t],
        };
        let wall = |side: f64| NestBox {
            centre: [side * (0.5 * self.inner_width + 0.5 * t), 0.5 * self.wall_height],
            half: [0.5 * t, 0.5 * self.wall_height],
        };
        vec![floor, wall(-1.0), wall(1.0)]
    }

    /// A point (x, y) of the cell in the nest's frame, m.
    pub fn to_local(&self, x: f64, y: f64) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        let (dx, dy) = (x - self.x, y - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// A point of the nest's frame in the cell, m.
    pub(crate) fn to_cell(&self, u: f64, v: f64) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        [self.x + c * u - s * v, self.y + s * u + c * v]
    }

    /// Is a centre of mass at (x, y), m, inside the nest: between the walls and above the floor,
    /// no higher than `reach` above the walls' top?
    /// For a pocket: on the floor and no higher than `reach` above the backstop's top.
    pub fn contains(&self, x: f64, y: f64, reach: f64) -> bool {
        let [u, v] = self.to_local(x, y);
        match self.style {
            NestStyle::Box => u.abs() <= 0.5 * self.inner_width && v >= 0.0 && v <= self.wall_height + reach,
            NestStyle::Pocket => {
                (0.0..=self.floor_length).contains(&u) && v >= 0.0 && v <= self.backstop_height + reach
            }
            NestStyle::Site => u.hypot(v) <= self.capture,
        }
    }

    /// Has a part whose centre of mass is at (x, y), m, entered the nest's mouth: within
    /// `mouth_radius` of a pocket's goal, or inside a box ([`NestParams::contains`])?
    pub fn in_mouth(&self, x: f64, y: f64, reach: f64) -> bool {
        match (self.style, self.goal) {
            (NestStyle::Pocket | NestStyle::Site, Some(g)) => (x - g[0]).hypot(y - g[1]) <= self.mouth_radius,
            _ => self.contains(x, y, reach),
        }
    }
}

/// Checks that a pocket's tilt (`field`, rad) is one at which it holds a part.
pub(crate) fn check_tilt(field: &str, tilt: f64) -> Result<(), PlantError> {
    let (lo, hi) = POCKET_TILT;
    if (lo..=hi).contains(&tilt) {
        return Ok(());
    }
    let why = format!(
        "no pocket holds a part tilted {:.1}° (modulo its symmetry): its floor must tilt within [{:.0}°, {:.0}°], \
         where the floor and the backstop carry the part's weight",
        tilt.to_degrees(),
        lo.to_degrees(),
        hi.to_degrees()
    );
    Err(PlantError::param(field, tilt, why))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_containment_follow_the_nest_frame() {
        let nest = NestParams {
            angle: std::f64::consts::FRAC_PI_2,
            ..NestParams::default()
        };
        let [floor, left, right] = nest.boxes()[..] else {
            panic!("a box has three parts")
        };
        assert!((floor.half[0] - 0.05).abs() < 1e-12 && (floor.centre[1] + 0.0025).abs() < 1e-12);
        assert!((left.centre[0] + 0.0475).abs() < 1e-12 && (right.centre[0] - 0.0475).abs() < 1e-12);
        // Turned by 90°: the nest's "up" is the cell's −x.
        let [x, y] = nest.to_cell(0.0, 0.01);
        assert!((x + 0.01).abs() < 1e-12 && (y - 0.4).abs() < 1e-12);
        assert!(nest.contains(-0.01, 0.41, 0.0) && !nest.contains(0.01, 0.4, 0.0));
        let level = NestParams::default();
        assert!(level.contains(0.0, 0.415, 0.034) && !level.contains(0.06, 0.415, 0.034));
        assert!(!level.contains(0.0, 0.39, 0.034) && !level.contains(0.0, 0.5, 0.034));
    }
}

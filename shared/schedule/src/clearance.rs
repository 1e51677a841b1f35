//! How close a part passes to the pallets and the parts already placed on its way to a nest:
//! the least distance between its outline, swept along a predicted flight, and every obstacle.

use crate::geometry::{self, Pieces, PolygonError};
use serde::{Deserialize, Serialize};

/// The part's pose at time `t` of a predicted flight: centre of mass (x, y), m, and the angle φ
/// of its u axis, rad, cell frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseAt {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub phi: f64,
}

/// Whose body an obstacle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Owner {
    /// A pallet's body.
    Pallet(u32),
    /// A part already seated in a nest.
    Placed(u64),
}

/// A polygon, cell frame, that a flight must keep clear of.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    pub polygon: Vec<[f64; 2]>,
    pub owner: Owner,
}

impl Obstacle {
    /// A part's outline (about its centre of mass) seated at pose [x, y, φ].
    pub fn placed(part: u64, outline: &[[f64; 2]], pose: [f64; 3]) -> Self {
        let (s, c) = pose[2].sin_cos();
        Obstacle {
            polygon: outline
                .iter()
                .map(|&[u, v]| [pose[0] + c * u - s * v, pose[1] + s * u + c * v])
                .collect(),
            owner: Owner::Placed(part),
        }
    }
}

/// How densely the flight is checked and where the check ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClearanceOptions {
    /// Largest motion of any vertex of the part between two checks, m (2 mm).
    pub step: f64,
    /// The nest's mouth: the check stops at the first pose whose centre of mass is this close
    /// to the goal point, m (3 cm).
    pub mouth: f64,
}

impl Default for ClearanceOptions {
    fn default() -> Self {
        ClearanceOptions {
            step: 0.002,
            mouth: 0.03,
        }
    }
}

/// The least distance found and where.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Clearance {
    /// m; ≤ 0 is contact. Infinite when there is no obstacle.
    pub distance: f64,
    /// The (possibly interpolated) pose where it is smallest.
    pub at: PoseAt,
    /// The obstacle it is smallest to, `None` without obstacles.
    pub obstacle: Option<Owner>,
    /// The pose where the check stopped (inside the mouth, or the flight's last).
    pub stopped_at: PoseAt,
}

/// An unusable input to the clearance check.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClearanceError {
    #[error("the flight has no samples")]
    EmptyFlight,
    #[error("flight sample {0} is not finite or goes back in time")]
    BadSample(usize),
    #[error("the check's step and mouth must be finite, the step > 0 and the mouth ≥ 0")]
    BadOptions,
    #[error("the part's outline {0}")]
    Part(PolygonError),
    #[error("the obstacle of {owner:?}: {source}")]
    Obstacle { owner: Owner, source: PolygonError },
}

/// The least distance between the part (`outline` about its centre of mass, part frame) flown
/// along `flight` and the `obstacles`, checked at every sample and at interpolated poses in
/// between (x, y and φ linear in t) so that no vertex moves more than `opts.step` from one check
/// to the next, up to the first pose within `opts.mouth` of `goal` = (x, y), which is not
/// checked, or the flight's end.
pub fn clearance(
    outline: &[[f64; 2]],
    flight: &[PoseAt],
    obstacles: &[Obstacle],
    goal: [f64; 2],
    opts: &ClearanceOptions,
) -> Result<Clearance, ClearanceError> {
    if !(opts.step.is_finite() && opts.step > 0.0 && opts.mouth.is_finite() && opts.mouth >= 0.0) {
        return Err(ClearanceError::BadOptions);
    }
    let Some(&first) = flight.first() else {
        return Err(ClearanceError::EmptyFlight);
    };
    for (i, s) in flight.iter().enumerate() {
        let finite = [s.t, s.x, s.y, s.phi].iter().all(|v| v.is_finite());
        if !finite || (i > 0 && s.t < flight[i - 1].t) {
            return Err(ClearanceError::BadSample(i));
        }
    }
    let part = Pieces::new(outline).map_err(ClearanceError::Part)?;
    // Largest distance of a vertex from the centre of mass: bounds how far one moves on a turn.
    let reach = outline.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
    let bodies: Vec<(Owner, Pieces)> = obstacles
        .iter()
        .map(|o| {
            Pieces::new(&o.polygon)
                .map(|p| (o.owner, p))
                .map_err(|source| ClearanceError::Obstacle { owner: o.owner, source })
        })
        .collect::<Result<_, _>>()?;
    let world = geometry::pose(0.0, 0.0, 0.0);
    let mut best = Clearance {
        distance: f64::INFINITY,
        at: first,
        obstacle: None,
        stopped_at: *flight.last().unwrap_or(&first),
    };
    let check = |p: &PoseAt, best: &mut Clearance| -> bool {
        if (p.x - goal[0]).hypot(p.y - goal[1]) <= opts.mouth {
            best.stopped_at = *p;
            return false;
        }
        let at = geometry::pose(p.x, p.y, p.phi);
        let centre = part.centre_at(&at);
        for (owner, body) in &bodies {
            // The bounding circles give a lower bound; skip obstacles that cannot be closer.
            let c = body.centre_at(&world);
            let lower = (centre - c).length() - part.radius - body.radius;
            if lower >= best.distance {
                continue;
            }
            let d = geometry::distance(&part, &at, body, &world);
            if d < best.distance {
                *best = Clearance {
                    distance: d,
                    at: *p,
                    obstacle: Some(*owner),
                    stopped_at: best.stopped_at,
                };
            }
        }
        true
    };
    if !check(&first, &mut best) {
        return Ok(best);
    }
    for w in flight.windows(2) {
        let (a, b) = (w[0], w[1]);
        let motion = (b.x - a.x).hypot(b.y - a.y) + reach * (b.phi - a.phi).abs();
        let n = ((motion / opts.step).ceil() as usize).max(1);
        for k in 1..=n {
            let f = k as f64 / n as f64;
            let p = PoseAt {
                t: a.t + f * (b.t - a.t),
                x: a.x + f * (b.x - a.x),
                y: a.y + f * (b.y - a.y),
                phi: a.phi + f * (b.phi - a.phi),
            };
            if !check(&p, &mut best) {
                return Ok(best);
            }
        }
    }
    best.stopped_at = *flight.last().unwrap_or(&first);
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::tests::rect;

    const BLOCK: [[f64; 2]; 4] = [[-0.03, -0.015], [0.03, -0.015], [0.03, 0.015], [-0.03, 0.015]];

    fn line(from: [f64; 3], to: [f64; 3], n: usize) -> Vec<PoseAt> {
        (0..=n)
            .map(|i| {
                let f = i as f64 / n as f64;
                PoseAt {
                    t: f,
                    x: from[0] + f * (to[0] - from[0]),
                    y: from[1] + f * (to[1] - from[1]),
                    phi: from[2] + f * (to[2] - from[2]),
                }
            })
            .collect()
    }

    fn wall(owner: u32) -> Obstacle {
        Obstacle {
            polygon: rect(0.49, 0.1, 0.51, 0.5),
            owner: Owner::Pallet(owner),
        }
    }

    #[test]
    fn a_level_pass_over_a_wall_keeps_its_height_as_clearance() {
        // The block flies level at y = 0.55 over a wall topped at 0.5: clearance 0.035 m.
        let f = line([0.0, 0.55, 0.0], [1.0, 0.55, 0.0], 2);
        let c = clearance(&BLOCK, &f, &[wall(1)], [1.0, 0.55], &ClearanceOptions::default()).unwrap();
        assert!((c.distance - 0.035).abs() < 1e-9, "{c:?}");
        assert_eq!(c.obstacle, Some(Owner::Pallet(1)));
        assert!(
            (c.at.x - 0.5).abs() < 0.031,
            "smallest over the wall, at x = {}",
            c.at.x
        );
    }

    #[test]
    fn the_samples_alone_would_jump_the_wall_but_the_dense_check_does_not() {
        // Two samples either side of the wall at y = 0.3: the wall lies between them.
        let f = line([0.0, 0.3, 0.0], [1.0, 0.3, 0.0], 1);
        let c = clearance(&BLOCK, &f, &[wall(1)], [1.0, 0.3], &ClearanceOptions::default()).unwrap();
        assert!(c.distance <= 0.0, "{c:?}");
    }

    #[test]
    fn a_spinning_part_sweeps_its_corners() {
        // Hovering 0.025 m above a floor: level, the block clears it by 1 cm; turning by a
        // quarter turn it reaches down 3 cm and hits it. With a coarse step the turn is still split.
        let floor = Obstacle {
            polygon: rect(-0.5, -0.5, 0.5, -0.025),
            owner: Owner::Pallet(3),
        };
        let still = line([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1);
        let c = clearance(
            &BLOCK,
            &still,
            std::slice::from_ref(&floor),
            [5.0, 5.0],
            &ClearanceOptions::default(),
        )
        .unwrap();
        assert!((c.distance - 0.01).abs() < 1e-9);
        let turn = line([0.0, 0.0, 0.0], [0.0, 0.0, std::f64::consts::PI], 1);
        let c = clearance(&BLOCK, &turn, &[floor], [5.0, 5.0], &ClearanceOptions::default()).unwrap();
        assert!(c.distance <= 0.0, "{c:?}");
        assert!(c.at.phi > 0.3 && c.at.phi < std::f64::consts::PI - 0.3);
    }

    #[test]
    fn the_check_stops_at_the_nest_mouth() {
        // The flight ends inside a pocket whose wall it touches; the mouth ends the check first.
        let pocket = Obstacle {
            polygon: rect(0.975, 0.0, 1.0, 0.2),
            owner: Owner::Placed(7),
        };
        let f = line([0.0, 0.2, 0.0], [0.96, 0.15, 0.0], 50);
        let opts = ClearanceOptions {
            step: 0.002,
            mouth: 0.05,
        };
        let c = clearance(&BLOCK, &f, std::slice::from_ref(&pocket), [0.96, 0.15], &opts).unwrap();
        assert!(c.distance > 0.0, "{c:?}");
        assert!((c.stopped_at.x - 0.96).hypot(c.stopped_at.y - 0.15) <= 0.05);
        let c = clearance(
            &BLOCK,
            &f,
            &[pocket],
            [0.96, 0.15],
            &ClearanceOptions { mouth: 0.0, ..opts },
        )
        .unwrap();
        assert!(c.distance <= 0.0);
        assert_eq!(c.obstacle, Some(Owner::Placed(7)));
    }

    #[test]
    fn bad_input_is_named() {
        let o = ClearanceOptions::default();
        assert_eq!(
            clearance(&BLOCK, &[], &[], [0.0, 0.0], &o),
            Err(ClearanceError::EmptyFlight)
        );
        let mut f = line([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 3);
        f[2].t = 0.1;
        assert_eq!(
            clearance(&BLOCK, &f, &[], [0.0, 0.0], &o),
            Err(ClearanceError::BadSample(2))
        );
        let bow = Obstacle {
            polygon: vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
            owner: Owner::Pallet(4),
        };
        let f = line([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 3);
        assert!(matches!(
            clearance(&BLOCK, &f, &[bow], [0.0, 0.0], &o),
            Err(ClearanceError::Obstacle {
                owner: Owner::Pallet(4),
                ..
            })
        ));
        let c = clearance(&BLOCK, &f, &[], [9.0, 9.0], &o).unwrap();
        assert!(c.distance.is_infinite() && c.obstacle.is_none());
    }
}

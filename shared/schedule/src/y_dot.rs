//! The goal's ẏ is free in sorting and assembly: of the candidate values, the one whose
//! predicted flight passes the obstacles best, or arrives most steeply (section VI-C, Fig. 10).

use crate::clearance::{clearance, Clearance, ClearanceError, ClearanceOptions, Obstacle, Owner, PoseAt};
use serde::{Deserialize, Serialize};
use throwcell_model::Goal;

/// The ẏ values tried, m/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YDotCandidates {
    List(Vec<f64>),
    /// `from`, `from + step`, … up to `to` (inclusive within 1e-9 of a step).
    Range {
        from: f64,
        to: f64,
        step: f64,
    },
}

impl YDotCandidates {
    pub fn values(&self) -> Result<Vec<f64>, YDotError> {
        let v = match self {
            YDotCandidates::List(v) => v.clone(),
            &YDotCandidates::Range { from, to, step } => {
                if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
                    return Err(YDotError::BadRange);
                }
                let n = ((to - from) / step + 1e-9).floor() as usize;
                (0..=n).map(|i| from + i as f64 * step).collect()
            }
        };
        if v.is_empty() {
            return Err(YDotError::NoCandidates);
        }
        if v.iter().any(|y| !y.is_finite()) {
            return Err(YDotError::BadRange);
        }
        Ok(v)
    }
}

/// What makes one ẏ better than another, among those keeping the margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preference {
    /// Sorting: the largest clearance.
    LargestClearance,
    /// Assembly: the steepest final approach, the largest |ẏ| relative to the speed at the
    /// goal time; the larger clearance on a tie.
    MostVertical,
}

/// What the flights must keep clear of, and how closely.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The part's outline about its centre of mass, in the frame whose angle the flight's φ is.
    pub outline: &'a [[f64; 2]],
    pub obstacles: &'a [Obstacle],
    pub options: ClearanceOptions,
    /// Least clearance accepted, m.
    pub margin: f64,
    pub preference: Preference,
}

/// The goal chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YDotChoice {
    /// The goal asked for with the chosen ẏ.
    pub goal: Goal,
    pub clearance: Clearance,
    /// |ẏ| / speed at the goal time, in [0, 1].
    pub verticality: f64,
}

/// Why no ẏ works.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum YDotError {
    #[error("no ẏ candidate is given")]
    NoCandidates,
    #[error("the ẏ candidates are not finite, or the range is empty or has no positive step")]
    BadRange,
    #[error("the goal cannot be reached at any of the {tried} ẏ values tried")]
    Unreachable { tried: usize },
    #[error("no flight keeps {margin} m clear: the best passes {best} m from {obstacle:?} at ẏ = {y_dot} m/s")]
    TooClose {
        best: f64,
        y_dot: f64,
        margin: f64,
        obstacle: Option<Owner>,
    },
    #[error("{0}")]
    Clearance(#[from] ClearanceError),
}

/// |ẏ| over the speed at the goal time; the horizontal speed is the flight's last step in x.
fn verticality(flight: &[PoseAt], y_dot: f64) -> f64 {
    let vx = match flight {
        [.., a, b] if b.t > a.t => (b.x - a.x) / (b.t - a.t),
        _ => 0.0,
    };
    let speed = vx.hypot(y_dot);
    if speed > 0.0 {
        y_dot.abs() / speed
    } else {
        0.0
    }
}

/// The goal (x, y, φ of `goal`) with the candidate ẏ that `scene.preference` likes best among
/// those whose flight, as `predict` gives it (`None`: the planner cannot reach that goal),
/// keeps at least `scene.margin` from every obstacle up to the nest's mouth.
pub fn choose_y_dot(
    goal: &Goal,
    candidates: &YDotCandidates,
    mut predict: impl FnMut(&Goal) -> Option<Vec<PoseAt>>,
    scene: &Scene,
) -> Result<YDotChoice, YDotError> {
    let values = candidates.values()?;
    let mut chosen: Option<YDotChoice> = None;
    let mut closest: Option<(f64, Clearance)> = None;
    for &y_dot in &values {
        let g = Goal { y_dot, ..*goal };
        let Some(flight) = predict(&g) else { continue };
        let c = clearance(scene.outline, &flight, scene.obstacles, [g.x, g.y], &scene.options)?;
        if closest.is_none_or(|(_, b)| c.distance > b.distance) {
            closest = Some((y_dot, c));
        }
        if c.distance < scene.margin {
            continue;
        }
        let here = YDotChoice {
            goal: g,
            clearance: c,
            verticality: verticality(&flight, y_dot),
        };
        let better = match (&chosen, scene.preference) {
            (None, _) => true,
            (Some(b), Preference::LargestClearance) => c.distance > b.clearance.distance,
            (Some(b), Preference::MostVertical) => {
                here.verticality > b.verticality + 1e-12
                    || (here.verticality >= b.verticality - 1e-12 && c.distance > b.clearance.distance)
            }
        };
        if better {
            chosen = Some(here);
        }
    }
    match (chosen, closest) {
        (Some(c), _) => Ok(c),
        (None, None) => Err(YDotError::Unreachable { tried: values.len() }),
        (None, Some((y_dot, c))) => Err(YDotError::TooClose {
            best: c.distance,
            y_dot,
            margin: scene.margin,
            obstacle: c.obstacle,
        }),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::layout::tests::rect;

    /// A ballistic flight arriving at the goal with velocity (vx, ẏ) and spin ω, traced back
    /// `duration` s under g = 9.81 m/s², `n` + 1 samples.
    pub fn ballistic(vx: f64, omega: f64, duration: f64, n: usize) -> impl Fn(&Goal) -> Option<Vec<PoseAt>> {
        move |g: &Goal| {
            Some(
                (0..=n)
                    .map(|i| {
                        let t = duration * i as f64 / n as f64;
                        let s = duration - t;
                        PoseAt {
                            t,
                            x: g.x - vx * s,
                            y: g.y - g.y_dot * s - 0.5 * 9.81 * s * s,
                            phi: g.phi - omega * s,
                        }
                    })
                    .collect(),
            )
        }
    }

    pub const BLOCK: [[f64; 2]; 4] = [[-0.03, -0.015], [0.03, -0.015], [0.03, 0.015], [-0.03, 0.015]];

    /// Fig. 10(c): an upper (1) and a lower (2) pallet at x ≈ 0.5 m, the target (3) at x = 1 m.
    fn fig_10c() -> Vec<Obstacle> {
        vec![
            Obstacle {
                polygon: rect(0.45, 0.55, 0.55, 0.9),
                owner: Owner::Pallet(1),
            },
            Obstacle {
                polygon: rect(0.45, -0.2, 0.55, 0.15),
                owner: Owner::Pallet(2),
            },
            Obstacle {
                polygon: rect(0.9, -0.2, 1.1, 0.15),
                owner: Owner::Pallet(3),
            },
        ]
    }

    const GOAL: Goal = Goal {
        x: 1.0,
        y: 0.2,
        phi: 0.0,
        y_dot: 0.0,
    };

    fn scene<'a>(obstacles: &'a [Obstacle], margin: f64, preference: Preference) -> Scene<'a> {
        Scene {
            outline: &BLOCK,
            obstacles,
            options: ClearanceOptions::default(),
            margin,
            preference,
        }
    }

    #[test]
    fn only_a_middle_band_of_y_dot_passes_between_the_pallets() {
        let obstacles = fig_10c();
        let predict = ballistic(2.0, 1.0, 0.5, 25);
        let candidates = YDotCandidates::Range {
            from: -4.0,
            to: 0.0,
            step: 0.25,
        };
        let margin = 0.01;
        let s = scene(&obstacles, margin, Preference::LargestClearance);
        // Each candidate alone: steep ones hit the upper pallet, flat ones the lower.
        let mut passing = Vec::new();
        for y_dot in candidates.values().unwrap() {
            let g = Goal { y_dot, ..GOAL };
            let c = clearance(&BLOCK, &predict(&g).unwrap(), &obstacles, [g.x, g.y], &s.options).unwrap();
            if y_dot <= -3.5 {
                assert_eq!(
                    (c.obstacle, c.distance <= 0.0),
                    (Some(Owner::Pallet(1)), true),
                    "ẏ {y_dot}: {c:?}"
                );
            }
            if y_dot >= -0.5 {
                assert_eq!(
                    (c.obstacle, c.distance <= 0.0),
                    (Some(Owner::Pallet(2)), true),
                    "ẏ {y_dot}: {c:?}"
                );
            }
            if c.distance >= margin {
                passing.push(y_dot);
            }
        }
        assert!(!passing.is_empty() && passing.len() < 10, "passing {passing:?}");
        let (lo, hi) = (passing[0], *passing.last().unwrap());
        assert!(lo > -3.5 && hi < -0.5, "the band {lo}..{hi} is in the middle");

        let wide = choose_y_dot(&GOAL, &candidates, &predict, &s).unwrap();
        assert!(wide.goal.y_dot > lo - 1e-12 && wide.goal.y_dot < hi + 1e-12);
        assert!(wide.clearance.distance >= margin);
        assert_eq!((wide.goal.x, wide.goal.y, wide.goal.phi), (GOAL.x, GOAL.y, GOAL.phi));

        let steep = choose_y_dot(
            &GOAL,
            &candidates,
            &predict,
            &scene(&obstacles, margin, Preference::MostVertical),
        )
        .unwrap();
        assert_eq!(steep.goal.y_dot, lo, "the steepest passing ẏ");
        assert!(steep.verticality >= wide.verticality);
        assert!((steep.verticality - lo.abs() / lo.hypot(2.0)).abs() < 1e-9);
    }

    #[test]
    fn the_errors_say_why_no_y_dot_works() {
        let obstacles = fig_10c();
        let candidates = YDotCandidates::List(vec![-2.0, -1.5]);
        let s = scene(&obstacles, 0.5, Preference::LargestClearance);
        let none = choose_y_dot(&GOAL, &candidates, |_: &Goal| None, &s);
        assert_eq!(none, Err(YDotError::Unreachable { tried: 2 }));
        let predict = ballistic(2.0, 0.0, 0.5, 25);
        let Err(YDotError::TooClose {
            best, y_dot, margin, ..
        }) = choose_y_dot(&GOAL, &candidates, &predict, &s)
        else {
            panic!("a 0.5 m margin cannot be kept");
        };
        assert_eq!(margin, 0.5);
        assert!(best > 0.0 && best < 0.5 && candidates.values().unwrap().contains(&y_dot));
        assert_eq!(YDotCandidates::List(vec![]).values(), Err(YDotError::NoCandidates));
        let bad = YDotCandidates::Range {
            from: 0.0,
            to: -1.0,
            step: 0.1,
        };
        assert_eq!(bad.values(), Err(YDotError::BadRange));
    }
}

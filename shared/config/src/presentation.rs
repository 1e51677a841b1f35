//! How a part lies on the arm: which edge of its outline rests on the plate, and whether it
//! lies mirrored (turned over). A part lying so is its kind's outline turned by the angle that
//! brings that edge down ([`turn`]): the angle from the arm's u axis to the kind's, which the
//! scheduler turns each nest's φ back by. A mirrored part is the kind's outline only if the
//! kind is mirror-symmetric; otherwise no nest could take it the right way up, and it is
//! refused.

use crate::ConfigError;
use serde::{Deserialize, Serialize};
use throwcell_model::angle::wrap;
use throwcell_model::polygon::{signed_area2, turned};
use throwcell_model::PartShape;

/// One way a part of a kind lies on the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresentationConfig {
    /// The edge of the outline that rests on the plate: edge k runs from vertex k to vertex
    /// k + 1 of the outline as given (a rectangle's: bottom, right, top, left).
    pub edge: usize,
    /// The part lies turned over (its outline mirrored, u → −u).
    #[serde(default)]
    pub mirrored: bool,
}

/// Points `v` (an outline's vertices or markers) of a part lying mirrored (u → −u) if
/// `mirrored`, then turned by `turn`, rad.
pub fn lying(v: &[[f64; 2]], mirrored: bool, turn: f64) -> Vec<[f64; 2]> {
    let m: Vec<[f64; 2]> = v.iter().map(|q| [if mirrored { -q[0] } else { q[0] }, q[1]]).collect();
    turned(&m, turn)
}

/// An outline's vertices `v` lying so ([`lying`]), or `None` when that is the outline as
/// given, vertex for vertex (a face its symmetry, or its mirror symmetry, makes the same): it
/// is then modelled and simulated exactly as given.
pub fn lying_outline(v: &[[f64; 2]], mirrored: bool, turn: f64) -> Option<Vec<[f64; 2]>> {
    let out = lying(v, mirrored, turn);
    let near = |q: &[f64; 2], g: &[f64; 2]| (q[0] - g[0]).abs() < 1e-9 && (q[1] - g[1]).abs() < 1e-9;
    let same = out.len() == v.len() && out.iter().all(|q| v.iter().any(|g| near(q, g)));
    (!same).then_some(out)
}

/// Does the outline about its centre of mass map onto itself mirrored (u → −u)?
fn mirror_symmetric(shape: &PartShape) -> bool {
    let Ok(v) = shape.outline_about_com() else {
        return false;
    };
    v.iter().all(|p| {
        v.iter()
            .any(|q| (q[0] + p[0]).abs() < 1e-9 && (q[1] - p[1]).abs() < 1e-9)
    })
}

/// The angle, rad, that turns the kind's outline `shape` so that presentation `p` lies on the
/// plate: edge `p.edge` (of the mirrored outline if `p.mirrored`) flat at the bottom, the part
/// above it. `field` names the presentation in the error: an edge the outline does not have,
/// one not on the outline's lowest side once turned (the part would not rest on it), or a
/// mirrored presentation of a kind that is not mirror-symmetric.
pub fn turn(shape: &PartShape, p: &PresentationConfig, field: &str) -> Result<f64, ConfigError> {
    let bad = |why: String| ConfigError::Invalid {
        field: field.to_string(),
        why,
    };
    let mut v = shape.vertices();
    if p.mirrored {
        if !mirror_symmetric(shape) {
            return Err(bad(
                "the kind is not mirror-symmetric: a part lying turned over cannot be thrown into a nest the right way up"
                    .into(),
            ));
        }
        v = v.iter().map(|q| [-q[0], q[1]]).collect();
    }
    let n = v.len();
    if p.edge >= n {
        return Err(bad(format!("edge {} of an outline with {n} edges", p.edge)));
    }
    let (a, b) = (v[p.edge], v[(p.edge + 1) % n]);
    let along = (b[1] - a[1]).atan2(b[0] - a[0]);
    // Counter-clockwise, the part lies left of its edges: turned by −along it is above it.
    let phi = match signed_area2(&v) > 0.0 {
        true => -along,
        false => std::f64::consts::PI - along,
    };
    let t = turned(&v, phi);
    let floor = turned(&[a], phi)[0][1];
    if t.iter().any(|q| q[1] < floor - 1e-9) {
        return Err(bad(format!(
            "edge {} is not on the outline's lowest side once turned onto it: the part would not rest on it",
            p.edge
        )));
    }
    Ok(wrap(phi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(edge: usize, mirrored: bool) -> PresentationConfig {
        PresentationConfig { edge, mirrored }
    }

    #[test]
    fn each_edge_of_the_hull_turns_the_part_onto_it() {
        let block = PartShape::Rectangle {
            width: 0.06,
            height: 0.03,
        };
        let deg = |e| turn(&block, &p(e, false), "x").unwrap().to_degrees();
        // Bottom, right, top, left: as given, onto its right end, turned round, onto its left.
        let got = [deg(0), deg(1), deg(2), deg(3)];
        for (g, want) in got.iter().zip([0.0, -90.0, 180.0, 90.0]) {
            let d = (g - want).rem_euclid(360.0);
            assert!(!(1e-9..=360.0 - 1e-9).contains(&d), "{got:?}");
        }
        // The block, the H and the T are mirror-symmetric: turned over they lie on an edge.
        assert!(turn(&block, &p(0, true), "x").is_ok());
        assert!(turn(&PartShape::t_part(), &p(0, true), "x").is_ok());
        // An L is not.
        let l = PartShape::Polygon {
            vertices: vec![
                [0.0, 0.0],
                [0.04, 0.0],
                [0.04, 0.01],
                [0.01, 0.01],
                [0.01, 0.03],
                [0.0, 0.03],
            ],
        };
        let e = turn(&l, &p(0, true), "kinds[0].presentations[1]")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("kinds[0].presentations[1]") && e.contains("not mirror-symmetric"),
            "{e}"
        );
        // The T's stem side (edge 3, from the bar up the stem) is in its notch, not on its hull.
        let e = turn(&PartShape::t_part(), &p(3, false), "f").unwrap_err().to_string();
        assert!(e.contains("would not rest on it"), "{e}");
        assert!(turn(&block, &p(4, false), "f")
            .unwrap_err()
            .to_string()
            .contains("4 edges"));
    }
}

//! `[assemble]`: the assembly by throwing of the paper's Fig. 11. A part is fixed on a stand
//! (the base: the T upside down), and each step's part is thrown onto the stack so far: the H
//! slotted over the base's stem, then a T, stem down, into the H's upper slot.
//!
//! Each step's goal is where its part comes to rest lowered straight down onto the stack above
//! the base's centre of mass, turned as the step says: its pose then is the pose the throw
//! aims at. As a layout, the base is a pallet and each step a nest on it, free once the nest
//! before it holds its part.

use crate::ConfigError;
use serde::{Deserialize, Serialize};
use throwcell_model::polygon::turned;
use throwcell_schedule::{rest_height, Layout, Nest, Pallet, PartKind};

/// `[assemble]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AssembleConfig {
    /// The part fixed on the stand.
    pub base: BaseConfig,
    /// The parts thrown onto it, in order.
    pub steps: Vec<StepConfig>,
    /// A part at rest with its centre of mass within this of its goal is in its place, m: the
    /// clearance the parts are designed with (the T's stem has 2 mm on each side in the H's
    /// slot, 1 mm at its end).
    pub capture: f64,
    /// How far an assembled part's φ may be from its goal's, modulo its symmetry, rad.
    pub tolerance_phi: f64,
}

/// `[assemble.base]`: the fixed part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseConfig {
    /// Its kind (`[part]` or `[[kinds]]` name).
    pub kind: String,
    /// x of its centre of mass and y of its lowest point (the stand's top), m.
    pub at: [f64; 2],
    /// Its φ, rad (0: as its outline is given; the T stands on its bar, stem up).
    #[serde(default)]
    pub turn: f64,
}

/// `[[assemble.steps]]`: a part thrown onto the stack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepConfig {
    pub kind: String,
    /// Its φ at rest on the stack, rad (π: turned over).
    #[serde(default)]
    pub turn: f64,
}

impl Default for AssembleConfig {
    /// Fig. 11: the T upside down on a stand at x −0.45 m, its bar's underside at y 0.15 m; the
    /// H onto its stem, then a T turned over, stem down, into the H.
    fn default() -> Self {
        AssembleConfig {
            base: BaseConfig {
                kind: "t".into(),
                at: [-0.45, 0.15],
                turn: 0.0,
            },
            steps: vec![
                StepConfig {
                    kind: "h".into(),
                    turn: 0.0,
                },
                StepConfig {
                    kind: "t".into(),
                    turn: std::f64::consts::PI,
                },
            ],
            capture: 0.003,
            tolerance_phi: 5f64.to_radians(),
        }
    }
}

impl AssembleConfig {
    /// The assembly as a layout of the cell's `kinds`: pallet 1 is the base, with nest k the
    /// place of step k (from 1), after nest k − 1. Names the field that is wrong: an unknown
    /// kind, a non-finite number, a step with nothing below it.
    pub fn layout(&self, kinds: Vec<PartKind>) -> Result<Layout, ConfigError> {
        let bad = |field: String, why: String| ConfigError::Invalid { field, why };
        for (name, v, lo, hi) in [
            ("capture", self.capture, 1e-4, 0.05),
            ("tolerance_phi", self.tolerance_phi, 0.0, 1.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(bad(format!("assemble.{name}"), format!("{v} is outside [{lo}, {hi}]")));
            }
        }
        let b = &self.base;
        if !(b.at.iter().all(|v| v.is_finite()) && b.turn.is_finite()) {
            return Err(bad("assemble.base".into(), "at and turn must be finite numbers".into()));
        }
        if self.steps.is_empty() {
            return Err(bad(
                "assemble.steps".into(),
                "an assembly needs at least one step".into(),
            ));
        }
        let outline = |kind: &str, field: String, turn: f64| {
            let k = kinds.iter().find(|k| k.name == kind).ok_or_else(|| {
                bad(
                    field.clone(),
                    format!("{kind:?} is no kind of part ([part] or [[kinds]] name)"),
                )
            })?;
            let o = k.outline().map_err(|e| bad(field, e.to_string()))?;
            Ok(turned(&o, turn))
        };
        let base = outline(&b.kind, "assemble.base.kind".into(), b.turn)?;
        let lowest = base.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let base: Vec<[f64; 2]> = base.iter().map(|p| [b.at[0] + p[0], b.at[1] - lowest + p[1]]).collect();
        let mut stack = vec![base.clone()];
        let mut nests = Vec::new();
        for (i, s) in self.steps.iter().enumerate() {
            let field = format!("assemble.steps[{i}]");
            if !s.turn.is_finite() {
                return Err(bad(format!("{field}.turn"), "must be a finite number".into()));
            }
            let part = outline(&s.kind, format!("{field}.kind"), s.turn)?;
            let y = rest_height(&part, b.at[0], &stack)
                .ok_or_else(|| bad(field.clone(), "nothing of the stack lies below it".into()))?;
            stack.push(part.iter().map(|p| [b.at[0] + p[0], y + p[1]]).collect());
            let id = i as u32 + 1;
            nests.push(Nest {
                id,
                pallet: 1,
                pose: [b.at[0], y, s.turn],
                kind: s.kind.clone(),
                tolerance_phi: self.tolerance_phi,
                floor_tilt: b.turn,
                after: id.checked_sub(1).filter(|&a| a > 0),
            });
        }
        Ok(Layout {
            kinds,
            pallets: vec![Pallet {
                id: 1,
                outline: base,
                nests,
            }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::PartShape;

    fn kind(name: &str, shape: PartShape, symmetry: u32) -> PartKind {
        PartKind {
            name: name.into(),
            shape,
            mass: 0.03,
            symmetry,
        }
    }

    #[test]
    fn the_h_rests_on_the_bases_bar_and_the_t_on_the_hs_posts() {
        let kinds = vec![kind("h", PartShape::h_part(), 2), kind("t", PartShape::t_part(), 1)];
        let layout = AssembleConfig::default().layout(kinds.clone()).unwrap();
        layout.validate().unwrap();
        let nests: Vec<&Nest> = layout.nests().collect();
        // The H's centre of mass 15 mm above the bar's top (10 mm above the stand).
        assert!((nests[0].pose[1] - 0.175).abs() < 1e-9, "{:?}", nests[0].pose);
        // The T turned over: its bar's top face (1.87 mm below its centre of mass) on the
        // H's posts, 15 mm above the H's.
        let t_com = PartShape::t_part().mass_properties(1.0).unwrap().d;
        let expected = 0.175 + 0.015 + (0.010 - t_com);
        assert!(
            (nests[1].pose[1] - expected).abs() < 1e-9,
            "{:?} {expected}",
            nests[1].pose
        );
        assert_eq!((nests[0].after, nests[1].after), (None, Some(1)));
        // An unknown kind is named.
        let mut c = AssembleConfig::default();
        c.steps[1].kind = "q".into();
        let e = c.layout(kinds).unwrap_err().to_string();
        assert!(e.contains("assemble.steps[1].kind") && e.contains("\"q\""), "{e}");
    }
}

//! The flight model linearised at a branch's release state, for the NLP's goal equality (23).
//!
//! For a fixed goal the four equations g(u) = z_d pin u to the inverse's solution u*, so the
//! NLP only needs g near u*: z ≈ g(u*) + ∂g/∂u (u − u*). That is exact at the optimum and
//! costs one evaluation of the model per branch instead of one per SQP iteration — which
//! matters for the release model, whose contact phase is integrated.

use nalgebra::{Matrix4, Vector4};
use throwcell_model::{FlightModel, FlightParams, Prediction};

/// g linearised at one release state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearised {
    name: &'static str,
    at: Vector4<f64>,
    z: Vector4<f64>,
    dz_du: Matrix4<f64>,
}

impl Linearised {
    /// `model` linearised at `u`.
    pub fn new(model: &dyn FlightModel, u: &FlightParams) -> Self {
        let p = model.predict(u);
        Linearised {
            name: model.name(),
            at: u.to_vector(),
            z: p.z,
            dz_du: p.dz_du,
        }
    }
}

impl FlightModel for Linearised {
    fn name(&self) -> &'static str {
        self.name
    }

    fn predict(&self, u: &FlightParams) -> Prediction {
        Prediction {
            z: self.z + self.dz_du * (u.to_vector() - self.at),
            dz_du: self.dz_du,
        }
    }
}

//! What can go wrong when building or driving the plant.

/// An unusable parameter or request. Every variant names what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The `[sim]` table is not a [`crate::PlantParams`]: a field of the wrong type or an
    /// unknown field; `why` names it.
    #[error("{why}")]
    Unreadable { why: String },
    /// A field of [`crate::PlantParams`] is NaN, infinite or outside its range; `field` is its
    /// path as written in a configuration file, e.g. `arm.motor_inertia` or `nests[1].inner_width`.
    #[error("{field} = {value} is invalid: {why}")]
    InvalidParam { field: String, value: f64, why: String },
    /// The part cannot sit at this radius: it or its inner stopper would leave the plate.
    #[error("part radius {radius} m is outside [{min:.4}, {max:.4}] m: the part and its inner stopper must stay on the plate")]
    RadiusOutOfRange { radius: f64, min: f64, max: f64 },
    /// The start angle of the arm is NaN, infinite or beyond ±π/2.
    #[error("arm start angle {theta0} rad is invalid: it must be finite and within ±π/2")]
    InvalidAngle { theta0: f64 },
}

impl PlantError {
    /// Shorthand for [`PlantError::InvalidParam`].
    pub(crate) fn param(field: impl Into<String>, value: f64, why: impl Into<String>) -> Self {
        PlantError::InvalidParam {
            field: field.into(),
            value,
            why: why.into(),
        }
    }
}

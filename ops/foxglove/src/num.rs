//! Numbers as JSON can carry them: a float that is not finite (a failed fit's NaN) is `null`,
//! and the JSON schema says so, so that every message validates against its channel's schema.

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::{Serialize, Serializer};
use std::borrow::Cow;

/// A float in SI units; `null` in JSON when it is NaN or infinite.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Num(pub f64);

impl Num {
    /// The value, `None` when it is not finite.
    pub fn finite(self) -> Option<f64> {
        self.0.is_finite().then_some(self.0)
    }
}

impl From<f64> for Num {
    fn from(v: f64) -> Self {
        Num(v)
    }
}

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.finite() {
            Some(v) => s.serialize_f64(v),
            None => s.serialize_none(),
        }
    }
}

impl JsonSchema for Num {
    fn schema_name() -> Cow<'static, str> {
        "Num".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({ "type": ["number", "null"] })
    }
}

/// Each value of `values` as a [`Num`].
pub fn nums<const N: usize>(values: [f64; N]) -> [Num; N] {
    values.map(Num)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_numbers_are_null() {
        let text = serde_json::to_string(&[Num(1.5), Num(f64::NAN), Num(f64::INFINITY)]).unwrap();
        assert_eq!(text, "[1.5,null,null]");
        let schema = serde_json::to_value(schemars::schema_for!(Num)).unwrap();
        assert_eq!(schema["type"], serde_json::json!(["number", "null"]));
    }
}

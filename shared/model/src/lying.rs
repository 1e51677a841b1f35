//! [`Lying`]: a kind of part and the way it lies on the conveyor, as the bus's samples carry
//! them (`kind`, `presentation`).

/// A kind of part (an index into the cell's kinds) lying as one of its presentations (an
/// index into the kind's presentations; 0 for a kind with none configured).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
pub struct Lying {
    pub kind: u32,
    pub presentation: u32,
}

impl Lying {
    pub const fn new(kind: u32, presentation: u32) -> Lying {
        Lying { kind, presentation }
    }
}

impl std::fmt::Display for Lying {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}/{}", self.kind, self.presentation)
    }
}

//! What the bytes of a sample hold: each field's name, offset, size and type, from the one
//! declaration of every sample type (`wire_struct!`), for readers outside Rust (the Python
//! module `ops/python/throwcell_bus.py` is generated from it).

/// The type of a field on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldType {
    U8,
    U32,
    I32,
    U64,
    F64,
    /// `len` values of one type, back to back.
    Array(&'static FieldType, usize),
    /// A nested `#[repr(C)]` structure (the [`Header`](crate::topics::Header)).
    Struct(&'static StructLayout),
}

/// The fields of one `#[repr(C)]` type, in the order of their offsets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StructLayout {
    /// The Rust type's name, e.g. `ArmState`.
    pub name: &'static str,
    /// Bytes of one value: the sum of its fields' (there is no implicit padding).
    pub size: usize,
    pub fields: &'static [Field],
}

/// One field of a [`StructLayout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    /// Bytes from the start of the structure (`core::mem::offset_of!`).
    pub offset: usize,
    pub size: usize,
    pub ty: FieldType,
    /// Its doc comment, the lines joined.
    pub doc: &'static str,
    /// The wire enum whose code the field carries, if it carries one.
    pub code: Option<&'static Codes>,
}

/// A wire enum: its name and its variants' names, indexed by their codes 0, 1, ….
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Codes {
    pub name: &'static str,
    pub names: &'static [&'static str],
}

/// A type a sample's field may have.
pub trait Wire {
    const TYPE: FieldType;
}

/// A `#[repr(C)]` type declared with `wire_struct!`: its fields.
pub trait WireStruct: Wire {
    const LAYOUT: StructLayout;
}

macro_rules! scalar {
    ($($ty:ty => $variant:ident),+) => {$(
        impl Wire for $ty {
            const TYPE: FieldType = FieldType::$variant;
        }
    )+};
}
scalar!(u8 => U8, u32 => U32, i32 => I32, u64 => U64, f64 => F64);

impl<T: Wire, const N: usize> Wire for [T; N] {
    const TYPE: FieldType = FieldType::Array(&T::TYPE, N);
}

/// Declares a `#[repr(C)]` sample type (attributes and doc comments as written) and its
/// [`WireStruct`] layout from the same field list, and checks at compile time that its fields
/// fill it (no implicit padding). A field that carries a wire enum's code is marked
/// `#[code(Enum)]` (after its doc comment); the mark only feeds the layout.
macro_rules! wire_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])*
                $(#[code($code:ident)])?
                pub $field:ident: $ty:ty,
            )+
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        pub struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )+
        }

        impl $crate::layout::WireStruct for $name {
            const LAYOUT: $crate::layout::StructLayout = $crate::layout::StructLayout {
                name: stringify!($name),
                size: size_of::<$name>(),
                fields: &[$(
                    $crate::layout::Field {
                        name: stringify!($field),
                        offset: core::mem::offset_of!($name, $field),
                        size: size_of::<$ty>(),
                        ty: <$ty as $crate::layout::Wire>::TYPE,
                        doc: concat!($($doc),*),
                        code: $crate::layout::wire_struct!(@code $($code)?),
                    },
                )+],
            };
        }

        impl $crate::layout::Wire for $name {
            const TYPE: $crate::layout::FieldType =
                $crate::layout::FieldType::Struct(&<$name as $crate::layout::WireStruct>::LAYOUT);
        }

        const _: () = assert!(
            0 $(+ size_of::<$ty>())+ == size_of::<$name>(),
            concat!(stringify!($name), ": the fields must fill the type (padding is a `_pad` field)")
        );
    };
    (@code) => { None };
    (@code $code:ident) => { Some(&$code::CODES) };
}
pub(crate) use wire_struct;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::{visit_topic, TopicVisitor, TOPIC_NAMES};
    use crate::topics::{ArmCommand, ArmMode, CellStatus, Header, PlanTrajectory};
    use crate::RawSample;

    struct Check;
    impl TopicVisitor for Check {
        type Output = ();
        fn visit<T: RawSample + serde::Serialize>(self) {
            let layout = T::LAYOUT;
            assert_eq!(layout.size, size_of::<T>(), "{}", layout.name);
            let mut next = 0;
            for f in layout.fields {
                assert_eq!(f.offset, next, "{}.{}: fields follow each other", layout.name, f.name);
                next += f.size;
            }
            assert_eq!(next, layout.size, "{}", layout.name);
            assert_eq!(layout.fields[0].name, "header");
            assert_eq!(layout.fields[0].ty, FieldType::Struct(&Header::LAYOUT));
        }
    }

    #[test]
    fn every_topic_is_its_fields_back_to_back_after_the_header() {
        for name in TOPIC_NAMES {
            visit_topic(name, Check).unwrap();
        }
        assert_eq!(Header::LAYOUT.size, 24);
        assert_eq!(Header::LAYOUT.fields.len(), 3);
    }

    #[test]
    fn arrays_enums_and_text_are_described() {
        let field = |l: &StructLayout, name: &str| *l.fields.iter().find(|f| f.name == name).unwrap();
        let reach = field(&PlanTrajectory::LAYOUT, "reach");
        assert_eq!(reach.ty, FieldType::Array(&FieldType::Array(&FieldType::F64, 2), 8));
        assert_eq!((reach.offset, reach.size), (384, 128));
        let mode = field(&ArmCommand::LAYOUT, "mode");
        assert_eq!(mode.code, Some(&ArmMode::CODES));
        assert_eq!(ArmMode::CODES.names[4], "SafeStop");
        assert_eq!(field(&ArmCommand::LAYOUT, "tau").code, None);
        assert_eq!(
            field(&CellStatus::LAYOUT, "process").ty,
            FieldType::Array(&FieldType::U8, 16)
        );
    }
}

//! Wire codes: the enums a sample carries as an integer field.

/// Declares an enum whose variants are its wire codes 0, 1, …, N in order (checked at compile
/// time), with `from_code`, `code`, `ALL`, `MAX` and `RANGE` (`"0..=N"`, as a sample check
/// names the codes allowed), so that no range is kept in step by hand.
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident: $repr:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $code:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr($repr)]
        $vis enum $name {
            $( $(#[$vmeta])* $variant = $code, )+
        }

        impl $name {
            /// Every variant, in the order of its code.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];
            /// The highest code.
            pub const MAX: $repr = $crate::topics::wire::last!($($code),+);
            /// The codes allowed, as a sample check names them.
            pub const RANGE: &'static str = $crate::topics::wire::range!($($code),+);
            /// The enum's name and its variants' names by code, for readers outside Rust.
            pub const CODES: $crate::layout::Codes = $crate::layout::Codes {
                name: stringify!($name),
                names: &[$(stringify!($variant)),+],
            };

            /// The variant for its wire code, `None` for an unknown code.
            pub const fn from_code(code: $repr) -> Option<Self> {
                match code {
                    $( $code => Some($name::$variant), )+
                    _ => None,
                }
            }

            /// The wire code.
            pub const fn code(self) -> $repr {
                self as $repr
            }
        }

        const _: () = {
            let mut i = 0;
            while i < $name::ALL.len() {
                assert!(
                    $name::ALL[i] as usize == i,
                    concat!(stringify!($name), ": the codes must run 0, 1, … in the order of the variants")
                );
                i += 1;
            }
        };
    };
}
pub(crate) use wire_enum;

/// The last of a list of literals.
macro_rules! last {
    ($x:literal) => { $x };
    ($x:literal, $($rest:literal),+) => { $crate::topics::wire::last!($($rest),+) };
}
pub(crate) use last;

/// `"0..=N"` for the last literal N of a list.
macro_rules! range {
    ($x:literal) => { concat!("0..=", $x) };
    ($x:literal, $($rest:literal),+) => { $crate::topics::wire::range!($($rest),+) };
}
pub(crate) use range;

#[cfg(test)]
mod tests {
    use crate::topics::{ArmMode, PlanIntent, PlanRefusal, PlanStatus, ProcessState, Route, ThrowStatus};

    macro_rules! round_trip {
        ($($ty:ident),+) => {$(
            for (i, v) in $ty::ALL.iter().enumerate() {
                assert_eq!($ty::from_code(v.code()), Some(*v));
                assert_eq!(v.code() as usize, i);
            }
            assert_eq!($ty::from_code($ty::MAX + 1), None);
            assert_eq!($ty::RANGE, format!("0..={}", $ty::MAX));
        )+};
    }

    #[test]
    fn every_code_round_trips_and_the_ranges_name_the_last() {
        round_trip!(
            ArmMode,
            PlanIntent,
            PlanRefusal,
            PlanStatus,
            ProcessState,
            Route,
            ThrowStatus
        );
        assert_eq!(PlanRefusal::RANGE, "0..=11");
        assert_eq!(PlanStatus::from_code(-1), None);
    }
}

//! The rules for a cell's name.

/// Longest cell name, bytes: keeps iceoryx2's socket paths within the system's limit.
pub const MAX_CELL_NAME_LEN: usize = 24;

/// Why a cell name is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CellNameError {
    /// Empty, or longer than [`MAX_CELL_NAME_LEN`] bytes.
    #[error("needs 1 to 24 characters")]
    Length,
    /// A character other than A–Z, a–z, 0–9 and `-`. (`_` ends the name in the bus's file
    /// prefix `tc_<cell>_`, so that no cell's prefix starts another's.)
    #[error("allowed are A-Z, a-z, 0-9 and '-'")]
    Character,
}

impl CellNameError {
    /// The reason as a static text (the error's message).
    pub const fn reason(self) -> &'static str {
        match self {
            CellNameError::Length => "needs 1 to 24 characters",
            CellNameError::Character => "allowed are A-Z, a-z, 0-9 and '-'",
        }
    }
}

/// Checks a cell name: 1 to [`MAX_CELL_NAME_LEN`] bytes of `A–Z a–z 0–9 -`.
pub fn check_cell_name(name: &str) -> Result<(), CellNameError> {
    if name.is_empty() || name.len() > MAX_CELL_NAME_LEN {
        return Err(CellNameError::Length);
    }
    if !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-') {
        return Err(CellNameError::Character);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_names() {
        for good in ["throwcell", "cell-A1", "x", &"x".repeat(24)] {
            assert_eq!(check_cell_name(good), Ok(()), "{good:?}");
        }
        assert_eq!(check_cell_name(""), Err(CellNameError::Length));
        assert_eq!(check_cell_name(&"x".repeat(25)), Err(CellNameError::Length));
        for bad in ["a_b", "a/b", "a b", "ä"] {
            assert_eq!(check_cell_name(bad), Err(CellNameError::Character), "{bad:?}");
        }
        assert_eq!(CellNameError::Character.reason(), CellNameError::Character.to_string());
        assert_eq!(CellNameError::Length.reason(), CellNameError::Length.to_string());
    }
}

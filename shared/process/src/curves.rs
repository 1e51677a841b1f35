//! `curves.json`: the landing curves the launcher traced at a sort's nests
//! ([`TracedCurves`]), which the planner and the scheduler start from instead of tracing them
//! again. Its numbers are written so that they read back to the bit.

use std::path::Path;
use throwcell_model::TracedCurves;

/// Writes `curves` to `path`.
pub fn write(path: &Path, curves: &TracedCurves) -> Result<(), String> {
    let text = serde_json::to_string(curves).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The curves at `path`, or none if it is not given or cannot be used: the process then
/// traces its own, with a warning that names the file and what is wrong with it.
pub fn read_or_trace(path: Option<&Path>) -> TracedCurves {
    read(path).unwrap_or_else(|why| {
        tracing::warn!(%why, "the landing curves traced before cannot be used: they are traced again");
        TracedCurves::default()
    })
}

/// The curves at `path`: none if it is not given; a file that cannot be read or is not
/// curves is an error that names it.
pub fn read(path: Option<&Path>) -> Result<TracedCurves, String> {
    let Some(path) = path else {
        return Ok(TracedCurves::default());
    };
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not landing curves: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::{LandingPoint, Lying, TracedCurve};

    #[test]
    fn curves_read_back_as_written_and_a_bad_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("curves.json");
        let curves = TracedCurves {
            curves: vec![TracedCurve {
                lyings: vec![Lying::new(2, 1)],
                braking: 250.0,
                at: LandingPoint {
                    x: -0.1 - 0.2,
                    y: 0.4,
                    y_dot: -1.5,
                },
                branches: vec![],
            }],
        };
        write(&path, &curves).unwrap();
        assert_eq!(read(Some(&path)).unwrap(), curves);
        assert_eq!(read(None).unwrap(), TracedCurves::default());
        std::fs::write(&path, "{}").unwrap();
        assert!(read(Some(&path))
            .unwrap_err()
            .starts_with(&format!("{}: not landing curves", path.display())));
        assert!(read(Some(&dir.path().join("none.json")))
            .unwrap_err()
            .starts_with("cannot read"));
        // A process given a file it cannot use traces its own curves.
        std::fs::write(&path, "{}").unwrap();
        assert_eq!(read_or_trace(Some(&path)), TracedCurves::default());
    }
}

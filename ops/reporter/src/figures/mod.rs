//! The report's figures, drawn with plotters on any backend and written as SVG and PNG: those
//! of one throw ([`one_throw`]), those of a run's throws together ([`throws`]) and a sort run's
//! layout with its flights ([`sort_layout`]).

mod one_throw;
mod sort_layout;
mod throws;

pub use one_throw::{ArmFigure, SceneFigure};
pub use sort_layout::{fate_colour, SortFigure};
pub use throws::{ErrorsFigure, SuccessiveFigure};

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub(crate) type Res = Result<(), String>;

pub(crate) fn e<E: std::fmt::Display>(err: E) -> String {
    err.to_string()
}

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Pixels (SVG user units) wide and high.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res;
}

/// A figure that could not be drawn or written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot draw {path}: {why}")]
pub struct FigureError {
    pub path: PathBuf,
    pub why: String,
}

/// Writes `fig` as `dir/name.svg` and, when `png`, `dir/name.png`; returns the files written.
pub fn render<F: Figure>(fig: &F, dir: &Path, name: &str, png: bool) -> Result<Vec<PathBuf>, FigureError> {
    let svg = dir.join(format!("{name}.svg"));
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |why: String| FigureError { path, why }
    };
    {
        let root = SVGBackend::new(&svg, fig.size()).into_drawing_area();
        let draw = || -> Res {
            root.fill(&WHITE).map_err(e)?;
            fig.draw(&root)?;
            root.present().map_err(e)
        };
        draw().map_err(failed(&svg))?;
    }
    let mut written = vec![svg];
    if png {
        let path = dir.join(format!("{name}.png"));
        {
            let root = BitMapBackend::new(&path, fig.size()).into_drawing_area();
            let draw = || -> Res {
                root.fill(&WHITE).map_err(e)?;
                fig.draw(&root)?;
                root.present().map_err(e)
            };
            draw().map_err(failed(&path))?;
        }
        written.push(path);
    }
    Ok(written)
}

/// Registers the first of the usual system fonts, which plotters lays out every figure's text
/// with (SVG and PNG alike); false when none is found.
pub fn register_png_font() -> bool {
    const CANDIDATES: [&str; 3] = [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    ];
    CANDIDATES.iter().any(|p| match std::fs::read(p) {
        Ok(bytes) => {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
        }
        Err(_) => false,
    })
}

pub(crate) fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-6);
    (lo - pad, hi + pad)
}

pub(crate) fn points(t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    t.iter()
        .zip(v)
        .filter(|(_, y)| y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect()
}

//! The report's figures, drawn with plotters on any backend and written as SVG and PNG.

use crate::scene::{bounds, Polygon as Outline, Scene};
use crate::series::{margins, ArmSeries, Limits};
use crate::throw_views::ThrowView;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use throwcell_rundir::summary::ZError;

type Res = Result<(), String>;

fn e<E: std::fmt::Display>(err: E) -> String {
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

/// Registers the first of the usual system fonts for PNG text; false when none is found (PNGs
/// are then left out: SVG text needs no font file).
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

fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-6);
    (lo - pad, hi + pad)
}

fn points(t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    t.iter()
        .zip(v)
        .filter(|(_, y)| y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect()
}

/// Figs. 4 and 5: θ, θ̇, τ, N, M_A, M_B of one throw, measured against planned, with the limits
/// (dashed) and the release (grey).
pub struct ArmFigure<'a> {
    pub view: &'a ThrowView,
    pub limits: Limits,
}

impl Figure for ArmFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res {
        let (v, l) = (self.view, &self.limits);
        let root = root
            .titled(
                &format!("part {}: planned (blue) and measured (red)", v.part),
                ("sans-serif", 22),
            )
            .map_err(e)?;
        let (pm, mm) = (margins(&v.planned, l), margins(&v.measured, l));
        type Pick = fn(&ArmSeries) -> &Vec<f64>;
        let panels: [(&str, String, Pick, Vec<f64>); 6] = [
            (
                "θ [rad]",
                format!("margin Δθ {:.3} / {:.3}", pm.theta, mm.theta),
                |s| &s.theta,
                vec![l.theta_min, l.theta_max],
            ),
            (
                "dθ/dt [rad/s]",
                format!("margin Δ(dθ/dt) {:.2} / {:.2}", pm.theta_dot, mm.theta_dot),
                |s| &s.theta_dot,
                vec![-l.theta_dot_max, l.theta_dot_max],
            ),
            (
                "τ [N·m]",
                format!("margin Δτ {:.2} / {:.2}", pm.tau, mm.tau),
                |s| &s.tau,
                vec![-l.tau_max, l.tau_max],
            ),
            (
                "N [N] ≥ 0",
                format!("min N {:.3} / {:.3}", pm.n, mm.n),
                |s| &s.n,
                vec![0.0],
            ),
            (
                "M_A [N·m] ≤ 0",
                format!("max M_A {:.4} / {:.4}", pm.m_a, mm.m_a),
                |s| &s.m_a,
                vec![0.0],
            ),
            (
                "M_B [N·m] ≥ 0",
                format!("min M_B {:.4} / {:.4}", pm.m_b, mm.m_b),
                |s| &s.m_b,
                vec![0.0],
            ),
        ];
        let (t0, t1) = finite_range(v.planned.t.iter().chain(&v.measured.t).copied());
        for (area, (name, note, pick, lims)) in root.split_evenly((3, 2)).iter().zip(panels) {
            let (p, m) = (pick(&v.planned), pick(&v.measured));
            let (lo, hi) = finite_range(p.iter().chain(m).chain(&lims).copied());
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{name} — {note} (planned / measured)"), ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(56)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .max_light_lines(2)
                .draw()
                .map_err(e)?;
            for lim in lims {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(t0, lim), (t1, lim)],
                        6,
                        4,
                        BLACK.stroke_width(1),
                    ))
                    .map_err(e)?;
            }
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(v.release, lo), (v.release, hi)],
                    3,
                    3,
                    RGBColor(150, 150, 150).stroke_width(1),
                ))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(points(&v.planned.t, p), BLUE.stroke_width(2)))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(points(&v.measured.t, m), RED.stroke_width(1)))
                .map_err(e)?;
        }
        Ok(())
    }
}

fn closed(p: &Outline) -> Vec<(f64, f64)> {
    p.iter().chain(p.first()).map(|q| (q[0], q[1])).collect()
}

/// Figs. 3 and 10: the throw to scale.
pub struct SceneFigure<'a> {
    pub scene: &'a Scene,
    pub title: String,
}

impl Figure for SceneFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res {
        let s = self.scene;
        let (w, h) = self.size();
        // The plot area's share of the figure, for equal scales on both axes.
        let aspect = (w as f64 - 80.0) / (h as f64 - 90.0);
        let (x0, x1, y0, y1) = bounds(s, 0.03, aspect);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .max_light_lines(1)
            .draw()
            .map_err(e)?;
        let grey = RGBColor(170, 170, 170);
        for n in &s.nests {
            chart
                .draw_series(std::iter::once(plotters::element::Polygon::new(
                    closed(n),
                    RGBColor(205, 190, 160).filled(),
                )))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(PathElement::new(closed(n), BLACK.stroke_width(1))))
                .map_err(e)?;
        }
        for a in &s.arm {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(a[0][0], a[0][1]), (a[1][0], a[1][1])],
                    grey.stroke_width(2),
                )))
                .map_err(e)?;
        }
        chart
            .draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))
            .map_err(e)?;
        for p in &s.part_on_arm {
            chart
                .draw_series(std::iter::once(PathElement::new(closed(p), BLUE.stroke_width(1))))
                .map_err(e)?;
        }
        if !s.path.is_empty() {
            chart
                .draw_series(LineSeries::new(
                    s.path.iter().map(|p| (p[0], p[1])),
                    RED.mix(0.5).stroke_width(1),
                ))
                .map_err(e)?;
        }
        for p in &s.flight {
            chart
                .draw_series(std::iter::once(PathElement::new(closed(p), RED.stroke_width(1))))
                .map_err(e)?;
        }
        if !s.goal.is_empty() {
            chart
                .draw_series(DashedLineSeries::new(closed(&s.goal), 4, 3, GREEN.stroke_width(2)))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Fig. 7: the error norms of each throw, measured (camera, red) and true (simulator, blue).
pub struct ErrorsFigure {
    /// (part, measured error, true error) per throw.
    pub rows: Vec<(u64, Option<ZError>, Option<ZError>)>,
}

impl Figure for ErrorsFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 420)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res {
        type Pick = fn(&ZError) -> f64;
        let panels: [(&str, Pick); 3] = [
            ("position error [mm]", |z| z.pos_mm),
            ("orientation error [°]", |z| z.phi_deg),
            ("ẏ error [m/s]", |z| z.vy_mps),
        ];
        let n = self.rows.len().max(1) as f64;
        for (area, (name, pick)) in root.split_evenly((1, 3)).iter().zip(panels) {
            let series = |k: usize| -> Vec<(f64, f64)> {
                self.rows
                    .iter()
                    .enumerate()
                    .filter_map(|(i, r)| if k == 0 { r.1 } else { r.2 }.map(|z| ((i + 1) as f64, pick(&z))))
                    .collect()
            };
            let (meas, truth) = (series(0), series(1));
            let (_, hi) = finite_range(meas.iter().chain(&truth).map(|p| p.1));
            let mut chart = ChartBuilder::on(area)
                .caption(name, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(0.5..n + 0.5, 0.0..hi.max(1e-6))
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("throw")
                .max_light_lines(2)
                .draw()
                .map_err(e)?;
            for (pts, color) in [(meas, RED), (truth, BLUE)] {
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(1)))
                    .map_err(e)?;
                chart
                    .draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))
                    .map_err(e)?;
            }
        }
        Ok(())
    }
}

/// Fig. 8: the arm's θ(t) and the flight paths of successive throws, from the first (light) to
/// the last (dark).
pub struct SuccessiveFigure<'a> {
    pub views: Vec<&'a ThrowView>,
}

impl Figure for SuccessiveFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res {
        let areas = root.split_evenly((1, 2));
        let n = self.views.len().max(2) as f64;
        let shade = |i: usize| {
            let k = 200 - (170.0 * i as f64 / (n - 1.0)) as u8;
            RGBColor(k, k, 255)
        };
        let (t0, t1) = finite_range(self.views.iter().flat_map(|v| v.measured.t.iter().copied()));
        let (lo, hi) = finite_range(self.views.iter().flat_map(|v| v.measured.theta.iter().copied()));
        let mut chart = ChartBuilder::on(&areas[0])
            .caption("θ(t) of successive throws", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("θ [rad]")
            .max_light_lines(2)
            .draw()
            .map_err(e)?;
        for (i, v) in self.views.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(
                    points(&v.measured.t, &v.measured.theta),
                    shade(i).stroke_width(1),
                ))
                .map_err(e)?;
        }
        let paths: Vec<&Vec<[f64; 2]>> = self.views.iter().map(|v| &v.scene.path).collect();
        let (x0, x1) = finite_range(paths.iter().flat_map(|p| p.iter().map(|q| q[0])));
        let (y0, y1) = finite_range(paths.iter().flat_map(|p| p.iter().map(|q| q[1])));
        let mut chart = ChartBuilder::on(&areas[1])
            .caption("flight paths of successive throws", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .max_light_lines(2)
            .draw()
            .map_err(e)?;
        for (i, p) in paths.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(
                    p.iter().map(|q| (q[0], q[1])),
                    shade(i).stroke_width(1),
                ))
                .map_err(e)?;
        }
        Ok(())
    }
}

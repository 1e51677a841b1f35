//! Figures of a run's throws together: their error norms (Fig. 7) and their successive
//! trajectories (Fig. 8).

use super::{e, finite_range, points, Figure, Res};
use crate::throw_views::ThrowView;
use plotters::coord::Shift;
use plotters::prelude::*;
use throwcell_rundir::summary::{ThresholdSummary, ZError};

/// Fig. 7: the error norms of each throw, measured (camera, red) and true (simulator, blue),
/// with a learn run's threshold dashed.
pub struct ErrorsFigure {
    /// (part, measured error, true error) per throw.
    pub rows: Vec<(u64, Option<ZError>, Option<ZError>)>,
    /// A learn run's threshold, drawn dashed.
    pub threshold: Option<ThresholdSummary>,
}

impl Figure for ErrorsFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 420)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res {
        type Pick = fn(&ZError) -> f64;
        let panels: [(&str, Pick, Option<f64>); 3] = [
            ("position error [mm]", |z| z.pos_mm, self.threshold.map(|t| t.pos_mm)),
            (
                "orientation error [°]",
                |z| z.phi_deg,
                self.threshold.map(|t| t.phi_deg),
            ),
            ("ẏ error [m/s]", |z| z.vy_mps, self.threshold.map(|t| t.y_dot)),
        ];
        let n = self.rows.len().max(1) as f64;
        for (area, (name, pick, bound)) in root.split_evenly((1, 3)).iter().zip(panels) {
            let series = |k: usize| -> Vec<(f64, f64)> {
                self.rows
                    .iter()
                    .enumerate()
                    .filter_map(|(i, r)| if k == 0 { r.1 } else { r.2 }.map(|z| ((i + 1) as f64, pick(&z))))
                    .collect()
            };
            let (meas, truth) = (series(0), series(1));
            let (_, hi) = finite_range(meas.iter().chain(&truth).map(|p| p.1).chain(bound));
            let mut chart = ChartBuilder::on(area)
                .caption(name, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(0.5..n + 0.5, 0.0..hi.max(1e-6))
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(if self.threshold.is_some() { "trial" } else { "throw" })
                .max_light_lines(2)
                .draw()
                .map_err(e)?;
            if let Some(b) = bound {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.5, b), (n + 0.5, b)],
                        6,
                        4,
                        BLACK.stroke_width(1),
                    ))
                    .map_err(e)?;
            }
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

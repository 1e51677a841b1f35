//! Figures of one throw: its arm series against the plan (Figs. 4, 5) and the throw to scale
//! (Figs. 3, 10).

use super::{e, finite_range, points, Figure, Res};
use crate::scene::{bounds, Polygon as Outline, Scene};
use crate::series::{margins, ArmSeries, Limits};
use crate::throw_views::ThrowView;
use plotters::coord::Shift;
use plotters::prelude::*;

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

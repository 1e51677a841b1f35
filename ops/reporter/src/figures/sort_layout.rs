//! Fig. 10 of a sort run: the pallets and nests to scale with every thrown part's swept
//! polygon, coloured by its fate.

use super::{e, Figure, Res};
use crate::scene::{bounds_of, Polygon as Outline};
use crate::sort_view::{SortScene, STEP};
use plotters::coord::Shift;
use plotters::element::Polygon;
use plotters::prelude::*;
use throwcell_rundir::summary::Fate;

/// The sort layout with the flights of a run.
pub struct SortFigure<'a> {
    pub scene: &'a SortScene,
}

/// The colour of a fate, and its name in the legend.
pub fn fate_colour(fate: Fate) -> (RGBColor, &'static str) {
    match fate {
        Fate::Placed => (RGBColor(30, 140, 60), "placed"),
        Fate::Misplaced => (RGBColor(230, 130, 0), "misplaced"),
        _ => (RGBColor(210, 30, 30), "dropped"),
    }
}

fn closed(p: &Outline) -> Vec<(f64, f64)> {
    p.iter().chain(p.first()).map(|q| (q[0], q[1])).collect()
}

impl SortFigure<'_> {
    /// The figure's title: what its flights are.
    pub fn title(&self) -> String {
        format!(
            "sort layout: each thrown part every {:.0} ms of its flight predicted by the {} model from its planned release; at rest by the truth",
            STEP * 1e3,
            self.scene.model
        )
    }
}

impl Figure for SortFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 850)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Res {
        let s = self.scene;
        let (w, h) = self.size();
        // The plot area's share of the figure, for equal scales on both axes.
        let aspect = (w as f64 - 80.0) / (h as f64 - 90.0);
        let (x0, x1, y0, y1) = bounds_of(s.points().chain([&[0.0, 0.0]]), 0.04, aspect);
        let mut chart = ChartBuilder::on(root)
            .caption(self.title(), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        // A tick a rounding off zero reads 0.0, not −0.0.
        let label = |v: &f64| format!("{:.1}", if v.abs() < 1e-9 { 0.0 } else { *v });
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&label)
            .y_label_formatter(&label)
            .max_light_lines(1)
            .draw()
            .map_err(e)?;
        draw_pallets(&mut chart, s)?;
        let labelled = draw_flights(&mut chart, s)?;
        for n in &s.nests {
            chart
                .draw_series(DashedLineSeries::new(closed(&n.seated), 4, 3, BLACK.stroke_width(1)))
                .map_err(e)?;
            let top = n.seated.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max);
            chart
                .draw_series([Text::new(
                    format!("nest {}", n.id),
                    (n.pose[0] - 0.02, top + 0.02),
                    ("sans-serif", 15).into_font(),
                )])
                .map_err(e)?;
        }
        if !labelled.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

/// The chart of a sort figure: metres on both axes.
type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// The pallets' slabs, each with its id under its lowest point.
fn draw_pallets<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &SortScene) -> Res {
    let wood = RGBColor(205, 190, 160);
    for (id, p) in &s.pallets {
        chart.draw_series([Polygon::new(closed(p), wood.filled())]).map_err(e)?;
        chart
            .draw_series([PathElement::new(closed(p), BLACK.stroke_width(1))])
            .map_err(e)?;
        // The pallet's id under its slab's lowest point.
        let low = p
            .iter()
            .copied()
            .min_by(|a, b| a[1].total_cmp(&b[1]))
            .unwrap_or([0.0; 2]);
        chart
            .draw_series([Text::new(
                format!("pallet {id}"),
                (low[0], low[1] - 0.008),
                ("sans-serif", 13).into_font().color(&RGBColor(90, 70, 40)),
            )])
            .map_err(e)?;
    }
    Ok(())
}

/// The arm at each release, the pivot, and every flight swept and at rest coloured by its
/// fate; the names of the fates in the legend.
fn draw_flights<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &SortScene) -> Result<Vec<&'static str>, String> {
    let grey = RGBColor(170, 170, 170);
    for f in &s.flights {
        let [a, b] = f.arm;
        chart
            .draw_series([PathElement::new(vec![(a[0], a[1]), (b[0], b[1])], grey.stroke_width(1))])
            .map_err(e)?;
    }
    chart
        .draw_series([Circle::new((0.0, 0.0), 4, BLACK.filled())])
        .map_err(e)?;
    chart
        .draw_series([Text::new("pivot", (0.008, -0.012), ("sans-serif", 13).into_font())])
        .map_err(e)?;
    // Each fate's legend entry carries its count, on its first flight.
    let mut labelled = Vec::new();
    for f in &s.flights {
        let (colour, name) = fate_colour(f.fate);
        for p in &f.swept {
            chart
                .draw_series([Polygon::new(closed(p), colour.mix(0.06).filled())])
                .map_err(e)?;
        }
        // The part's number over the top of its flight.
        if let Some(top) = f.swept.iter().flatten().max_by(|a, b| a[1].total_cmp(&b[1])) {
            chart
                .draw_series([Text::new(
                    format!("part {}", f.part),
                    (top[0] - 0.02, top[1] + 0.018),
                    ("sans-serif", 13).into_font().color(&colour),
                )])
                .map_err(e)?;
        }
        let drawn = chart
            .draw_series(
                f.swept
                    .iter()
                    .map(|p| PathElement::new(closed(p), colour.mix(0.55).stroke_width(1))),
            )
            .map_err(e)?;
        if !labelled.contains(&name) {
            labelled.push(name);
            drawn
                .label(format!("{name} ({})", s.count(f.fate)))
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], colour.filled()));
        }
        if let Some(rest) = &f.rest {
            chart
                .draw_series([Polygon::new(closed(rest), colour.mix(0.8).filled())])
                .map_err(e)?;
            chart
                .draw_series([PathElement::new(closed(rest), BLACK.stroke_width(1))])
                .map_err(e)?;
        }
    }
    Ok(labelled)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sort_view::{sort_scene, tests::thrown_to};
    use throwcell_config::CellConfig;

    #[test]
    fn the_sort_figure_is_written_with_every_nest_and_fate() {
        let config = CellConfig::default();
        let records = [thrown_to(&config, 1, 1, true), thrown_to(&config, 2, 3, false)];
        let scene = sort_scene(&config, false, &records).unwrap();
        let dir = tempfile::tempdir().unwrap();
        // plotters lays text out with a registered font, in SVG too.
        assert!(super::super::register_png_font(), "a DejaVuSans.ttf to draw text with");
        let written = super::super::render(&SortFigure { scene: &scene }, dir.path(), "sort-layout", true).unwrap();
        assert_eq!(
            written,
            ["svg", "png"].map(|x| dir.path().join(format!("sort-layout.{x}")))
        );
        let png = std::fs::read(&written[1]).unwrap();
        assert!(
            png.len() > 10_000 && png.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{} bytes",
            png.len()
        );
        let svg = std::fs::read_to_string(&written[0]).unwrap();
        for text in [
            "nest 1",
            "nest 2",
            "nest 3",
            "pallet 1",
            "part 1",
            "part 2",
            "placed (1)",
            "dropped (1)",
            "predicted by the release model",
        ] {
            assert!(svg.contains(text), "the figure shows {text}");
        }
        // Every outline of both flights and both rest poses, closed.
        let outlines: usize = scene.flights.iter().map(|f| f.swept.len() + 1).sum();
        assert!(svg.matches("<polyline").count() >= outlines, "{outlines} outlines");
        assert!(!svg.contains("misplaced"), "no part was misplaced");
    }
}

//! `index.html`: the figures and the run's summary table.

use throwcell_rundir::summary::Summary;

/// A figure file (relative to the report directory) and its caption.
pub struct FigureRef {
    pub file: String,
    pub caption: String,
}

/// Text made safe for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The report page.
pub fn index(title: &str, summary: Option<&Summary>, figures: &[FigureRef]) -> String {
    let mut h = String::new();
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 8px;text-align:right}}figure{{margin:1em 0}}img{{max-width:100%}}</style></head><body>\n<h1>{0}</h1>\n",
        escape(title)
    ));
    if let Some(s) = summary {
        let p = &s.parts;
        h.push_str(&format!(
            "<p>{} run, seed {}, {}: {} of {} placed, {} misplaced, {} dropped, {} rejected, {} lost; {} servo ticks, {} deadline misses; planner p50 {:.0} ms, max {:.0} ms.</p>\n",
            escape(&s.mode), s.seed, if s.completed { "completed" } else { "not completed" },
            p.placed, p.total, p.misplaced, p.dropped, p.rejected, p.lost, s.servo.ticks, s.sim.deadline_misses, s.planner_ms.p50, s.planner_ms.max
        ));
        h.push_str("<table><tr><th>part</th><th>result</th><th>pos mm</th><th>φ °</th><th>ẏ m/s</th><th>true pos mm</th><th>true φ °</th><th>true ẏ m/s</th><th>frames</th></tr>\n");
        let f = |v: Option<f64>, d: usize| v.map_or("—".to_string(), |v| format!("{v:.d$}"));
        for r in &s.throws {
            let (m, t) = (r.measured_error, r.true_error);
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                r.part, escape(&r.place()),
                f(m.map(|e| e.pos_mm), 1), f(m.map(|e| e.phi_deg), 1), f(m.map(|e| e.vy_mps), 3),
                f(t.map(|e| e.pos_mm), 1), f(t.map(|e| e.phi_deg), 1), f(t.map(|e| e.vy_mps), 3),
                r.samples
            ));
        }
        h.push_str("</table>\n");
    }
    for fig in figures {
        h.push_str(&format!(
            "<figure><img src=\"{}\" alt=\"{1}\"><figcaption>{1}</figcaption></figure>\n",
            escape(&fig.file),
            escape(&fig.caption)
        ));
    }
    h.push_str("</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_lists_every_figure_escaped() {
        let page = index(
            "run <1>",
            None,
            &[FigureRef {
                file: "throw-1-arm.svg".into(),
                caption: "θ & τ".into(),
            }],
        );
        assert!(page.starts_with("<!DOCTYPE html>"));
        assert!(page.contains("<h1>run &lt;1&gt;</h1>"));
        assert!(page.contains("<img src=\"throw-1-arm.svg\" alt=\"θ &amp; τ\">"));
        assert!(page.trim_end().ends_with("</html>"));
    }
}

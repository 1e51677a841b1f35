//! What the launcher shows of a run: the text of its status line (parts placed of the total,
//! rejects, the last throw's errors, throughput) and, at the end, the run as a table.

use comfy_table::{presets::UTF8_FULL_CONDENSED, Cell, CellAlignment, Table};
use throwcell_rundir::summary::{Fate, Summary, ThrowRecord, ZError};

/// The run so far.
#[derive(Debug, Clone, Default)]
pub struct Progress {
    /// Throws the scenario asks for.
    pub total: u64,
    pub placed: u64,
    pub rejected: u64,
    pub dropped: u64,
    pub last: Option<ThrowRecord>,
}

impl Progress {
    pub fn new(total: u64) -> Progress {
        Progress {
            total,
            ..Progress::default()
        }
    }

    /// Counts a finished throw; a recirculated part counts as rejected here, a misplaced one
    /// as dropped.
    pub fn add(&mut self, r: &ThrowRecord) {
        match r.fate() {
            Fate::Rejected | Fate::Recirculated => self.rejected += 1,
            Fate::Placed => self.placed += 1,
            Fate::Dropped | Fate::Misplaced => self.dropped += 1,
        }
        self.last = Some(r.clone());
    }

    pub fn done(&self) -> u64 {
        self.placed + self.rejected + self.dropped
    }

    /// The status line after `elapsed_s` seconds of run.
    pub fn line(&self, elapsed_s: f64) -> String {
        let rate = match elapsed_s > 0.0 {
            true => self.done() as f64 / elapsed_s * 60.0,
            false => 0.0,
        };
        let last = match &self.last {
            Some(r) => format!(" │ last: part {} {}", r.part, short(r.measured_error)),
            None => String::new(),
        };
        format!(
            "placed {}/{} │ rejected {} │ dropped {}{last} │ {rate:.1} throws/min │ {elapsed_s:.0} s",
            self.placed, self.total, self.rejected, self.dropped
        )
    }
}

fn short(e: Option<ZError>) -> String {
    e.map_or("(no measurement)".into(), |e| {
        format!("{:.1} mm {:.1}° {:.3} m/s", e.pos_mm, e.phi_deg, e.vy_mps)
    })
}

/// The run as a table: one row per throw, then the totals.
pub fn summary_table(s: &Summary) -> String {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "part",
        "result",
        "pos mm",
        "φ °",
        "ẏ m/s",
        "true pos mm",
        "true φ °",
        "true ẏ m/s",
        "frames",
    ]);
    let num = |v: Option<f64>, digits: usize| {
        Cell::new(v.map_or("—".into(), |v| format!("{v:.digits$}"))).set_alignment(CellAlignment::Right)
    };
    for r in &s.throws {
        let (m, tr) = (r.measured_error, r.true_error);
        t.add_row(vec![
            Cell::new(r.part),
            Cell::new(r.place()),
            num(m.map(|e| e.pos_mm), 1),
            num(m.map(|e| e.phi_deg), 1),
            num(m.map(|e| e.vy_mps), 3),
            num(tr.map(|e| e.pos_mm), 1),
            num(tr.map(|e| e.phi_deg), 1),
            num(tr.map(|e| e.vy_mps), 3),
            Cell::new(r.samples).set_alignment(CellAlignment::Right),
        ]);
    }
    let p = &s.parts;
    format!(
        "{t}\n{} run, seed {}, {}: {} of {} placed, {} misplaced, {} dropped, {} rejected, {} lost; {} servo ticks, {} deadline misses; planner p50 {:.0} ms, max {:.0} ms",
        s.mode,
        s.seed,
        if s.completed { "completed" } else { "NOT completed" },
        p.placed,
        p.total,
        p.misplaced,
        p.dropped,
        p.rejected,
        p.lost,
        s.servo.ticks,
        s.sim.deadline_misses,
        s.planner_ms.p50,
        s.planner_ms.max
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::FlightParams;
    use throwcell_rundir::summary::{Parts, PlannerMs};

    fn throw(part: u64, caught: bool, planned: bool) -> ThrowRecord {
        let goal = [0.0, 0.4, 150f64.to_radians(), 0.0];
        let release = FlightParams {
            theta: 0.36,
            theta_dot: 9.3,
            radius: 0.28,
            flight_time: 0.3,
        };
        let mut r = ThrowRecord::new(
            part,
            goal,
            planned.then_some(release),
            planned.then_some([0.01, 0.4, goal[2], 0.0]),
            None,
        );
        r.caught = caught;
        r.nest = caught.then_some(0);
        r
    }

    #[test]
    fn the_line_counts_parts_and_shows_the_last_throw() {
        let mut p = Progress::new(5);
        assert!(p
            .line(0.0)
            .starts_with("placed 0/5 │ rejected 0 │ dropped 0 │ 0.0 throws/min"));
        p.add(&throw(1, true, true));
        p.add(&throw(2, false, false));
        p.add(&throw(3, false, true));
        let line = p.line(60.0);
        assert!(line.contains("placed 1/5 │ rejected 1 │ dropped 1"), "{line}");
        assert!(line.contains("last: part 3 10.0 mm 0.0° 0.000 m/s"), "{line}");
        assert!(line.contains("3.0 throws/min"), "{line}");
    }

    #[test]
    fn the_table_has_a_row_per_throw_and_the_totals() {
        let s = Summary {
            scenario: "throw".into(),
            seed: 1,
            mode: "lockstep".into(),
            completed: true,
            cell_time_s: 1.0,
            wall_time_s: 1.0,
            throws: vec![throw(1, true, true), throw(2, false, false)],
            sim: Default::default(),
            servo: Default::default(),
            planner_ms: PlannerMs::default(),
            parts: Parts {
                total: 2,
                placed: 1,
                rejected: 1,
                ..Parts::default()
            },
            learn: None,
            sort: None,
            faults: Vec::new(),
            bad_samples: Default::default(),
        };
        let text = summary_table(&s);
        assert!(text.contains("nest 0") && text.contains("rejected"), "{text}");
        assert!(text.contains("10.0"), "{text}");
        assert!(
            text.contains("1 of 2 placed, 0 misplaced, 0 dropped, 1 rejected, 0 lost"),
            "{text}"
        );
    }
}

//! The sort scenario judged by the simulator's truth: which nest each part was assigned to
//! (the scheduler's journal), where it came to rest (`cell/landing`), and whether that is its
//! own nest in the wanted orientation.

use std::f64::consts::TAU;
use std::path::Path;
use throwcell_bus::topics::CellLanding;
use throwcell_config::CellConfig;
use throwcell_rundir::summary::{Cycle, Fate, NestSummary, SortSummary, ThrowRecord};
use throwcell_schedule::{parse_journal, Event, Layout, Nest};

pub struct Judge {
    /// The nests in the simulator's numbering (`Layout::nests` order).
    nests: Vec<Nest>,
    symmetry: u32,
}

impl Judge {
    pub fn new(config: &CellConfig) -> Result<Judge, String> {
        let layout: Layout = config.layout().map_err(|e| e.to_string())?;
        Ok(Judge {
            nests: layout.nests().cloned().collect(),
            symmetry: config.part.symmetry.max(1),
        })
    }

    /// φ's distance from `wanted`, modulo the part's symmetry, rad.
    fn seat_error(&self, phi: f64, wanted: f64) -> f64 {
        let period = TAU / f64::from(self.symmetry);
        let d = (phi - wanted).rem_euclid(period);
        d.min(period - d)
    }

    /// Fills in the record's sort fields: its assigned nest from `journal`, where it rests by
    /// the truth and whether that is its own nest in the wanted orientation.
    pub fn judge(&self, record: &mut ThrowRecord, landing: Option<&CellLanding>, journal: &[Event]) {
        record.assigned_nest = journal.iter().find_map(|e| match *e {
            Event::Assigned { part, nest, .. } if part == record.part => Some(nest),
            _ => None,
        });
        let Some(l) = landing.filter(|l| l.was_thrown()) else {
            return;
        };
        let [x, y, phi] = l.rest_pose;
        record.rest = Some([x, y, phi.to_degrees()]);
        record.min_clearance_mm = l.clearance().map(|c| c * 1e3);
        if !l.is_caught() {
            return;
        }
        let Some(nest) = self.nests.get(l.nest as usize) else {
            record.misplaced = true;
            return;
        };
        record.nest = Some(nest.id);
        let error = self.seat_error(phi, nest.pose[2]);
        record.seat_error_deg = Some(error.to_degrees());
        record.misplaced = record.assigned_nest != Some(nest.id) || error > nest.tolerance_phi;
    }

    /// The scenario's figures over `records`, the last landing at `end_s` of simulated time.
    pub fn summary(&self, records: &[ThrowRecord], end_s: f64) -> SortSummary {
        let thrown: Vec<&ThrowRecord> = records
            .iter()
            .filter(|r| r.thrown && r.planned_release.is_some())
            .collect();
        let placed = records.iter().filter(|r| r.fate() == Fate::Placed).count();
        let nests = self
            .nests
            .iter()
            .map(|n| {
                let held = records
                    .iter()
                    .filter(|r| r.caught && r.nest == Some(n.id))
                    .map(|r| r.part)
                    .collect();
                NestSummary {
                    id: n.id,
                    pallet: n.pallet,
                    kind: n.kind.clone(),
                    pose: [n.pose[0], n.pose[1], n.pose[2].to_degrees()],
                    held,
                }
            })
            .collect();
        SortSummary {
            first_throw_success_rate: (!thrown.is_empty()).then(|| placed as f64 / thrown.len() as f64),
            min_clearance_mm: records.iter().filter_map(|r| r.min_clearance_mm).min_by(f64::total_cmp),
            throughput_parts_per_hour: (end_s > 0.0).then(|| placed as f64 / end_s * 3600.0),
            cycle_s: Cycle::of(&records.iter().filter_map(|r| r.timing).collect::<Vec<_>>()),
            nests,
        }
    }
}

/// The goal the scheduler chose for `part` (its nest's pose and the ẏ), by the journal: x m,
/// y m, φ rad, ẏ m/s.
pub fn planned_goal(journal: &[Event], part: u64) -> Option<[f64; 4]> {
    journal.iter().find_map(|e| match e {
        Event::Planned { part: p, goal, .. } if *p == part => Some([goal.x, goal.y, goal.phi, goal.y_dot]),
        _ => None,
    })
}

/// The scheduler's journal as far as it is written; empty if it cannot be read.
pub fn read_journal(path: &Path) -> Vec<Event> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| parse_journal(&text).ok())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seat_error_wraps_with_the_symmetry() {
        let j = Judge {
            nests: vec![],
            symmetry: 2,
        };
        let deg = f64::to_radians;
        assert!((j.seat_error(deg(182.0), deg(0.0)) - deg(2.0)).abs() < 1e-12);
        assert!((j.seat_error(deg(-3.0), deg(0.0)) - deg(3.0)).abs() < 1e-12);
        let t = Judge { symmetry: 1, ..j };
        assert!((t.seat_error(deg(182.0), deg(0.0)) - deg(178.0)).abs() < 1e-12);
    }
}

//! The sort scenario judged by the simulator's truth: which nest each part was assigned to
//! (the scheduler's journal), where it came to rest (`cell/landing`), and whether that is its
//! own nest in the wanted orientation.

use std::f64::consts::TAU;
use std::path::Path;
use throwcell_bus::topics::CellLanding;
use throwcell_config::CellConfig;
use throwcell_control::SequencerSettings;
use throwcell_rundir::summary::{ConveyorWait, Cycle, Fate, NestSummary, SortSummary, ThrowRecord};
use throwcell_schedule::{parse_journal, Event, Layout, Nest};

pub struct Judge {
    /// The nests in the simulator's numbering (`Layout::nests` order), each with the rotational
    /// symmetry of the kind it holds.
    nests: Vec<(Nest, u32)>,
    /// The nests are the steps of an assembly.
    assembly: bool,
    /// The nominal cell, whose limits bound the cycle.
    cell: throwcell_model::Cell,
}

impl Judge {
    /// The judge of the sort scenario (`assemble` false) or of the assemble scenario.
    pub fn new(config: &CellConfig, assemble: bool) -> Result<Judge, String> {
        let layout: Layout = match assemble {
            true => config.assembly(),
            false => config.layout(),
        }
        .map_err(|e| e.to_string())?;
        let symmetry = |n: &Nest| layout.kind(&n.kind).map_or(1, |k| k.symmetry.max(1));
        let cell = config.cell().map_err(|e| e.to_string())?;
        Ok(Judge {
            cell,
            nests: layout.nests().map(|n| (n.clone(), symmetry(n))).collect(),
            assembly: assemble,
        })
    }
}

/// φ's distance from `wanted`, modulo a part's rotational `symmetry`, rad.
fn seat_error(phi: f64, wanted: f64, symmetry: u32) -> f64 {
    let period = TAU / f64::from(symmetry.max(1));
    let d = (phi - wanted).rem_euclid(period);
    d.min(period - d)
}

impl Judge {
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
        let Some((nest, symmetry)) = self.nests.get(l.nest as usize) else {
            record.misplaced = true;
            return;
        };
        record.nest = Some(nest.id);
        record.seat_offset_mm = Some((x - nest.pose[0]).hypot(y - nest.pose[1]) * 1e3);
        let error = seat_error(phi, nest.pose[2], *symmetry);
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
            .map(|(n, _)| {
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
            .collect::<Vec<NestSummary>>();
        // A part rests in the last step's place, by the truth, only on a whole stack below it.
        let timings: Vec<_> = records.iter().filter_map(|r| r.timing).collect();
        let assemblies_completed = self.assembly.then(|| nests.last().map_or(0, |n| n.held.len()));
        SortSummary {
            first_throw_success_rate: (!thrown.is_empty()).then(|| placed as f64 / thrown.len() as f64),
            min_clearance_mm: records.iter().filter_map(|r| r.min_clearance_mm).min_by(f64::total_cmp),
            throughput_parts_per_hour: (end_s > 0.0).then(|| placed as f64 / end_s * 3600.0),
            // The quickest move from the braking's end to the next start, and the settling.
            cycle_s: Cycle::of(&timings, |from, to| {
                throwcell_control::least_move_time(&self.cell, from, to) + SequencerSettings::default().settle
            }),
            conveyor: ConveyorWait::of(&timings),
            nests,
            assemblies_completed,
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
        let deg = f64::to_radians;
        assert!((seat_error(deg(182.0), deg(0.0), 2) - deg(2.0)).abs() < 1e-12);
        assert!((seat_error(deg(-3.0), deg(0.0), 2) - deg(3.0)).abs() < 1e-12);
        assert!((seat_error(deg(182.0), deg(0.0), 1) - deg(178.0)).abs() < 1e-12);
    }

    #[test]
    fn each_nest_is_judged_with_its_own_kinds_symmetry() {
        // The T (symmetry 1) turned over is far from its nest; the block (2) is not.
        let judge = Judge::new(&CellConfig::default(), false).unwrap();
        let of = |kind: &str| judge.nests.iter().find(|(n, _)| n.kind == kind).unwrap().1;
        assert_eq!((of("block"), of("h"), of("t")), (2, 2, 1));
        let assembly = Judge::new(&CellConfig::default(), true).unwrap();
        assert_eq!(assembly.nests.len(), 2);
    }
}

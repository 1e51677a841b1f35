//! What a sort layout leaves each nest: `cargo run --release --example layout_probe [CONFIG]`
//! (default `ops/cell.toml`) prints, nest by nest, the band of φ the cell lands its kind with
//! there (over `[sort] y_dot` and the planner's brakings), and for each candidate ẏ the band at
//! that ẏ alone (`Planner::reach`, the planner's own search) and, when its predicted flight
//! comes down at least `[sort] approach` more steeply than the floor, that flight's clearance up
//! to the nest's mouth from the pallets alone and from the pallets with a part seated in every
//! other nest (the fullest cell), mm, and what it comes closest to.
//!
//! It predicts as the scheduler does before its first part (`Curves::trace`, `sample_flight`,
//! `descent_angle`, `clearance`), for each kind's first presentation only: the scheduler's
//! choice at run time adds the parts of the moment, and a part lying otherwise on the conveyor
//! has its own band. A nest whose band barely holds its φ may still be refused by the
//! planner's own search at the ẏ the scheduler chose (a run's `rejected` events say
//! `out_of_reach`): the band at each ẏ shows how close φ is to its edge.

use std::error::Error;
use std::f64::consts::TAU;
use std::path::PathBuf;
use throwcell_config::CellConfig;
use throwcell_model::{FlightModel, Goal, LandingPoint, PhiInterval, SearchOptions};
use throwcell_plan::Planner;
use throwcell_schedule::{
    clearance, descent_angle, equivalent_in_band, sample_flight, Curves, Layout, Nest, Obstacle, Owner,
};

/// Every pallet's body, and with `seated` a part seated in every nest but `nest`.
fn obstacles(layout: &Layout, nest: u32, seated: bool) -> Vec<Obstacle> {
    let pallets = layout.pallets.iter().map(|p| Obstacle {
        polygon: p.outline.clone(),
        owner: Owner::Pallet(p.id),
    });
    let parts = layout.nests().filter(|n| seated && n.id != nest).filter_map(|n| {
        let outline = layout.kind(&n.kind)?.outline().ok()?;
        Some(Obstacle::placed(u64::from(n.id), &outline, n.pose))
    });
    pallets.chain(parts).collect()
}

/// A band of φ in degrees.
fn degrees(band: &[PhiInterval]) -> String {
    let b: Vec<String> = (band.iter())
        .map(|i| format!("[{:.1}°, {:.1}°]", i.min.to_degrees(), i.max.to_degrees()))
        .collect();
    b.join(" ")
}

/// One nest's line: its band, then each candidate ẏ's clearances.
fn probe(config: &CellConfig, layout: &Layout, nest: &Nest, y_dots: &[f64]) -> Result<String, Box<dyn Error>> {
    let k = config.kind_index(&nest.kind).ok_or("a nest's kind is not configured")?;
    let kind = layout.kind(&nest.kind).ok_or("a nest's kind is not in the layout")?;
    let cell = config.cell_for(k)?;
    let model = config.flight_model_for(k, &cell)?;
    let planner = Planner::new(&cell, model.as_ref(), config.planner.clone())?;
    let brakings = planner.brakings();
    let models: Vec<&dyn FlightModel> = brakings
        .iter()
        .map(|(_, m)| m.as_deref().unwrap_or(model.as_ref()))
        .collect();
    let [x, y, phi] = nest.pose;
    let curves = Curves::trace(&models, &cell, [x, y], y_dots, &SearchOptions::default());
    let mut line = format!(
        "nest {:>3} pallet {:>3} {:<6} ({x:.3}, {y:.3}, {:.1}°) band {}",
        nest.id,
        nest.pallet,
        nest.kind,
        phi.to_degrees(),
        degrees(&curves.reach())
    );
    let Ok(phi) = equivalent_in_band(phi, kind.symmetry, &curves.reach()) else {
        line.push_str("\n    out of reach: φ is not in the band");
        return Ok(line);
    };
    let outline = kind.outline()?;
    let tilt = nest.pose[2].rem_euclid(TAU / f64::from(kind.symmetry.max(1)));
    let (alone, full) = (obstacles(layout, nest.id, false), obstacles(layout, nest.id, true));
    let options = config.sort.settings().clearance;
    for &y_dot in y_dots {
        let here = degrees(&planner.reach(&LandingPoint { x, y, y_dot }));
        line.push_str(&format!("\n    ẏ {y_dot:+.2}: band {here}"));
        let goal = Goal { x, y, phi, y_dot };
        let Some((m, u)) = curves.release(&goal) else {
            continue;
        };
        let flight = sample_flight(m, &u, config.sort.flight_samples);
        let Some(descent) = descent_angle(&flight, y_dot) else {
            continue;
        };
        if descent < tilt + config.sort.approach {
            line.push_str(&format!(
                "\n    ẏ {y_dot:+.2}: comes down at {:.0}°, too flat",
                descent.to_degrees()
            ));
            continue;
        }
        let a = clearance(&outline, &flight, &alone, [x, y], &options)?;
        let f = clearance(&outline, &flight, &full, [x, y], &options)?;
        line.push_str(&format!(
            "; comes down at {:.0}°, {:.1} mm from the pallets ({:?}), {:.1} mm with every other nest full ({:?})",
            descent.to_degrees(),
            a.distance * 1e3,
            a.obstacle,
            f.distance * 1e3,
            f.obstacle
        ));
    }
    Ok(line)
}

fn main() -> Result<(), Box<dyn Error>> {
    let path = std::env::args_os().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ops/cell.toml"),
        PathBuf::from,
    );
    let config = CellConfig::from_toml_str(&std::fs::read_to_string(&path)?)?;
    let layout = config.layout()?;
    let y_dots = config.sort.y_dot.values()?;
    for nest in layout.nests() {
        println!("{}", probe(&config, &layout, nest, &y_dots)?);
    }
    Ok(())
}

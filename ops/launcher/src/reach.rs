//! The sort scenario's nests against the cell's reach, checked before anything starts: the
//! planner must land a part at each nest's goal (the seated part's x, y) with its φ, or with
//! one the part's symmetry makes the same, at one of `[sort]`'s ẏ — as the scheduler asks of
//! every throw.

use throwcell_config::CellConfig;
use throwcell_model::orientation::{describe, merge};
use throwcell_model::{LandingPoint, PhiInterval};
use throwcell_plan::Planner;
use throwcell_rundir::summary::wrap_deg;
use throwcell_schedule::equivalent_in_band;

/// The orientations the cell lands a part with at (x, y), merged over `y_dots`.
fn band(planner: &Planner<'_>, x: f64, y: f64, y_dots: &[f64]) -> Vec<PhiInterval> {
    merge(
        y_dots
            .iter()
            .flat_map(|&y_dot| planner.reach(&LandingPoint { x, y, y_dot }))
            .collect(),
    )
}

/// Checks every nest of `[sort]` (or with `assemble`, every step's place on `[assemble]`'s
/// stack); the error names the first one out of reach (its field, its pallet's and its own id)
/// with the band of φ the cell reaches there.
pub fn check_nests(config: &CellConfig, assemble: bool) -> Result<(), String> {
    let layout = match assemble {
        true => config.assembly(),
        false => config.layout(),
    }
    .map_err(|e| e.to_string())?;
    // The cell and flight model of each kind of part, by kind index.
    let kinds = config.parts().count();
    let cells = (0..kinds).map(|k| config.cell_for(k)).collect::<Result<Vec<_>, _>>();
    let cells = cells.map_err(|e| e.to_string())?;
    let models = cells.iter().enumerate().map(|(k, c)| config.flight_model_for(k, c));
    let models = models.collect::<Result<Vec<_>, _>>().map_err(|e| e.to_string())?;
    let y_dots = config.sort.y_dot.values().map_err(|e| format!("sort.y_dot: {e}"))?;
    // `SortConfig::layout` keeps `[sort]`'s order of pallets and of their nests.
    for (i, placed) in layout.pallets.iter().enumerate() {
        for (j, nest) in placed.nests.iter().enumerate() {
            let field = match assemble {
                true => format!("assemble.steps[{j}]"),
                false => format!("sort.pallets[{i}].nests[{j}]"),
            };
            let order = layout.kind(&nest.kind).map_or(1, |k| k.symmetry.max(1));
            let k = config.kind_index(&nest.kind).unwrap_or(0);
            let planner = Planner::new(&cells[k], models[k].as_ref(), config.planner.clone());
            let planner = planner.map_err(|e| e.to_string())?;
            let [x, y, phi] = nest.pose;
            let reached = band(&planner, x, y, &y_dots);
            if equivalent_in_band(phi, order, &reached).is_ok() {
                if assemble {
                    continue;
                }
                // The simulator's pocket must seat the part at that tilt too.
                let tilt = throwcell_plant::wrap_symmetric(phi, order);
                let (lo, hi) = throwcell_plant::POCKET_TILT;
                if !(lo..=hi).contains(&tilt) {
                    return Err(format!(
                        "{field} (pallet {}, nest {}): no pocket of the simulator seats a part \
                         tilted {:.1}° (its φ modulo its symmetry {order}): the floor must tilt within [{:.0}°, {:.0}°]",
                        placed.id,
                        nest.id,
                        tilt.to_degrees(),
                        lo.to_degrees(),
                        hi.to_degrees()
                    ));
                }
                continue;
            }
            let turn = std::f64::consts::TAU / f64::from(order);
            let same: Vec<String> = (0..order)
                .map(|k| format!("{:.1}°", wrap_deg((phi + f64::from(k) * turn).to_degrees())))
                .collect();
            // To the millimetre per second, without trailing zeros.
            let speeds: Vec<String> = y_dots.iter().map(|v| format!("{}", (v * 1e3).round() / 1e3)).collect();
            return Err(format!(
                "{field} (pallet {}, nest {}) is out of reach: its part ({}) seated at x = {x:.3} m, \
                 y = {y:.3} m wants φ = {} (symmetry {order}), but the cell lands a part there with φ {} over ẏ = {} m/s",
                placed.id,
                nest.id,
                nest.kind,
                same.join(" or "),
                describe(&reached),
                speeds.join(", "),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_nests_are_reached_and_one_turned_out_of_its_band_is_named() {
        let config = CellConfig::default();
        assert_eq!(check_nests(&config, false), Ok(()));
        assert_eq!(check_nests(&config, true), Ok(()));
        // The far high pallet's nest turned by 120° wants the block at 144° or −36°: the cell
        // lands it there with φ in bands around its 24° (19°–33°), none near either.
        let mut turned = config.clone();
        turned.sort.pallets[0].nests[0].turn = 120f64.to_radians();
        let why = check_nests(&turned, false).unwrap_err();
        assert!(
            why.starts_with("sort.pallets[0].nests[0] (pallet 1, nest 1) is out of reach"),
            "{why}"
        );
        assert!(why.contains("φ = 144.0° or -36.0° (symmetry 2)"), "{why}");
        let band = why.split("with φ ").nth(1).unwrap();
        assert!(band.contains("and 19°–33° and"), "{why}");
        // Without the symmetry only 135° itself is asked for.
        turned.part.symmetry = 1;
        assert!(check_nests(&turned, false)
            .unwrap_err()
            .contains("φ = 144.0° (symmetry 1)"));
        // Turned by 75° it is reached (at 99°, or −81°), but no pocket seats a part that steep.
        let mut steep = config.clone();
        steep.sort.pallets[0].nests[0].turn = 75f64.to_radians();
        let why = check_nests(&steep, false).unwrap_err();
        assert!(
            why.contains("(pallet 1, nest 1): no pocket of the simulator seats a part tilted -81.0°"),
            "{why}"
        );
    }
}

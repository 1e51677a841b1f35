//! The sort scenario's nests against the cell's reach, checked before anything starts: the
//! planner must land a part at each nest's goal (the seated part's x, y) with its φ, or with
//! one the part's symmetry makes the same, at one of `[sort]`'s ẏ — as the scheduler asks of
//! every throw. The landing curves the check traces at the nests, for every way each kind lies
//! and every braking, are what the planner and the scheduler start from (`curves.json`).

use throwcell_config::{CellConfig, PartConfig};
use throwcell_model::orientation::{describe, merge};
use throwcell_model::{Cell, FlightModel, LandingPoint, Lying, PhiInterval, TracedCurve, TracedCurves};
use throwcell_plan::Planner;
use throwcell_rundir::summary::wrap_deg;
use throwcell_schedule::{equivalent_in_band, nest_goal, Layout};

/// The orientations the cell lands a part with at (x, y), merged over `y_dots`.
fn band(planner: &Planner<'_>, x: f64, y: f64, y_dots: &[f64]) -> Vec<PhiInterval> {
    merge(
        y_dots
            .iter()
            .flat_map(|&y_dot| planner.reach(&LandingPoint { x, y, y_dot }))
            .collect(),
    )
}

/// The landing points of `layout`'s nests of kind `name`, at each of `y_dots`.
fn nest_points(layout: &Layout, name: &str, y_dots: &[f64]) -> Vec<LandingPoint> {
    (layout.nests().filter(|n| n.kind == name))
        .flat_map(|n| n.landing_points(y_dots))
        .collect()
}

/// Each way a kind lies, grouped with the first of its kind with the same cell and outline as
/// it lies (so the same flight model): the planner's curves are the same for all of them.
/// Gives the index of each group's first and the group.
fn alike(lyings: &[Lying], cells: &[Cell], parts: &[PartConfig]) -> Vec<(usize, Vec<Lying>)> {
    let mut groups: Vec<(usize, Vec<Lying>)> = Vec::new();
    for (i, &lying) in lyings.iter().enumerate() {
        let same = |j: usize| lyings[j].kind == lying.kind && cells[j] == cells[i] && parts[j].shape == parts[i].shape;
        match groups.iter_mut().find(|(first, _)| same(*first)) {
            Some((_, group)) => group.push(lying),
            None => groups.push((i, vec![lying])),
        }
    }
    groups
}

/// Checks every nest of `[sort]` (or with `assemble`, every step's place on `[assemble]`'s
/// stack); the error names the first one out of reach (its field, its pallet's and its own id)
/// with the band of φ the cell reaches there. Gives the landing curves traced at the nests.
pub fn check_nests(config: &CellConfig, assemble: bool) -> Result<TracedCurves, String> {
    let layout = match assemble {
        true => config.assembly(),
        false => config.layout(),
    }
    .map_err(|e| e.to_string())?;
    let y_dots = config.sort.y_dot.values().map_err(|e| format!("sort.y_dot: {e}"))?;
    // The cell and flight model of each way a kind lies, as the planner process has them.
    let lyings = config.lyings();
    let cells = (lyings.iter())
        .map(|l| config.cell_presented(l.kind as usize, l.presentation as usize))
        .collect::<Result<Vec<Cell>, _>>()
        .map_err(|e| e.to_string())?;
    let models = (lyings.iter().zip(&cells))
        .map(|(l, c)| config.flight_model_presented(l.kind as usize, l.presentation as usize, c))
        .collect::<Result<Vec<Box<dyn FlightModel>>, _>>()
        .map_err(|e| e.to_string())?;
    let parts = (lyings.iter())
        .map(|&l| config.lying_as(l).map(|(part, _)| part))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let mut planners = Vec::new();
    let mut traced = TracedCurves::default();
    for (i, group) in alike(&lyings, &cells, &parts) {
        let planner = Planner::new(&cells[i], models[i].as_ref(), config.planner.clone()).map_err(|e| e.to_string())?;
        let planner = planner.with_anchors(nest_points(&layout, &parts[i].name, &y_dots));
        let curves = planner.trace_anchors().into_iter();
        traced.curves.extend(curves.map(|(braking, at, branches)| TracedCurve {
            lyings: group.clone(),
            braking,
            at,
            branches,
        }));
        planners.push((group, planner));
    }
    // `SortConfig::layout` keeps `[sort]`'s order of pallets and of their nests.
    for (i, placed) in layout.pallets.iter().enumerate() {
        for (j, nest) in placed.nests.iter().enumerate() {
            let field = match assemble {
                true => format!("assemble.steps[{j}]"),
                false => format!("sort.pallets[{i}].nests[{j}]"),
            };
            let order = layout.kind(&nest.kind).map_or(1, |k| k.symmetry.max(1));
            // The kind lying as its first presentation, the nest's φ turned back by it.
            let first = Lying::new(config.kind_index(&nest.kind).unwrap_or(0) as u32, 0);
            let turn = config.lying_as(first).map_err(|e| e.to_string())?.1;
            let Some((_, planner)) = planners.iter().find(|(group, _)| group.contains(&first)) else {
                return Err(format!("{field}: no kind of part is called {:?}", nest.kind));
            };
            let [x, y, phi] = nest.pose;
            let reached = band(planner, x, y, &y_dots);
            if equivalent_in_band(nest_goal(nest, turn, order).phi, order, &reached).is_ok() {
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
    Ok(traced)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_nests_are_reached_and_one_turned_out_of_its_band_is_named() {
        let config = CellConfig::default();
        let traced = check_nests(&config, false).unwrap();
        assert!(check_nests(&config, true).is_ok());
        // Every way a kind lies has a curve at each of its nests, at every ẏ and braking.
        let y_dots = config.sort.y_dot.values().unwrap().len();
        let brakings = 1 + config.planner.braking_steps;
        let nests = |kind: u32| {
            let name = &config.lying_as(Lying::new(kind, 0)).unwrap().0.name;
            config.layout().unwrap().nests().filter(|n| &n.kind == name).count()
        };
        for lying in config.lyings() {
            let n = traced.of(lying).count();
            assert!(
                n >= nests(lying.kind) * y_dots && n <= nests(lying.kind) * y_dots * brakings,
                "{lying}: {n}"
            );
        }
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

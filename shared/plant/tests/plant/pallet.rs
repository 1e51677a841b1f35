//! Pallets: parts placed in their nests stay as obstacles until the pallet is swapped, and the
//! flight's clearance to the obstacles.

use crate::support::{land, launch, Arrival};
use throwcell_plant::{LandingSite, NestParams, PalletParams, PartParams, Plant, PlantParams, Presentation};

/// A pocket tilted 20° seating `part` at (x, 0.4).
fn pocket(part: &PartParams, x: f64) -> (NestParams, [f64; 3]) {
    let goal = [x, 0.4, 20f64.to_radians()];
    (
        NestParams::seated(goal, part, Presentation::Upright).expect("a nest that seats the part"),
        goal,
    )
}

/// Arrives moving left at 2 m/s, 15° into the pocket's floor, spinning at 3 rad/s.
fn arrival() -> Arrival {
    Arrival {
        dx: 0.0,
        dy: 0.0,
        dphi: 0.0,
        x_dot: -2.0,
        y_dot: -2.0 * 35f64.to_radians().tan(),
        spin: 3.0,
    }
}

/// A cell with a legacy box nest far away (flat index 0) and pallets holding one pocket each.
fn cell(part: &PartParams, xs: &[f64]) -> (PlantParams, Vec<[f64; 3]>) {
    let mut goals = Vec::new();
    let pallets = xs
        .iter()
        .map(|&x| {
            let (nest, goal) = pocket(part, x);
            goals.push(goal);
            PalletParams {
                outline: Vec::new(),
                nests: vec![nest],
            }
        })
        .collect();
    let far = NestParams {
        x: 2.0,
        ..NestParams::default()
    };
    let params = PlantParams {
        nests: vec![far],
        pallets,
        ..PlantParams::default()
    };
    (params, goals)
}

#[test]
fn a_placed_part_stays_and_a_later_part_hits_it() {
    let part = PartParams::block();
    let (params, goals) = cell(&part, &[-0.1]);
    let mut plant = Plant::new(&params).unwrap();
    launch(&mut plant, &part, goals[0], &arrival(), Some(1));
    land(&mut plant);
    let first = plant.landing().unwrap();
    assert_eq!(first.site, LandingSite::Nest(1));
    assert!(first.position_error.unwrap() < 1e-3 && first.orientation_error.unwrap().abs() < 1e-2);
    let placed = plant.placed_parts();
    assert_eq!(placed.len(), 1);
    assert!(first.clearance.is_none_or(|c| c > 0.0), "nothing in the way: {first:?}");

    // The same throw again: the first part sits in the seat.
    launch(&mut plant, &part, goals[0], &arrival(), Some(1));
    land(&mut plant);
    let second = plant.landing().unwrap();
    eprintln!("second: {second:?}");
    let clearance = plant.clearance().unwrap();
    assert!(
        clearance <= 0.0,
        "the second part touched the first: clearance {clearance}"
    );
    assert!(
        second.position_error.is_none_or(|e| e > 0.03),
        "the seat was free: {second:?}"
    );
    let now = plant.placed_parts();
    assert_eq!(now[0], placed[0], "the placed part did not move");
}

#[test]
fn swapping_a_pallet_empties_its_nests() {
    let part = crate::h_part();
    let (params, goals) = cell(&part, &[-0.1, -0.3]);
    assert_eq!(params.pallet_nests(1), 2..3);
    let mut plant = Plant::new(&params).unwrap();
    for (k, goal) in goals.iter().enumerate() {
        launch(&mut plant, &part, *goal, &arrival(), Some(k + 1));
        land(&mut plant);
        assert_eq!(plant.landing().unwrap().site, LandingSite::Nest(k + 1));
    }
    let nests: Vec<usize> = plant.placed_parts().iter().map(|(k, _)| *k).collect();
    assert_eq!(nests, vec![1, 2]);
    plant.swap_pallet(0).unwrap();
    let nests: Vec<usize> = plant.placed_parts().iter().map(|(k, _)| *k).collect();
    assert_eq!(nests, vec![2]);
    assert!(plant.swap_pallet(2).is_err());
    // The emptied nest catches again; the other one is still full.
    launch(&mut plant, &part, goals[0], &arrival(), Some(1));
    land(&mut plant);
    let again = plant.landing().unwrap();
    assert_eq!(again.site, LandingSite::Nest(1));
    assert!(again.position_error.unwrap() < 2e-3, "{again:?}");
    assert_eq!(plant.placed_parts().len(), 2);
}

#[test]
fn clearance_is_negative_on_a_pallet_hit_and_positive_past_it() {
    let part = PartParams::block();
    // The part starts 40 ms before the goal, 80 mm to its right, coming down; 15 ms before
    // the goal its lowest corner is about 4 mm below the goal's height (0.4 m).
    let goal_x = -0.1;
    let run = |bottom: f64| {
        let (mut params, goals) = cell(&part, &[goal_x]);
        // A 20 mm high block of pallet under the path, 25–40 mm right of the goal, its top at `bottom`.
        let (x0, x1) = (goal_x + 0.025, goal_x + 0.04);
        params.pallets[0].outline = vec![[x0, bottom - 0.02], [x1, bottom - 0.02], [x1, bottom], [x0, bottom]];
        let mut plant = Plant::new(&params).unwrap();
        launch(&mut plant, &part, goals[0], &arrival(), Some(1));
        land(&mut plant);
        plant.clearance()
    };
    let hit = run(0.42).expect("a clearance");
    let pass = run(0.37).expect("a clearance");
    eprintln!("clearance: hit {hit:.6} m, pass {pass:.6} m");
    assert!(
        hit <= 0.0 && hit > -2e-3,
        "hit {hit}: a contact, not an overlap at launch"
    );
    assert!(pass > 0.0 && pass < 0.05, "pass {pass}");
}

#[test]
fn validation_names_bad_outlines_and_pallet_fields() {
    let field = |p: &PlantParams| match p.validate() {
        Err(throwcell_plant::PlantError::InvalidParam { field, why, .. }) => (field, why),
        other => panic!("expected an invalid field, got {other:?}"),
    };
    let mut p = PlantParams {
        part: crate::h_part(),
        ..PlantParams::default()
    };
    p.validate().unwrap();
    p.part.outline[6] = [-0.05, 0.0]; // edges now cross
    let (f, why) = field(&p);
    assert!(f == "part.outline" && why.contains("intersects"), "{f}: {why}");
    p.part.outline.truncate(2);
    assert_eq!(field(&p).0, "part.outline");
    p.part = crate::t_part();
    p.part.outline[3][1] = f64::NAN;
    assert_eq!(field(&p).0, "part.outline[3]");
    p.part = crate::t_part();
    p.part.symmetry = 0;
    assert_eq!(field(&p).0, "part.symmetry");
    p.part = crate::t_part();
    p.part.length = 0.05;
    assert_eq!(field(&p).0, "part.length");

    let (mut p, _) = cell(&PartParams::block(), &[-0.1]);
    p.validate().unwrap();
    p.pallets[0].outline = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
    assert_eq!(field(&p).0, "pallets[0].outline");
    p.pallets[0].outline.clear();
    p.pallets[0].nests[0].floor_length = -1.0;
    assert_eq!(field(&p).0, "pallets[0].nests[0].floor_length");
    p.pallets[0].nests[0].floor_length = 0.1;
    p.pallets[0].nests[0].angle = 0.0;
    let (f, why) = field(&p);
    assert!(
        f == "pallets[0].nests[0].angle" && why.contains("no pocket holds"),
        "{f}: {why}"
    );

    // A goal tilted beyond what a pocket holds, modulo the block's symmetry (80° and 260°).
    for phi in [80f64, 260.0, -30.0] {
        let e = NestParams::seated(
            [0.0, 0.4, phi.to_radians()],
            &PartParams::block(),
            Presentation::Upright,
        );
        assert!(
            matches!(&e, Err(throwcell_plant::PlantError::InvalidParam { field, .. }) if field == "goal[2]"),
            "{phi}: {e:?}"
        );
    }
    // 200° is 20° for the block, not for the T.
    assert!(NestParams::seated(
        [0.0, 0.4, 200f64.to_radians()],
        &PartParams::block(),
        Presentation::Upright
    )
    .is_ok());
    assert!(NestParams::seated([0.0, 0.4, 200f64.to_radians()], &crate::t_part(), Presentation::Upright).is_err());
}

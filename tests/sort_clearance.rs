//! The sort scheduler's clearance check against the plant's own collision outcome.
//!
//! One pallet, the slab of the shipped layout's high pallet (`[[sort.pallets]]` id 1), is both
//! a body of the plant (rapier) and an obstacle of the check. The shipped part (the 60 × 30 mm
//! block) is launched free in the plant on two ballistic flights: one aimed through the slab,
//! one passing above it with a few cm to spare. The same flights sampled from eq (11)
//! (x = x0 + ẋ t, y = y0 + ẏ t − g t²/2, φ = φ0 + ω t) go through `throwcell_schedule::clearance`
//! with the shipped `[sort]` settings (samples, step, mouth, margin). The check must refuse
//! the flight that touches the pallet in the plant and accept the one that does not, and
//! agree with the plant on how close the passing one comes.

use throwcell_config::CellConfig;
use throwcell_plant::{Landing, PalletParams, PartParams, PartPose, PartVelocity, Plant, PlantParams, Presentation};
use throwcell_schedule::{clearance, Clearance, Obstacle, Owner, PoseAt};

/// A free launch: the part's centre of mass and φ at t = 0 and its velocity (ẋ, ẏ, ω).
#[derive(Debug, Clone, Copy)]
struct Launch {
    x: f64,
    y: f64,
    phi: f64,
    x_dot: f64,
    y_dot: f64,
    omega: f64,
}

impl Launch {
    /// The pose at `t` s after launch under gravity `g` (eq 11).
    fn at(&self, t: f64, g: f64) -> PoseAt {
        PoseAt {
            t,
            x: self.x + self.x_dot * t,
            y: self.y + self.y_dot * t - 0.5 * g * t * t,
            phi: self.phi + self.omega * t,
        }
    }
}

/// How long the analytic flights run, s: by then either one is well past the pallet.
const DURATION: f64 = 0.4;
/// How closely the plant's free flight follows eq (11) before it touches anything, m.
const FLIGHT_TOLERANCE: f64 = 5e-4;
/// How closely the check's least distance and the plant's agree on a passing flight, m.
const AGREEMENT: f64 = 3e-3;
/// How closely the check's first contact and the plant's touchdown agree in time, s.
const CONTACT_TIME_TOLERANCE: f64 = 2e-3;

/// What the plant saw of one flight.
#[derive(Debug)]
struct PlantFlight {
    /// Its least clearance to the pallet, m (≤ 0: contact).
    clearance: Option<f64>,
    /// When it first touched anything, s after launch.
    touchdown: Option<f64>,
    /// Its pose then.
    touchdown_pose: Option<PartPose>,
    landing: Option<Landing>,
    /// The largest distance of the plant's centre of mass (and of a corner turned by the
    /// φ difference) from eq (11)'s, from launch until touchdown, m.
    deviation: f64,
}

/// Launches `part` free in a cell whose only obstacle is the pallet `slab` (no nests), and
/// runs it until the part lands, at most 3 s.
fn fly_in_plant(slab: &[[f64; 2]], part: &PartParams, launch: &Launch) -> PlantFlight {
    let params = PlantParams {
        part: part.clone(),
        nests: Vec::new(),
        pallets: vec![PalletParams {
            outline: slab.to_vec(),
            nests: Vec::new(),
        }],
        ..PlantParams::default()
    };
    let g = params.gravity;
    let mut plant = Plant::new(&params).expect("a valid cell");
    let t0 = plant.time();
    plant
        .launch_free(
            part,
            Presentation::Upright,
            PartPose {
                x: launch.x,
                y: launch.y,
                phi: launch.phi,
            },
            PartVelocity {
                x_dot: launch.x_dot,
                y_dot: launch.y_dot,
                phi_dot: launch.omega,
            },
            None,
        )
        .expect("a valid launch");
    for _ in 0..3000 {
        plant.step(0.0);
        if plant.landing().is_some() {
            break;
        }
    }
    let touchdown = plant.touchdown_at();
    let reach = 0.5 * part.length.hypot(part.height);
    let deviation = plant
        .trajectory()
        .iter()
        .filter(|s| touchdown.is_none_or(|t| s.time <= t))
        .map(|s| {
            let p = launch.at(s.time - t0, g);
            (s.pose.x - p.x).hypot(s.pose.y - p.y) + reach * (s.pose.phi - p.phi).abs()
        })
        .fold(0.0, f64::max);
    PlantFlight {
        clearance: plant.clearance(),
        touchdown: touchdown.map(|t| t - t0),
        touchdown_pose: touchdown.and_then(|t| plant.true_state_at_time(t)).map(|s| s.pose),
        landing: plant.landing(),
        deviation,
    }
}

/// The scheduler's check of `launch`'s flight, sampled as the scheduler samples its flights,
/// against `obstacle`; the goal (whose mouth ends the check) is the flight's last pose.
fn check(config: &CellConfig, outline: &[[f64; 2]], obstacle: &Obstacle, launch: &Launch) -> Clearance {
    let n = config.sort.flight_samples.max(1);
    let flight: Vec<PoseAt> = (0..=n)
        .map(|i| launch.at(DURATION * i as f64 / n as f64, config.gravity))
        .collect();
    let end = flight[n];
    clearance(
        outline,
        &flight,
        std::slice::from_ref(obstacle),
        [end.x, end.y],
        &config.sort.settings().clearance,
    )
    .expect("a valid flight and obstacle")
}

#[test]
fn the_check_refuses_the_flight_that_hits_the_pallet_in_the_plant_and_agrees_on_the_one_that_passes() {
    let config = CellConfig::default();
    let pallet = &config.sort.pallets[0];
    let slab = pallet.slab();
    let obstacle = Obstacle {
        polygon: slab.clone(),
        owner: Owner::Pallet(pallet.id),
    };
    let outline = config
        .part
        .shape
        .outline_about_com()
        .expect("the shipped part's outline");
    let part = PartParams::block();
    assert_eq!(
        (part.length, part.height),
        (0.06, 0.03),
        "the plant's block is the shipped part"
    );
    let margin = config.sort.settings().margin;
    // The slab's top right corner, its highest point.
    let [right, top] = slab
        .iter()
        .copied()
        .max_by(|a, b| a[1].total_cmp(&b[1]))
        .expect("the slab has vertices");

    // Both start 25 cm right of the slab's right end, 1 cm above its top, moving left at
    // 2 m/s and spinning at 3 rad/s. The hitting one is aimed so that its centre of mass would
    // pass through the slab's centroid; the passing one rises faster and clears the slab's far
    // (left) end by about 2.5 cm.
    let base = Launch {
        x: right + 0.25,
        y: top + 0.01,
        phi: 0.2,
        x_dot: -2.0,
        y_dot: 0.0,
        omega: 3.0,
    };
    let k = slab.len() as f64;
    let centroid = [
        slab.iter().map(|v| v[0]).sum::<f64>() / k,
        slab.iter().map(|v| v[1]).sum::<f64>() / k,
    ];
    let t = (centroid[0] - base.x) / base.x_dot;
    let hitting = Launch {
        y_dot: (centroid[1] - base.y + 0.5 * config.gravity * t * t) / t,
        ..base
    };
    let through = hitting.at(t, config.gravity);
    assert!((through.x - centroid[0]).hypot(through.y - centroid[1]) < 1e-9);
    let passing = Launch { y_dot: 1.0, ..base };

    // The hitting flight: the check refuses it, and the plant's part touches the pallet at
    // the time and place where the check first finds contact.
    let c = check(&config, &outline, &obstacle, &hitting);
    assert!(
        c.distance <= 0.0 && c.distance < margin,
        "the check accepts a hit: {c:?}"
    );
    assert_eq!(c.obstacle, Some(Owner::Pallet(pallet.id)));
    let p = fly_in_plant(&slab, &part, &hitting);
    eprintln!("hitting: check {c:?}\n  plant {p:?}");
    assert!(
        p.deviation < FLIGHT_TOLERANCE,
        "the plant's flight is not eq (11): {p:?}"
    );
    let plant_gap = p.clearance.expect("the plant watched the flight");
    assert!(plant_gap <= 0.0, "the plant's part did not touch the pallet: {p:?}");
    let touchdown = p.touchdown.expect("the part touched something");
    assert!(
        (touchdown - c.at.t).abs() < CONTACT_TIME_TOLERANCE,
        "the plant touched at {touchdown} s, the check at {} s",
        c.at.t
    );
    let pose = p.touchdown_pose.expect("the pose at touchdown");
    assert!(
        (pose.x - c.at.x).hypot(pose.y - c.at.y) < 2.0 * CONTACT_TIME_TOLERANCE * hitting.x_dot.abs(),
        "the plant touched at {pose:?}, the check at {:?}",
        c.at
    );
    assert!(
        pose.x > slab.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min),
        "the part passed the pallet"
    );
    assert!(p.landing.is_some_and(|l| l.is_lost()), "no nest: {:?}", p.landing);

    // The passing flight: a few cm to spare; the check accepts it, the plant's part never
    // touches the pallet, and the two least distances agree.
    let c = check(&config, &outline, &obstacle, &passing);
    assert!(
        c.distance > margin && c.distance < 0.06,
        "not a pass by a few cm: {c:?}"
    );
    assert_eq!(c.obstacle, Some(Owner::Pallet(pallet.id)));
    let p = fly_in_plant(&slab, &part, &passing);
    eprintln!("passing: check {c:?}\n  plant {p:?}");
    assert!(
        p.deviation < FLIGHT_TOLERANCE,
        "the plant's flight is not eq (11): {p:?}"
    );
    let plant_gap = p.clearance.expect("the plant watched the flight");
    assert!(plant_gap > 0.0, "the plant's part touched the pallet: {p:?}");
    assert!(
        (plant_gap - c.distance).abs() < AGREEMENT,
        "check {} m, plant {plant_gap} m",
        c.distance
    );
    // It touched down only after passing the slab, beyond its left end.
    let left = slab.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min);
    let pose = p.touchdown_pose.expect("it came down somewhere");
    assert!(pose.x < left, "it touched down at {pose:?}, before passing the slab");
}

//! The learner against synthetic cells whose outcome responds to the virtual goal with known
//! slopes and a systematic residual, as the simulated cell does (about −3.4° in φ).

use super::*;

fn deg(d: f64) -> f64 {
    d.to_radians()
}

const GOAL: Goal = Goal {
    x: 0.0,
    y: 0.4,
    phi: 0.872_664_625_997_164_8, // 50°
    y_dot: 0.0,
};

/// z = z_d + S (ẑ − z_d) + bias, plus a small deterministic noise.
struct Cell {
    slope: [f64; 4],
    bias: [f64; 4],
    noise: f64,
    k: u64,
}

impl Cell {
    fn like_the_simulator(phi_slope: f64) -> Cell {
        Cell {
            slope: [1.0, 1.0, phi_slope, 1.0],
            bias: [0.75e-3, -0.3e-3, deg(-3.4), 0.0023],
            noise: 0.0,
            k: 0,
        }
    }

    fn throw(&mut self, zhat: &Goal) -> Measurement {
        self.k += 1;
        // A fixed pseudo-random sequence in [−1, 1].
        let n = ((self.k.wrapping_mul(2_654_435_761) % 2001) as f64 / 1000.0 - 1.0) * self.noise;
        let (g, v) = (to_array(&GOAL), to_array(zhat));
        let z: [f64; 4] = std::array::from_fn(|i| {
            g[i] + self.slope[i] * (v[i] - g[i]) + self.bias[i] + if i == 2 { deg(n) } else { 0.0 }
        });
        Measurement {
            z: from_array(z),
            samples: 300,
            residual_pos: 3e-4,
            residual_phi: deg(0.1),
        }
    }
}

/// Throws until converged or `trials` are done; the trial that converged.
fn learn(strategy: Strategy, cell: &mut Cell, trials: usize) -> Option<usize> {
    let settings = LearnSettings {
        strategy,
        ..LearnSettings::default()
    };
    let mut l = Learner::new(GOAL, settings);
    for trial in 1..=trials {
        match l.observe(&cell.throw(&l.virtual_goal()), &Unbounded) {
            Outcome::Converged { .. } => return Some(trial),
            Outcome::Step { virtual_goal, .. } => assert!(virtual_goal.phi.is_finite()),
            Outcome::NotLearned { skip } => panic!("{skip}"),
            Outcome::Diverged { .. } => return None,
        }
    }
    None
}

#[test]
fn the_paper_update_converges_on_a_cell_that_answers_one_to_one() {
    let mut cell = Cell::like_the_simulator(1.0);
    assert_eq!(learn(Strategy::PAPER, &mut cell, 10), Some(2));
}

#[test]
fn the_secant_needs_fewer_throws_than_the_paper_where_the_response_is_flat() {
    // φ answers the virtual goal with slope 0.45, as the simulated cell does on average.
    let paper = learn(Strategy::PAPER, &mut Cell::like_the_simulator(0.45), 20);
    let secant = learn(Strategy::Secant, &mut Cell::like_the_simulator(0.45), 20);
    // (1 − 0.45)^k · 3.4° < 0.1° needs k = 6 steps.
    assert_eq!(paper, Some(7));
    assert_eq!(secant, Some(3));
}

#[test]
fn the_secant_converges_through_measurement_noise() {
    let mut cell = Cell::like_the_simulator(0.45);
    cell.noise = 0.03; // ± 0.03°, the camera's orientation error
    let trial = learn(Strategy::Secant, &mut cell, 10).expect("converges");
    assert!(trial <= 5, "converged at trial {trial}");
}

#[test]
fn a_poor_fit_is_not_learned_from() {
    let mut l = Learner::new(GOAL, LearnSettings::default());
    let mut cell = Cell::like_the_simulator(1.0);
    let good = cell.throw(&GOAL);
    let few = Measurement { samples: 12, ..good };
    assert_eq!(
        l.observe(&few, &Unbounded),
        Outcome::NotLearned {
            skip: Skip::TooFewSamples { samples: 12, min: 50 }
        }
    );
    let noisy = Measurement {
        residual_pos: 5e-3,
        ..good
    };
    assert!(matches!(
        l.observe(&noisy, &Unbounded),
        Outcome::NotLearned {
            skip: Skip::PoorFit { .. }
        }
    ));
    let nan = Measurement {
        residual_phi: f64::NAN,
        ..good
    };
    assert!(matches!(l.observe(&nan, &Unbounded), Outcome::NotLearned { .. }));
    let lost = Measurement {
        z: Goal { x: f64::NAN, ..good.z },
        ..good
    };
    assert_eq!(
        l.observe(&lost, &Unbounded),
        Outcome::NotLearned { skip: Skip::NotFinite }
    );
    assert_eq!(l.virtual_goal(), GOAL, "nothing was learned");
    assert!(matches!(l.observe(&good, &Unbounded), Outcome::Step { .. }));
}

#[test]
fn a_long_step_is_shortened_along_its_direction() {
    let mut l = Learner::new(GOAL, LearnSettings::default());
    let far = Measurement {
        z: Goal {
            phi: GOAL.phi - deg(40.0),
            y: GOAL.y - 0.01,
            ..GOAL
        },
        samples: 300,
        residual_pos: 1e-4,
        residual_phi: 1e-3,
    };
    let Outcome::Step { virtual_goal, cut, .. } = l.observe(&far, &Unbounded) else {
        panic!("a step")
    };
    assert!(cut);
    assert!((virtual_goal.phi - GOAL.phi - deg(10.0)).abs() < 1e-12);
    assert!((virtual_goal.y - GOAL.y - 0.01 / 4.0).abs() < 1e-12, "same direction");
}

/// Orientations up to 52° only.
struct Band;

impl Reach for Band {
    fn pull_back(&self, z: &Goal) -> Goal {
        Goal {
            phi: z.phi.min(deg(52.0)),
            ..*z
        }
    }
}

#[test]
fn a_virtual_goal_out_of_reach_is_pulled_back() {
    let mut l = Learner::new(GOAL, LearnSettings::default());
    let mut cell = Cell::like_the_simulator(0.45);
    cell.bias[2] = deg(-6.0);
    let Outcome::Step {
        virtual_goal,
        pulled_back,
        ..
    } = l.observe(&cell.throw(&GOAL), &Band)
    else {
        panic!("a step")
    };
    assert!(pulled_back);
    assert_eq!(virtual_goal.phi, deg(52.0));
}

#[test]
fn a_flat_response_keeps_every_step_bounded() {
    // Near the top of the spin curve φ hardly moves with the command.
    let mut cell = Cell::like_the_simulator(0.01);
    let settings = LearnSettings::default();
    let mut l = Learner::new(GOAL, settings);
    for _ in 0..10 {
        let before = l.virtual_goal();
        if let Outcome::Step { virtual_goal, .. } = l.observe(&cell.throw(&before), &Unbounded) {
            assert!((virtual_goal.phi - before.phi).abs() <= settings.max_step.phi + 1e-12);
            assert!(virtual_goal.phi.is_finite());
        }
    }
    assert!(l.slope()[2] >= settings.slope_range.0);
}

#[test]
fn a_refused_plan_halves_the_step_then_gives_it_up() {
    let mut l = Learner::new(GOAL, LearnSettings::default());
    let mut cell = Cell::like_the_simulator(1.0);
    let Outcome::Step { virtual_goal, .. } = l.observe(&cell.throw(&GOAL), &Unbounded) else {
        panic!("a step")
    };
    let step = virtual_goal.phi - GOAL.phi;
    let half = l.plan_refused();
    assert!((half.phi - GOAL.phi - step / 2.0).abs() < 1e-12);
    for _ in 0..20 {
        l.plan_refused();
    }
    assert_eq!(l.virtual_goal(), GOAL, "back where the last plan was made");
}

#[test]
fn a_resumed_learner_starts_where_it_stopped() {
    let mut cell = Cell::like_the_simulator(0.45);
    let mut first = Learner::new(GOAL, LearnSettings::default());
    for _ in 0..3 {
        let m = cell.throw(&first.virtual_goal());
        first.observe(&m, &Unbounded);
    }
    let mut again = Learner::resume(GOAL, first.virtual_goal(), first.slope(), LearnSettings::default());
    let m = cell.throw(&again.virtual_goal());
    assert!(matches!(again.observe(&m, &Unbounded), Outcome::Converged { .. }));
    let broken = Learner::resume(GOAL, GOAL, [f64::NAN, 0.0, 1e9, 1.0], LearnSettings::default());
    assert_eq!(broken.slope(), [1.0, 0.1, 3.0, 1.0]);
}

#[test]
fn strategies_are_named() {
    for s in [Strategy::PAPER, Strategy::Secant] {
        assert_eq!(Strategy::from_name(s.name()), Some(s));
    }
    assert_eq!(Strategy::from_name("newton"), None);
}

/// A linear cell with a full Jacobian J: z = z_d + J (ẑ − z_d) + bias, over (x, y, φ, ẏ).
struct Linear {
    j: [[f64; 4]; 4],
    bias: [f64; 4],
}

impl Linear {
    fn throw(&self, zhat: &Goal) -> Measurement {
        let (g, v) = (to_array(&GOAL), to_array(zhat));
        let z: [f64; 4] =
            std::array::from_fn(|i| g[i] + (0..4).map(|k| self.j[i][k] * (v[k] - g[k])).sum::<f64>() + self.bias[i]);
        Measurement {
            z: from_array(z),
            samples: 300,
            residual_pos: 3e-4,
            residual_phi: deg(0.6),
        }
    }
}

/// Throws at `cell` until converged, diverged or `trials` are done.
fn run_linear(strategy: Strategy, cell: &Linear, trials: usize) -> (Option<usize>, Outcome, Learner) {
    let mut l = Learner::new(
        GOAL,
        LearnSettings {
            strategy,
            ..LearnSettings::default()
        },
    );
    let mut last = None;
    for trial in 1..=trials {
        let o = l.observe(&cell.throw(&l.virtual_goal()), &Unbounded);
        match o {
            Outcome::Converged { .. } => return (Some(trial), o, l),
            Outcome::Diverged { .. } => return (None, o, l),
            _ => last = Some(o),
        }
    }
    (None, last.expect("a throw"), l)
}

#[test]
fn a_coupled_linear_cell_with_a_known_jacobian_is_learned() {
    // φ also answers ẏ, and y answers x: the diagonal secant still converges where the
    // diagonal dominates.
    let cell = Linear {
        j: [
            [0.9, 0.0, 0.0, 0.0],
            [0.1, 1.1, 0.0, 0.0],
            [0.0, 0.0, 0.45, 0.05],
            [0.0, 0.0, 0.0, 0.8],
        ],
        bias: [1e-3, -1.5e-3, deg(-3.4), 0.02],
    };
    let (secant, _, _) = run_linear(Strategy::Secant, &cell, 10);
    let (paper, _, _) = run_linear(Strategy::PAPER, &cell, 10);
    let secant = secant.expect("the secant converges");
    assert!(secant <= 5, "secant took {secant} throws");
    assert!(paper.is_none_or(|p| p >= secant), "paper {paper:?} vs secant {secant}");
}

#[test]
fn a_biased_cell_that_answers_one_to_one_is_learned_in_two_throws_by_both() {
    let cell = Linear {
        j: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
        bias: [2e-3, 1e-3, deg(5.0), -0.05],
    };
    assert_eq!(run_linear(Strategy::PAPER, &cell, 10).0, Some(2));
    assert_eq!(run_linear(Strategy::Secant, &cell, 10).0, Some(2));
}

#[test]
fn a_response_with_a_negative_slope_is_learned_by_the_secant_and_stops_the_paper() {
    // Past the top of the spin curve φ falls as the command rises: J_φφ < 0.
    let cell = Linear {
        j: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, -0.5, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
        bias: [0.0, 0.0, deg(-3.4), 0.0],
    };
    // The paper's K = I steps the wrong way: the error grows and the loop stops itself,
    // every step inside the step limit.
    let (paper, o, l) = run_linear(Strategy::PAPER, &cell, 20);
    assert_eq!(paper, None);
    assert!(matches!(o, Outcome::Diverged { .. }), "{o:?}");
    assert!((l.virtual_goal().phi - GOAL.phi).abs() < 4.0 * deg(10.0));
    // The secant reads the negative slope off its first step and turns round.
    let (secant, _, l) = run_linear(Strategy::Secant, &cell, 10);
    assert!(secant.is_some_and(|n| n <= 5), "{secant:?}");
    assert!(l.slope()[2] < 0.0);
}

#[test]
fn a_throw_far_off_its_goal_is_not_learned_from() {
    let mut l = Learner::new(GOAL, LearnSettings::default());
    let wild = Measurement {
        z: Goal {
            phi: GOAL.phi + deg(120.0),
            ..GOAL
        },
        samples: 300,
        residual_pos: 3e-4,
        residual_phi: deg(0.6),
    };
    assert!(matches!(
        l.observe(&wild, &Unbounded),
        Outcome::NotLearned {
            skip: Skip::Implausible { .. }
        }
    ));
    assert_eq!(l.virtual_goal(), GOAL, "the virtual goal stays");
}

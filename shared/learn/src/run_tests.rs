use super::*;
use crate::{Memory, SameGoal, Sample, Source};

use crate::Planned;

const GOAL: Goal = Goal {
    x: 0.0,
    y: 0.4,
    phi: 0.872_664_625_997_164_8, // 50°
    y_dot: 0.0,
};

/// A release state [θ, θ̇_t, r, t_f].
const RELEASE: [f64; 4] = [0.24, 10.95, 0.25, 0.26];

fn run(trials: u32) -> LearnRun {
    let start = Memory::default().start("block", &GOAL, &SameGoal::default());
    assert_eq!(start.source, Source::Fresh);
    LearnRun::new("block", GOAL, LearnSettings::default(), trials, &start, 0)
}

/// The simulated cell's answer: 3.4° short in φ, half of any correction.
fn throw(zhat: &Goal) -> Measurement {
    Measurement {
        z: Goal {
            phi: GOAL.phi + 0.45 * (zhat.phi - GOAL.phi) - 3.4f64.to_radians(),
            ..*zhat
        },
        samples: 300,
        residual_pos: 3e-4,
        residual_phi: 1e-3,
    }
}

#[test]
fn each_trial_aims_from_the_last_until_the_measured_error_meets_the_threshold() {
    let mut r = run(10);
    let mut part = 0;
    let trial = loop {
        part += 1;
        let (trial, zhat) = r.assign(part).expect("a trial");
        assert!(r.assign(part + 1).is_none(), "no second part while a trial is out");
        assert_eq!(r.planned(part, RELEASE), Some(Planned::Throw));
        match r.measured(part, Some(&throw(&zhat))) {
            Some(Outcome::Converged { .. }) => break trial,
            Some(Outcome::Step { .. }) => {}
            other => panic!("{other:?}"),
        }
        assert!(part < 10);
    };
    assert_eq!(r.progress(), &Progress::Converged { trial });
    assert!(trial <= 5, "converged at trial {trial}");
    assert!(r.done());
    assert!(r.assign(part + 1).is_none(), "no trial after convergence");
    let learned = r.learned();
    assert!(learned.converged);
    assert_eq!(learned.throws, trial);
}

#[test]
fn an_unmeasured_throw_is_not_learned_from_and_the_trials_run_out() {
    let mut r = run(2);
    for part in 1..=2 {
        let (_, zhat) = r.assign(part).unwrap();
        assert_eq!(zhat, GOAL, "nothing learned, the virtual goal stays");
        r.planned(part, RELEASE);
        assert_eq!(r.measured(part, None), None);
    }
    assert_eq!(r.progress(), &Progress::Exhausted);
    assert!(r.done());
    assert_eq!(r.learned().throws, 0);
    assert!(r.assign(3).is_none());
    assert_eq!(r.measured(1, None), None, "a trial ends once");
}

#[test]
fn a_goal_out_of_reach_ends_the_run_at_once_with_the_band() {
    let mut r = run(10);
    r.assign(1).unwrap();
    let band = vec![PhiInterval { min: 0.1, max: 0.5 }];
    assert_eq!(
        r.refused(1, Refused::Orientation(band.clone())),
        Some(Replan::OutOfReach(band.clone()))
    );
    assert_eq!(r.progress(), &Progress::OutOfReach(band));
    assert!(r.done());
    assert!(r.assign(2).is_none());
}

#[test]
fn a_virtual_goal_outside_the_band_is_pulled_back_into_it() {
    let mut r = run(10);
    let (_, zhat) = r.assign(1).unwrap();
    r.planned(1, RELEASE);
    r.measured(1, Some(&throw(&zhat)));
    let (_, zhat) = r.assign(2).unwrap();
    assert!(zhat.phi > GOAL.phi);
    let top = GOAL.phi + 0.02;
    let band = vec![PhiInterval { min: 0.0, max: top }];
    let Some(Replan::Again(next)) = r.refused(2, Refused::Orientation(band)) else {
        panic!("replanned")
    };
    assert!(
        next.phi < top && next.phi > top - 0.01,
        "{} inside the band's top",
        next.phi
    );
    assert_eq!(r.assign(2), Some((2, next)), "the part keeps its trial and new goal");
}

#[test]
fn a_refused_step_is_halved_then_the_goal_itself_is_tried() {
    let mut r = run(10);
    let (_, zhat) = r.assign(1).unwrap();
    r.planned(1, RELEASE);
    r.measured(1, Some(&throw(&zhat)));
    let (_, stepped) = r.assign(2).unwrap();
    let mut requested = stepped;
    let mut plans = 0;
    loop {
        plans += 1;
        match r.refused(2, Refused::Other) {
            Some(Replan::Again(g)) => {
                assert!((g.phi - GOAL.phi).abs() < (requested.phi - GOAL.phi).abs() + 1e-12);
                requested = g;
            }
            Some(Replan::OutOfReach(_)) => break,
            None => panic!("a trial in planning"),
        }
        assert!(plans < 6);
    }
    assert_eq!(requested, GOAL, "the last plan tried was the goal itself");
}

#[test]
fn a_new_goal_is_planned_for_itself_first_then_aimed_with_the_transferred_correction() {
    // What an earlier run learned at a nearby goal: a throw at 7° more φ̂ landed on it, with a
    // plan whose release state was RELEASE.
    let mut learned = run(10);
    let (_, zhat) = learned.assign(1).unwrap();
    learned.planned(1, RELEASE);
    learned.measured(1, Some(&throw(&zhat)));
    assert_eq!(learned.take_samples().len(), 1, "the throw is a sample");
    assert!(learned.take_samples().is_empty(), "taken once");
    let mut memory = Memory::default();
    let near = Goal {
        phi: GOAL.phi + 0.01,
        ..GOAL
    };
    let seven = 7f64.to_radians();
    memory.record(Sample::new(
        "block",
        RELEASE,
        &Goal {
            phi: near.phi + seven,
            ..near
        },
        &near,
    ));

    let start = memory.start("block", &GOAL, &SameGoal::default());
    let mut r = LearnRun::new("block", GOAL, LearnSettings::default(), 10, &start, 0)
        .with_transfer(memory.transfer("block").unwrap());
    assert_eq!(r.assign(1), Some((1, GOAL)), "the goal's own plan first");
    assert!(r.preview(1), "a preview, not to be thrown");
    let Some(Planned::Again(zhat)) = r.planned(1, RELEASE) else {
        panic!("planned again")
    };
    assert!((zhat.phi - GOAL.phi - seven).abs() < 1e-9, "{}", zhat.phi);
    assert_eq!(r.source(), Source::Transferred { throws: 1 });
    assert!(r.preview(1), "looked up again at the transferred plan's release");
    // One throw gives the same correction everywhere: the virtual goal does not move, and its
    // plan is asked for again to be thrown (a preview is never thrown).
    let thrown = [0.3, 11.0, 0.25, 0.26];
    assert_eq!(r.planned(1, thrown), Some(Planned::Again(zhat)));
    assert!(!r.preview(1));
    assert_eq!(r.planned(1, thrown), Some(Planned::Throw));
    r.measured(1, Some(&throw(&zhat)));
    let s = r.take_samples();
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].release, thrown, "the sample has the thrown plan's release state");
    assert!((s[0].virtual_goal[2] - zhat.phi).abs() < 1e-12);
}

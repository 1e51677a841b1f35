//! The kinds of part the sorter plans for, each as it may lie on the arm (a presentation).

use throwcell_model::{Cell, FlightModel, Lying};

/// One kind of part lying one way on the arm (a presentation), as the sorter plans for it:
/// the cell throwing it and the flight model of each braking the planner may use, in the
/// order it tries them.
pub struct Presented<'a> {
    pub name: String,
    /// Its kind and presentation (the conveyor's numbers), and the presentation's turn, rad.
    pub lying: Lying,
    pub turn: f64,
    pub cell: &'a Cell,
    /// (deceleration rad/s², flight model) of each braking, in the planner's order.
    pub brakings: Vec<(f64, &'a dyn FlightModel)>,
    pub symmetry: u32,
    /// Its outline about its centre of mass as it lies.
    pub outline: Vec<[f64; 2]>,
}

/// A presentation with what it shares with the presentations before it.
pub(crate) struct Kind<'a> {
    pub(crate) presented: Presented<'a>,
    /// The first presentation of its kind lying the same shape (turned round onto a face its
    /// symmetry makes the same, or turned over if it is mirror-symmetric): the throws are the
    /// same, so it learns with it.
    learns_with: u32,
    /// The index among the kinds of that presentation: its landing curves are this one's.
    pub(crate) traced_as: usize,
}

impl<'a> Kind<'a> {
    /// The presentations, each grouped with the first of its kind lying the same shape.
    pub(crate) fn group(presented: Vec<Presented<'a>>) -> Vec<Kind<'a>> {
        let mut kinds: Vec<Kind<'a>> = Vec::new();
        for presented in presented {
            let mut k = Kind {
                learns_with: presented.lying.presentation,
                traced_as: kinds.len(),
                presented,
            };
            if let Some((i, first)) = (kinds.iter().enumerate())
                .find(|(_, o)| o.presented.lying.kind == k.presented.lying.kind && o.same_shape(&k))
            {
                k.learns_with = first.presented.lying.presentation;
                k.traced_as = i;
            }
            kinds.push(k);
        }
        kinds
    }

    /// The braking (rad/s²) whose flight model `model` is.
    pub(crate) fn braking_of(&self, model: &dyn FlightModel) -> Option<f64> {
        (self.presented.brakings.iter())
            .find(|(_, m)| std::ptr::addr_eq(*m, model))
            .map(|(b, _)| *b)
    }

    /// Is its outline `other`'s, as a set of vertices?
    fn same_shape(&self, other: &Kind) -> bool {
        let near = |p: &[f64; 2], q: &[f64; 2]| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9;
        let (a, b) = (&self.presented.outline, &other.presented.outline);
        a.len() == b.len() && a.iter().all(|p| b.iter().any(|q| near(p, q)))
    }

    /// What it learns under: a kind lying another way flies otherwise.
    pub(crate) fn learned_as(&self) -> String {
        match self.learns_with {
            0 => self.presented.name.clone(),
            p => format!("{}@{p}", self.presented.name),
        }
    }
}

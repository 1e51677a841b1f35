//! The launcher's typed choices: the scenario, the learning strategy, the faults to inject.

use clap::ValueEnum;

/// The scenario a run follows (`--scenario`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum Scenario {
    /// Repeats one planned throw.
    #[default]
    Throw,
    /// Throws at a virtual goal that learns from each throw's measured error.
    Learn,
    /// Throws the conveyor's parts into the nests of `[sort]`'s pallets.
    Sort,
    /// Throws them onto the stack of `[assemble]`.
    Assemble,
}

impl Scenario {
    /// Its name, as `--scenario` takes it and `summary.json` writes it.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Throw => "throw",
            Scenario::Learn => "learn",
            Scenario::Sort => "sort",
            Scenario::Assemble => "assemble",
        }
    }

    pub fn learning(self) -> bool {
        self == Scenario::Learn
    }

    /// Whether it puts parts into a layout's nests: the sort scenario or the assemble one.
    pub fn sorting(self) -> bool {
        matches!(self, Scenario::Sort | Scenario::Assemble)
    }

    pub fn assembling(self) -> bool {
        self == Scenario::Assemble
    }

    /// The flag that gives the scheduler and the simulator the run's layout, if it has one.
    pub fn layout_flag(self) -> Option<&'static str> {
        match self {
            Scenario::Sort => Some("--sort"),
            Scenario::Assemble => Some("--assemble"),
            Scenario::Throw | Scenario::Learn => None,
        }
    }
}

/// The learning strategy of `learn` (`--strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Strategy {
    /// The paper's update with K = I.
    Paper,
    /// The secant update.
    Secant,
}

impl Strategy {
    /// Its name, as the scheduler's `--strategy` and the config's `[learn] strategy` spell it.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Paper => "paper",
            Strategy::Secant => "secant",
        }
    }
}

/// The faults to inject (`--chaos`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Chaos {
    /// SIGKILLs each control process once, in a seeded order, spread over the run's throws.
    KillEachOnce,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_what_clap_takes() {
        for s in Scenario::value_variants() {
            assert_eq!(
                s.to_possible_value().map(|v| v.get_name().to_owned()).as_deref(),
                Some(s.name())
            );
        }
        for s in Strategy::value_variants() {
            assert_eq!(
                s.to_possible_value().map(|v| v.get_name().to_owned()).as_deref(),
                Some(s.name())
            );
        }
        assert_eq!(
            Chaos::KillEachOnce
                .to_possible_value()
                .map(|v| v.get_name().to_owned())
                .as_deref(),
            Some("kill-each-once")
        );
        assert!(Scenario::Assemble.sorting() && Scenario::Assemble.assembling());
        assert_eq!(Scenario::Learn.layout_flag(), None);
    }
}

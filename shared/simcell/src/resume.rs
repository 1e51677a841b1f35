//! A sort resumed from its journal after the whole cell stopped: where the world stood. The
//! parts already brought are not brought again, the nests thrown at since their pallet was
//! last replaced stay taken, and the parts that were under way when the cell stopped are taken
//! off the line (their throw, if it had begun, is not followed).

use std::collections::BTreeSet;
use throwcell_config::CellConfig;
use throwcell_schedule::{parse_journal, NestState, SortRun};

/// What the journal says of the world.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Resumed {
    /// The parts brought so far (ids 1..=arrived).
    pub arrived: u64,
    /// Those without an end.
    pub under_way: Vec<u64>,
    /// Nests that hold a part, or may: thrown at (or given up) since their pallet was replaced.
    pub taken: BTreeSet<u32>,
}

/// Why a journal cannot be resumed from.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    #[error(transparent)]
    Journal(#[from] throwcell_schedule::JournalError),
    #[error(transparent)]
    Layout(#[from] throwcell_config::ConfigError),
    #[error(transparent)]
    Replay(#[from] throwcell_schedule::SortError),
}

impl Resumed {
    /// Where the sort of `config` whose journal is `text` stood.
    pub fn from_journal(config: &CellConfig, text: &str) -> Result<Resumed, ResumeError> {
        let events = parse_journal(text)?;
        let layout = config.layout()?;
        let run = SortRun::replay(layout, config.sort.settings(), &events)?;
        let arrived = events.iter().filter_map(|e| e.part()).max().unwrap_or(0);
        let under_way = run.under_way();
        let taken = (run.layout().nests())
            .filter(|n| matches!(run.nest_state(n.id), Some(NestState::Filled(_) | NestState::Blocked(_))))
            .map(|n| n.id)
            .collect();
        Ok(Resumed {
            arrived,
            under_way,
            taken,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_journal_gives_the_parts_brought_those_under_way_and_the_nests_taken() {
        let config = CellConfig::default();
        let nests: Vec<u32> = config.layout().unwrap().nests().map(|n| n.id).collect();
        let goal = r#"{"x":0.0,"y":0.4,"phi":0.0,"y_dot":0.0}"#;
        let kind = &config.layout().unwrap().nests().next().unwrap().kind.clone();
        let lines = [
            format!(r#"{{"event":"arrived","part":1,"kind":"{kind}","presentation":0.0}}"#),
            format!(r#"{{"event":"assigned","part":1,"nest":{},"goal":{goal}}}"#, nests[0]),
            format!(r#"{{"event":"planned","part":1,"goal":{goal},"clearance":null}}"#),
            r#"{"event":"thrown","part":1}"#.to_string(),
            format!(
                r#"{{"event":"placed","part":1,"nest":{},"pose":[0.0,0.4,0.0]}}"#,
                nests[0]
            ),
            format!(r#"{{"event":"arrived","part":2,"kind":"{kind}","presentation":0.0}}"#),
        ];
        let r = Resumed::from_journal(&config, &(lines.join("\n") + "\n")).unwrap();
        assert_eq!(r.arrived, 2);
        assert_eq!(r.under_way, vec![2]);
        assert_eq!(r.taken, BTreeSet::from([nests[0]]));
        assert!(Resumed::from_journal(&config, "{").is_err());
    }
}

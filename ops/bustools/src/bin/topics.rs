//! `throwcell-topics`: the cell's topics with their sample type, delivery, publishers and
//! subscribers (node name and process id), as `ros2 topic list -v` shows them; with `--python`
//! the Python module of the bus, with `--layout` the sample types' fields as JSON.

use clap::Parser;
use std::process::ExitCode;
use throwcell_bus::registry::{visit_topic, TopicVisitor, TOPIC_NAMES};
use throwcell_bus::{Bus, Delivery, PortOwner, RawSample, TopicPeers};
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-topics",
    version,
    about = "Lists the topics of a running cell with their ports"
)]
struct Args {
    /// One JSON object per topic and line.
    #[arg(long)]
    json: bool,
    /// Print the Python module `ops/python/throwcell_bus.py` (the topics' ctypes structures and
    /// onlookers) instead; no cell is joined.
    #[arg(long, conflicts_with_all = ["json", "layout"])]
    python: bool,
    /// Print every sample type's size and fields (name, offset, size) as JSON instead; no cell
    /// is joined.
    #[arg(long, conflicts_with = "json")]
    layout: bool,
    #[command(flatten)]
    at: throwcell_rundir::CellArgs,
}

struct Row {
    topic: &'static str,
    type_name: &'static str,
    size: usize,
    delivery: &'static str,
    peers: Option<TopicPeers>,
}

struct Look<'a> {
    bus: &'a Bus,
    topic: &'static str,
}

impl TopicVisitor for Look<'_> {
    type Output = Result<Row, String>;
    fn visit<T: RawSample + serde::Serialize>(self) -> Result<Row, String> {
        Ok(Row {
            topic: self.topic,
            type_name: T::type_name_on_bus(),
            size: size_of::<T>(),
            delivery: match T::DELIVERY {
                Delivery::Lossless => "lossless",
                Delivery::LatestWins => "newest-wins",
            },
            peers: self.bus.peers::<T>().map_err(|e| e.to_string())?,
        })
    }
}

fn owners(list: &[PortOwner]) -> String {
    match list.is_empty() {
        true => "-".into(),
        false => list
            .iter()
            .map(|o| format!("{}({})", if o.node.is_empty() { "?" } else { &o.node }, o.pid))
            .collect::<Vec<_>>()
            .join(" "),
    }
}

fn main() -> ExitCode {
    main_of("throwcell-topics", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    if args.python {
        print!("{}", throwcell_bustools::python::module());
        return Ok(());
    }
    if args.layout {
        println!("{}", throwcell_bustools::python::layout_json());
        return Ok(());
    }
    let cell = args.at.cell().map_err(Exit::bad_input)?;
    let bus = Bus::open(&cell, "topics").map_err(Exit::failed)?;
    let mut rows = Vec::new();
    for &topic in TOPIC_NAMES {
        match visit_topic(topic, Look { bus: &bus, topic }) {
            Ok(Ok(row)) => rows.push(row),
            Ok(Err(e)) => eprintln!("throwcell-topics: {topic}: {e}"),
            Err(e) => eprintln!("throwcell-topics: {e}"),
        }
    }
    if args.json {
        for r in &rows {
            let list = |l: &[PortOwner]| {
                l.iter()
                    .map(|o| serde_json::json!({"node": o.node, "pid": o.pid}))
                    .collect::<Vec<_>>()
            };
            let line = serde_json::json!({
                "topic": r.topic, "type": r.type_name, "size": r.size, "delivery": r.delivery,
                "open": r.peers.is_some(),
                "publishers": r.peers.as_ref().map(|p| list(&p.publishers)).unwrap_or_default(),
                "subscribers": r.peers.as_ref().map(|p| list(&p.subscribers)).unwrap_or_default(),
            });
            println!("{line}");
        }
    } else {
        println!("cell {cell}");
        println!(
            "{:<16} {:<26} {:>5} {:<11} {:<28} SUBSCRIBERS",
            "TOPIC", "TYPE", "BYTES", "DELIVERY", "PUBLISHERS"
        );
        for r in &rows {
            let (publishers, subscribers) = match &r.peers {
                Some(p) => (owners(&p.publishers), owners(&p.subscribers)),
                None => ("(not open)".into(), "".into()),
            };
            println!(
                "{:<16} {:<26} {:>5} {:<11} {:<28} {subscribers}",
                r.topic, r.type_name, r.size, r.delivery, publishers
            );
        }
    }
    Ok(())
}

//! The Python module `ops/python/throwcell_bus.py`, written from the bus's own description of its
//! sample types ([`throwcell_bus::layout`]): a ctypes structure per type, an `IntEnum` per wire
//! enum, the topics with their service settings, then the module's hand-written part
//! (`cell.py`: joining a cell and its onlookers). `throwcell-topics --python` prints it;
//! `throwcell-topics --layout` prints the layout as JSON, which the module's Python test checks
//! ctypes' offsets and sizes against.

use std::fmt::Write;

use throwcell_bus::layout::{Codes, FieldType, StructLayout};
use throwcell_bus::registry::{visit_topic, TopicVisitor, TOPIC_NAMES};
use throwcell_bus::{Delivery, RawSample};

/// The module's hand-written part, appended as it is.
const CELL_PY: &str = include_str!("cell.py");
/// Longest line of a comment the module carries over from a doc comment.
const COMMENT_WIDTH: usize = 100;

/// A topic and its sample type, as the registry lists them.
struct TopicType {
    name: &'static str,
    type_name: &'static str,
    layout: StructLayout,
    delivery: Delivery,
    max_publishers: usize,
}

struct Describe;
impl TopicVisitor for Describe {
    type Output = TopicType;
    fn visit<T: RawSample + serde::Serialize>(self) -> TopicType {
        TopicType {
            name: T::NAME,
            type_name: T::type_name_on_bus(),
            layout: T::LAYOUT,
            delivery: T::DELIVERY,
            max_publishers: T::MAX_PUBLISHERS,
        }
    }
}

/// Every topic, in the registry's order.
fn topics() -> Vec<TopicType> {
    TOPIC_NAMES
        .iter()
        .filter_map(|name| visit_topic(name, Describe).ok())
        .collect()
}

/// Every structure the topics use, each once, nested ones before the structures that hold them.
fn structures(topics: &[TopicType]) -> Vec<StructLayout> {
    fn add(layout: &StructLayout, out: &mut Vec<StructLayout>) {
        for f in layout.fields {
            let mut ty = f.ty;
            while let FieldType::Array(of, _) = ty {
                ty = *of;
            }
            if let FieldType::Struct(inner) = ty {
                add(inner, out);
            }
        }
        if !out.iter().any(|s| s.name == layout.name) {
            out.push(*layout);
        }
    }
    let mut out = Vec::new();
    for t in topics {
        add(&t.layout, &mut out);
    }
    out
}

/// Every wire enum a field carries, each once, in the order the fields name them.
fn enums(structures: &[StructLayout]) -> Vec<&'static Codes> {
    let mut out: Vec<&'static Codes> = Vec::new();
    for code in structures.iter().flat_map(|s| s.fields).filter_map(|f| f.code) {
        if !out.iter().any(|c| c.name == code.name) {
            out.push(code);
        }
    }
    out
}

/// The ctypes expression of a field type.
fn ctype(ty: &FieldType) -> String {
    match ty {
        FieldType::U8 => "ctypes.c_uint8".into(),
        FieldType::U32 => "ctypes.c_uint32".into(),
        FieldType::I32 => "ctypes.c_int32".into(),
        FieldType::U64 => "ctypes.c_uint64".into(),
        FieldType::F64 => "ctypes.c_double".into(),
        FieldType::Array(of, len) => format!("({} * {len})", ctype(of)),
        FieldType::Struct(s) => s.name.into(),
    }
}

/// `text` as comment lines of at most [`COMMENT_WIDTH`] characters, indented by `indent`.
fn comment(out: &mut String, indent: &str, text: &str) {
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && indent.len() + 2 + line.chars().count() + 1 + word.chars().count() > COMMENT_WIDTH {
            let _ = writeln!(out, "{indent}# {line}");
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        let _ = writeln!(out, "{indent}# {line}");
    }
}

/// An `IntEnum` by its functional form, which takes the Rust names as they are (`None` too).
fn write_enum(out: &mut String, codes: &Codes) {
    let _ = writeln!(out, "{0} = enum.IntEnum(\"{0}\", [", codes.name);
    for (code, name) in codes.names.iter().enumerate() {
        let _ = writeln!(out, "    (\"{name}\", {code}),");
    }
    let _ = writeln!(out, "])");
}

fn write_structure(out: &mut String, s: &StructLayout, topic: Option<&TopicType>) {
    let _ = writeln!(out, "\n\nclass {}(ctypes.Structure):", s.name);
    match topic {
        Some(t) => {
            let _ = writeln!(out, "    \"\"\"`{}`: {} bytes.\"\"\"\n", t.name, s.size);
        }
        None => {
            let _ = writeln!(out, "    \"\"\"{} bytes.\"\"\"\n", s.size);
        }
    }
    let _ = writeln!(out, "    _fields_ = [");
    for f in s.fields {
        comment(out, "        ", f.doc);
        let _ = writeln!(out, "        (\"{}\", {}),", f.name, ctype(&f.ty));
    }
    let _ = writeln!(out, "    ]");
    let codes: Vec<String> = s
        .fields
        .iter()
        .filter_map(|f| Some(format!("\"{}\": {}", f.name, f.code?.name)))
        .collect();
    let _ = writeln!(out, "    # The fields that carry a wire enum's code.");
    let _ = writeln!(out, "    CODES = {{{}}}", codes.join(", "));
    if let Some(t) = topic {
        let _ = writeln!(out, "    TOPIC = \"{}\"", t.name);
        let _ = writeln!(out, "\n    @staticmethod\n    def type_name():");
        let _ = writeln!(out, "        return \"{}\"", t.type_name);
    }
}

/// The bus's settings the module joins a cell with, as `throwcell_bus` defines them.
fn write_settings(out: &mut String) {
    let settings: [(&str, String, &str); 7] = [
        (
            "MAX_SUBSCRIBERS",
            throwcell_bus::MAX_SUBSCRIBERS.to_string(),
            "subscribers a topic admits",
        ),
        (
            "MAX_ONLOOKERS",
            throwcell_bus::MAX_ONLOOKERS.to_string(),
            "of them onlookers",
        ),
        (
            "MAX_NODES",
            throwcell_bus::MAX_NODES.to_string(),
            "nodes that may open a topic",
        ),
        (
            "HELD_SAMPLES",
            throwcell_bus::HELD_SAMPLES.to_string(),
            "samples a subscriber may borrow",
        ),
        (
            "EXPIRED_CONNECTIONS",
            throwcell_bus::EXPIRED_CONNECTIONS.to_string(),
            "a subscriber's expired connections",
        ),
        (
            "NOTIFIER_CREATED",
            throwcell_bus::NOTIFIER_CREATED.to_string(),
            "event id of a new publisher",
        ),
        (
            "ONLOOKER",
            format!("\"{}\"", throwcell_bus::ONLOOKER),
            "port name of an onlooker",
        ),
    ];
    out.push('\n');
    for (name, value, what) in settings {
        let _ = writeln!(out, "{name} = {value}  # {what}");
    }
    let _ = writeln!(out, "MAX_CELL_NAME_LEN = {}", throwcell_bus::MAX_CELL_NAME_LEN);
}

fn write_topics(out: &mut String, topics: &[TopicType]) {
    let _ = writeln!(
        out,
        "\n\n# Every topic of the cell: its sample type and the settings of its service."
    );
    let _ = writeln!(out, "TOPICS = {{");
    for t in topics {
        let d = t.delivery;
        let _ = writeln!(
            out,
            "    \"{}\": Topic(\"{}\", {}, lossless={}, buffer={}, history={}, max_publishers={}),",
            t.name,
            t.name,
            t.layout.name,
            if d.overwrites() { "False" } else { "True" },
            d.buffer(),
            d.history(),
            t.max_publishers
        );
    }
    let _ = writeln!(out, "}}");
}

const HEAD: &str = r#"# Generated by `ops/topics --python > ops/python/throwcell_bus.py` from the bus's Rust types
# (shared/bus/src/topics) and ops/bustools/src/python/cell.py: edit those, never this file.
"""The bus of a throwcell cell from Python: its sample types as ctypes structures and onlookers on
its topics (see the book's page "The bus from Python").

    import throwcell_bus as tc
    with tc.open_cell("runs/2026-01-01-learn") as cell:
        outcomes = cell.onlooker("throw/outcome")
        while (o := outcomes.recv(timeout=5.0)) is not None:
            print(o.header.throw_id, list(o.z), tc.ThrowStatus(o.status).name)
"""

import collections
import ctypes
import enum
import os
import time

import iceoryx2 as iox
"#;

/// The whole module `ops/python/throwcell_bus.py`.
pub fn module() -> String {
    let topics = topics();
    let structures = structures(&topics);
    let mut out = String::from(HEAD);
    write_settings(&mut out);
    let _ = writeln!(
        out,
        "\n# A topic: its name, sample type and service settings (`Delivery` in shared/bus/src/topic.rs)."
    );
    let _ = writeln!(
        out,
        "Topic = collections.namedtuple(\"Topic\", \"name type lossless buffer history max_publishers\")"
    );
    let _ = writeln!(
        out,
        "\n# The wire enums: each code's name (`wire_enum!` in shared/bus/src/topics)."
    );
    for codes in enums(&structures) {
        write_enum(&mut out, codes);
    }
    for s in &structures {
        write_structure(&mut out, s, topics.iter().find(|t| t.layout.name == s.name));
    }
    write_topics(&mut out, &topics);
    out.push_str("\n\n");
    out.push_str(CELL_PY);
    out
}

/// Every structure's size and fields, and every topic's type, as one JSON object:
/// `{"structures": {"ArmState": {"size": 56, "fields": [{"name", "offset", "size"}, …]}, …},
/// "topics": {"arm/state": {"type": "ArmState", "type_name": "throwcell::ArmState"}, …}}`.
pub fn layout_json() -> serde_json::Value {
    let topics = topics();
    let mut structures = serde_json::Map::new();
    for s in self::structures(&topics) {
        let fields: Vec<serde_json::Value> = s
            .fields
            .iter()
            .map(|f| serde_json::json!({"name": f.name, "offset": f.offset, "size": f.size}))
            .collect();
        structures.insert(s.name.into(), serde_json::json!({"size": s.size, "fields": fields}));
    }
    let topics: serde_json::Map<String, serde_json::Value> = topics
        .iter()
        .map(|t| {
            let v = serde_json::json!({"type": t.layout.name, "type_name": t.type_name});
            (t.name.to_owned(), v)
        })
        .collect();
    serde_json::json!({"structures": structures, "topics": topics})
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_module_is_what_the_generator_writes() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../python/throwcell_bus.py");
        let committed = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            committed == module(),
            "{path} is out of date: run `ops/topics --python > ops/python/throwcell_bus.py`"
        );
    }

    #[test]
    fn every_topic_type_and_enum_is_in_the_module() {
        let text = module();
        for t in topics() {
            assert!(text.contains(&format!("class {}(ctypes.Structure):", t.layout.name)));
            assert!(text.contains(&format!("return \"{}\"", t.type_name)));
        }
        for name in [
            "ArmMode",
            "PlanIntent",
            "PlanRefusal",
            "PlanStatus",
            "ProcessState",
            "Route",
            "ThrowStatus",
        ] {
            assert!(text.contains(&format!("{name} = enum.IntEnum(\"{name}\", [")), "{name}");
        }
        // The header comes before the first structure that holds it.
        assert!(text.find("class Header(").unwrap() < text.find("class ArmState(").unwrap());
        assert!(text.contains("        (\"reach\", ((ctypes.c_double * 2) * 8)),"));
        assert!(text.contains("    CODES = {\"status\": PlanStatus, \"refusal\": PlanRefusal, \"intent\": PlanIntent}"));
    }

    #[test]
    fn the_layout_names_every_field_at_its_offset() {
        let layout = layout_json();
        let arm = &layout["structures"]["ArmState"];
        assert_eq!(arm["size"], 56);
        assert_eq!(
            arm["fields"][2],
            serde_json::json!({"name": "theta", "offset": 32, "size": 8})
        );
        assert_eq!(layout["topics"]["throw/outcome"]["type"], "ThrowOutcome");
        assert_eq!(layout["topics"].as_object().unwrap().len(), TOPIC_NAMES.len());
    }
}

//! Foxglove: the live view of a lock-step sort read over the WebSocket protocol by a client
//! that is not throwcell's (Python `websockets`, `jsonschema`, protobuf), with the run's
//! outcomes byte for byte those of the same run without the view; the export of a recorded
//! run read by the `mcap` reader with its protobuf support and `jsonschema`; the shipped
//! layout naming only channels the bridge advertises.

mod common;

use common::{bin, root};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use throwcell_config::CellConfig;
use throwcell_foxglove::channel_topics;

/// The Python interpreter with the test's packages (ops/python/requirements.txt).
fn python() -> PathBuf {
    let out = Command::new(root().join("ops/python/venv")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
}

/// A port no one listens on now.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The ids of the shipped cell's pallets.
fn pallet_ids() -> Vec<u32> {
    let text = std::fs::read_to_string(root().join("ops/cell.toml")).unwrap();
    let config = CellConfig::from_toml_str(&text).unwrap();
    config.sort.pallets.iter().map(|p| p.id).collect()
}

/// A lock-step sort of `parts` on the shipped cell into `run`, with `extra` arguments.
fn sort(parts: u64, run: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(bin("launch"));
    c.args([
        "--scenario",
        "sort",
        "--parts",
        &parts.to_string(),
        "--seed",
        "1",
        "--config",
    ])
    .arg(root().join("ops/cell.toml"))
    .arg("--run-dir")
    .arg(run)
    .args(extra);
    c
}

/// The JSON a check script printed.
fn summary_of(out: &std::process::Output) -> Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

/// What every summary must show: channels the bridge makes, each in an encoding Foxglove
/// decodes, every message decoded, and the scene's arm, part and pallets.
fn check_channels(summary: &Value, encodings: impl Fn(&Value) -> String) {
    let advertised = channel_topics();
    let channels = summary["channels"].as_object().unwrap();
    for (topic, c) in channels {
        assert!(advertised.contains(topic), "{topic} is not the bridge's");
        assert!(
            ["jsonschema", "protobuf"].contains(&encodings(c).as_str()),
            "{topic}: {c}"
        );
    }
    assert_eq!(summary["failures"], serde_json::json!([]), "{summary}");
    let counts = &summary["counts"];
    for topic in [
        "/scene",
        "/scene/transforms",
        "/log",
        "/arm/state",
        "/arm/tracking",
        "/throw/errors",
    ] {
        assert!(
            counts[topic].as_u64().unwrap_or(0) > 0,
            "no message on {topic}: {counts}"
        );
    }
    let entities: Vec<&str> = summary["entities"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for id in ["arm", "part", "part/truth"] {
        assert!(entities.contains(&id), "no entity {id}: {entities:?}");
    }
    for p in pallet_ids() {
        assert!(
            entities.contains(&format!("pallet/{p}").as_str()),
            "no pallet {p}: {entities:?}"
        );
    }
}

#[test]
fn a_client_watches_a_lock_step_sort_that_the_view_does_not_change() {
    let python = python();
    let tmp = tempfile::tempdir().unwrap();
    let (plain, viewed) = (tmp.path().join("plain"), tmp.path().join("viewed"));
    let out = sort(3, &plain, &[]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let addr = format!("127.0.0.1:{}", free_port());
    let stderr = tmp.path().join("viewed.err");
    let mut launch = sort(3, &viewed, &["--foxglove", &addr, "--foxglove-wait"])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .unwrap();
    let client = Command::new(&python)
        .arg(root().join("tests/foxglove/live_client.py"))
        .arg(format!("ws://{addr}"))
        .args(["--seconds", "300"])
        .output()
        .unwrap();
    let status = launch.wait().unwrap();
    assert!(
        status.success(),
        "{}",
        std::fs::read_to_string(&stderr).unwrap_or_default()
    );
    let summary = summary_of(&client);
    assert!(
        summary["server"].as_str().unwrap().starts_with("throwcell"),
        "{summary}"
    );
    let advertised: Vec<&String> = summary["channels"].as_object().unwrap().keys().collect();
    assert_eq!(advertised.len(), channel_topics().len(), "{advertised:?}");
    check_channels(&summary, |c| c.as_str().unwrap_or_default().to_owned());
    assert_eq!(summary["schemas"]["/scene"], "foxglove.SceneUpdate");
    assert_eq!(summary["schemas"]["/log"], "foxglove.Log");

    let a = std::fs::read(plain.join("outcomes.jsonl")).unwrap();
    let b = std::fs::read(viewed.join("outcomes.jsonl")).unwrap();
    assert!(!a.is_empty());
    assert!(a == b, "the view changed the run's outcomes");
}

#[test]
fn the_export_of_a_recorded_run_opens_with_decoders_not_our_own() {
    let python = python();
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let out = sort(2, &run, &["--record"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let recording = std::fs::read(run.join("recording.mcap")).unwrap();
    let out = Command::new(bin("foxglove-export")).arg(&run).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let file = run.join("foxglove.mcap");
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), file.display().to_string());
    assert_eq!(
        std::fs::read(run.join("recording.mcap")).unwrap(),
        recording,
        "the recording stays"
    );

    let check = Command::new(&python)
        .arg(root().join("tests/foxglove/check_mcap.py"))
        .arg(&file)
        .output()
        .unwrap();
    let summary = summary_of(&check);
    check_channels(&summary, |c| {
        c["schema_encoding"].as_str().unwrap_or_default().to_owned()
    });
    // Log times are cell times: the lock-step run's clock starts at 0, far from the host's.
    let last = summary["last_log_time"].as_u64().unwrap();
    assert!(last > 0 && last < 3_600_000_000_000, "{last}");
}

#[test]
fn the_layout_names_only_channels_the_bridge_advertises() {
    let text = std::fs::read_to_string(root().join("ops/foxglove/layout.json")).unwrap();
    let layout: Value = serde_json::from_str(&text).unwrap();
    let mut named = Vec::new();
    topics_in(&layout, &mut named);
    let advertised = channel_topics();
    assert!(named.len() >= 10, "{named:?}");
    for t in &named {
        assert!(
            advertised.contains(t),
            "the layout names {t}, which the bridge does not advertise"
        );
    }
    for panel in ["3D!", "Plot!", "RosOut!"] {
        let ids = layout["configById"].as_object().unwrap();
        assert!(ids.keys().any(|k| k.starts_with(panel)), "no {panel} panel");
    }
}

/// Every topic a layout names: the keys of its `topics` maps, and each string that starts
/// with `/` (a message path's topic ends at its first `.`).
fn topics_in(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::String(s) if s.starts_with('/') => {
            out.push(s.split(['.', '{', '[']).next().unwrap_or_default().to_owned());
        }
        Value::Array(items) => items.iter().for_each(|i| topics_in(i, out)),
        Value::Object(map) => {
            for (k, item) in map {
                if k == "topics" {
                    out.extend(item.as_object().into_iter().flat_map(|m| m.keys().cloned()));
                }
                topics_in(item, out);
            }
        }
        _ => {}
    }
}

//! `reach` and `study`: which orientations the cell can land a part with.

use crate::{EXIT_BAD_INPUT, EXIT_UNREACHABLE};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use throwcell_config::CellConfig;
use throwcell_model::{orientation::describe, LandingPoint, PhiInterval};
use throwcell_plan::Planner;
use throwcell_process::finite_f64;

#[derive(clap::Args)]
pub struct ReachArgs {
    /// Landing point: x (m), y (m), ẏ (m/s) of the part's centre of mass on arrival.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "YDOT"], allow_negative_numbers = true,
          value_parser = finite_f64, required = true)]
    at: Vec<f64>,
    /// Cell configuration (TOML); without it, the built-in paper cell (ops/cell.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
pub struct StudyArgs {
    /// Landing points to study, each X Y YDOT (m, m, m/s); repeat the flag for more.
    /// Default: (0, 0.4, 0), (−0.2, 0.3, 0), (−0.2, 0.3, −1), (0.1, 0.3, −1).
    #[arg(long, num_args = 3, value_names = ["X", "Y", "YDOT"], allow_negative_numbers = true,
          value_parser = finite_f64, action = clap::ArgAction::Append)]
    at: Vec<f64>,
    /// Stopper heights to compare, mm.
    #[arg(long, num_args = 1.., value_parser = finite_f64,
          default_values_t = [0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0])]
    stopper_mm: Vec<f64>,
    /// Cell configuration (TOML); without it, the built-in paper cell (ops/cell.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print one JSON array.
    #[arg(long)]
    json: bool,
}

/// The intervals of each landing point for one configuration, or the message of why there
/// are none to compute.
fn intervals(config: &CellConfig, points: &[LandingPoint]) -> Result<Vec<Vec<PhiInterval>>, String> {
    let cell = config.cell().map_err(|e| e.to_string())?;
    let model = config.flight_model(&cell).map_err(|e| e.to_string())?;
    let planner = Planner::new(&cell, model.as_ref(), config.planner.clone()).map_err(|e| e.to_string())?;
    Ok(points.iter().map(|at| planner.reach(at)).collect())
}

fn intervals_json(v: &[PhiInterval]) -> serde_json::Value {
    json!(v
        .iter()
        .map(|i| json!({"phi_min_deg": i.min.to_degrees(), "phi_max_deg": i.max.to_degrees()}))
        .collect::<Vec<_>>())
}

fn bad_input(json: bool, message: String) -> ExitCode {
    crate::output::error(json, "config", &message);
    ExitCode::from(EXIT_BAD_INPUT)
}

pub fn reach(args: ReachArgs) -> ExitCode {
    let config = match throwcell_process::load_config(args.config.as_deref()) {
        Ok(c) => c,
        Err(e) => return bad_input(args.json, e.to_string()),
    };
    let at = LandingPoint {
        x: args.at[0],
        y: args.at[1],
        y_dot: args.at[2],
    };
    let found = match intervals(&config, &[at]) {
        Ok(mut v) => v.remove(0),
        Err(e) => return bad_input(args.json, e),
    };
    if args.json {
        println!(
            "{}",
            json!({"at": [at.x, at.y, at.y_dot], "intervals": intervals_json(&found)})
        );
    } else {
        println!("at ({}, {}, ẏ {}): {}", at.x, at.y, at.y_dot, describe(&found));
    }
    if found.is_empty() {
        ExitCode::from(EXIT_UNREACHABLE)
    } else {
        ExitCode::SUCCESS
    }
}

pub fn study(args: StudyArgs) -> ExitCode {
    let base = match throwcell_process::load_config(args.config.as_deref()) {
        Ok(c) => c,
        Err(e) => return bad_input(args.json, e.to_string()),
    };
    let points: Vec<LandingPoint> = if args.at.is_empty() {
        vec![[0.0, 0.4, 0.0], [-0.2, 0.3, 0.0], [-0.2, 0.3, -1.0], [0.1, 0.3, -1.0]]
    } else {
        args.at.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
    }
    .into_iter()
    .map(|p| LandingPoint {
        x: p[0],
        y: p[1],
        y_dot: p[2],
    })
    .collect();
    let mut rows = Vec::new();
    if !args.json {
        let header: Vec<String> = points
            .iter()
            .map(|p| format!("({}, {}, ẏ {})", p.x, p.y, p.y_dot))
            .collect();
        println!(
            "{:>10} | {}",
            "stopper mm",
            header
                .iter()
                .map(|h| format!("{h:^22}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    for &mm in &args.stopper_mm {
        let mut config = base.clone();
        config.release.stopper_height = mm * 1e-3;
        let per_point = match intervals(&config, &points) {
            Ok(v) => v,
            Err(e) => return bad_input(args.json, format!("stopper {mm} mm: {e}")),
        };
        let mut cells = Vec::new();
        for (at, found) in points.iter().zip(&per_point) {
            cells.push(describe(found));
            rows.push(
                json!({"stopper_height_mm": mm, "at": [at.x, at.y, at.y_dot], "intervals": intervals_json(found)}),
            );
        }
        if !args.json {
            println!(
                "{mm:>10} | {}",
                cells.iter().map(|c| format!("{c:^22}")).collect::<Vec<_>>().join(" | ")
            );
        }
    }
    if args.json {
        println!("{}", serde_json::Value::Array(rows));
    }
    ExitCode::SUCCESS
}

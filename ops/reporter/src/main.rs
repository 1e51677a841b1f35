//! `throwcell-report [--run-dir DIR]`: draws a recorded run (`DIR/recording.mcap`) into
//! `DIR/report/` — for each throw
//! the arm's θ, θ̇, τ, N, M_A, M_B measured against planned with limits and margins, and the
//! throw to scale; for several throws to one goal the error norms and the successive
//! trajectories; for a sort run (recorded or not) its pallets, nests and every thrown part's
//! swept flight — as SVG and PNG, with `index.html` showing them and the summary table.

use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use throwcell_reporter::figures::{self, ArmFigure, ErrorsFigure, SceneFigure, SortFigure, SuccessiveFigure};
use throwcell_reporter::html::{self, FigureRef};
use throwcell_reporter::run_data::{self, ReportError};
use throwcell_reporter::series::Limits;
use throwcell_reporter::sort_view;
use throwcell_reporter::throw_views::{self, ThrowView};
use throwcell_rundir as rundir;
use throwcell_rundir::summary::ThrowRecord;
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(name = "throwcell-report", version, about = "Draws the report of a recorded run")]
struct Args {
    /// The run (default: the newest under $THROWCELL_RUNS or ./runs).
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// Throws that get figures of their own (the first ones; 0 for none).
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u32).range(..=100_000))]
    max_throw_figures: u32,
    /// SVG only.
    #[arg(long)]
    no_png: bool,
}

fn run(args: &Args) -> Result<PathBuf, ReportError> {
    let dir = match &args.run_dir {
        Some(d) => d.clone(),
        None => rundir::newest_run(&rundir::runs_root()).ok_or_else(|| ReportError::NoRun(rundir::runs_root()))?,
    };
    let data = run_data::load(&dir)?;
    let cell = data.config.cell().map_err(|e| ReportError::Cell {
        path: rundir::RunDir::new(&dir).config(),
        why: e.to_string(),
    })?;
    let out = rundir::RunDir::new(&dir).report();
    std::fs::create_dir_all(&out).map_err(|e| ReportError::Write {
        path: out.clone(),
        why: e.to_string(),
    })?;
    // plotters lays out the text of every figure, SVG or PNG, with a registered font.
    let font = figures::register_png_font();
    if !font {
        eprintln!("throwcell-report: no DejaVuSans.ttf found: the figures' text cannot be laid out");
    }
    let png = !args.no_png && font;
    let limits = Limits::of(&cell);
    let nests = match &data.plant {
        Ok(plant) => throw_views::nests(plant),
        Err(e) => {
            eprintln!("throwcell-report: [sim] of cell.toml: {e}: drawing no nests");
            Vec::new()
        }
    };
    let views: Vec<ThrowView> = data
        .throws
        .iter()
        .filter_map(|t| throw_views::view(t, &data.config, &cell, &nests))
        .collect();
    let mut figs = Vec::new();
    for v in views.iter().take(args.max_throw_figures as usize) {
        let name = format!("throw-{}-arm", v.part);
        figures::render(&ArmFigure { view: v, limits }, &out, &name, png)?;
        figs.push(FigureRef {
            file: svg(&name),
            caption: format!("Part {}: θ, θ̇, τ, N, M_A, M_B over time, planned (blue) and measured (red); limits dashed, release grey", v.part),
        });
        let name = format!("throw-{}-scene", v.part);
        let title = format!(
            "part {} to scale: arm every 20 ms to release, flight every 10th frame, goal (green), nests",
            v.part
        );
        figures::render(&SceneFigure { scene: &v.scene, title }, &out, &name, png)?;
        figs.push(FigureRef {
            file: svg(&name),
            caption: format!("Part {}: the throw to scale", v.part),
        });
    }
    let records: Vec<_> = data.throws.iter().filter_map(|t| t.record.as_ref()).collect();
    if data.sort {
        sort_figure(&data, &records, &out, png, &mut figs)?;
    }
    goal_figures(&data, &records, &views, &out, png, &mut figs)?;
    let title = format!(
        "throwcell run {}",
        dir.file_name()
            .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
    );
    let index = out.join("index.html");
    std::fs::write(&index, html::index(&title, data.summary.as_ref(), &figs)).map_err(|e| ReportError::Write {
        path: index.clone(),
        why: e.to_string(),
    })?;
    Ok(index)
}

/// The sort layout (Fig. 10; the assembly's, Fig. 11) with every thrown part's flight.
fn sort_figure(
    data: &run_data::RunData,
    records: &[&ThrowRecord],
    out: &Path,
    png: bool,
    figs: &mut Vec<FigureRef>,
) -> Result<(), ReportError> {
    if !data.recorded {
        eprintln!(
            "throwcell-report: {} holds no recording: drawing the sort layout only",
            data.dir.display()
        );
    }
    match sort_view::sort_scene(&data.config, data.assemble, records.iter().copied()) {
        Ok(scene) => {
            figures::render(&SortFigure { scene: &scene }, out, "sort-layout", png)?;
            figs.push(FigureRef {
                file: svg("sort-layout"),
                caption: format!(
                    "{}: pallets, nests by id (seated part dashed) and the arm at each release; each thrown part's outline every {:.0} ms along the flight the {} model predicts from its planned release (not the simulator's trajectory, which the run does not keep), to its goal; green placed, orange misplaced, red dropped, filled where the truth says it came to rest",
                    match data.assemble {
                        true => "The assembly (Fig. 11): the base as pallet 1, each step's place on the stack as a nest",
                        false => "The sort layout (Fig. 10)",
                    },
                    sort_view::STEP * 1e3,
                    scene.model
                ),
            });
        }
        Err(why) => eprintln!("throwcell-report: the sort layout of cell.toml: {why}: not drawn"),
    }
    Ok(())
}

/// For several recorded throws to one goal: their error norms (Fig. 7) and successive
/// trajectories (Fig. 8).
fn goal_figures(
    data: &run_data::RunData,
    records: &[&ThrowRecord],
    views: &[ThrowView],
    out: &Path,
    png: bool,
    figs: &mut Vec<FigureRef>,
) -> Result<(), ReportError> {
    let one_goal = records.windows(2).all(|w| w[0].goal == w[1].goal);
    if !(data.recorded && records.len() >= 2 && one_goal) {
        return Ok(());
    }
    let rows = records
        .iter()
        .map(|r| (r.part, r.measured_error, r.true_error))
        .collect();
    let threshold = data
        .summary
        .as_ref()
        .and_then(|s| s.learn.as_ref())
        .map(|l| l.threshold);
    figures::render(&ErrorsFigure { rows, threshold }, out, "errors", png)?;
    figs.push(FigureRef {
        file: svg("errors"),
        caption: match threshold {
            Some(_) => "Error norms per trial of the learning loop (Fig. 7): camera (red) and simulator truth (blue), threshold dashed".into(),
            None => "Error norms per throw: camera (red) and simulator truth (blue)".into(),
        },
    });
    figures::render(
        &SuccessiveFigure {
            views: views.iter().collect(),
        },
        out,
        "successive",
        png,
    )?;
    figs.push(FigureRef {
        file: svg("successive"),
        caption: "Trajectories of successive throws (Fig. 8), first light to last dark".into(),
    });
    Ok(())
}

/// A figure's SVG file name.
fn svg(name: &str) -> String {
    format!("{name}.svg")
}

fn main() -> ExitCode {
    main_of("throwcell-report", || {
        let args = Args::parse();
        let started = Instant::now();
        let index = run(&args).map_err(Exit::failed)?;
        eprintln!("throwcell-report: rendered in {:.2} s", started.elapsed().as_secs_f64());
        println!("{}", index.display());
        Ok(())
    })
}

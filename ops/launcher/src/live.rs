//! The operator's view while a run goes on: on a terminal one status line (an `indicatif`
//! bar holding [`Progress::line`]), redrawn as the run goes on, below the lines of the throws;
//! elsewhere the throws' lines alone.

use crate::progress::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::{Duration, Instant};
use throwcell_rundir::summary::{ThrowRecord, ZError};

pub struct Live {
    /// The status line; none when stdout is not a terminal.
    bar: Option<ProgressBar>,
    progress: Progress,
    started: Instant,
    drawn: Option<Instant>,
}

impl Live {
    pub fn new(total: u64) -> Live {
        let target = ProgressDrawTarget::stdout();
        let bar = (!target.is_hidden()).then(|| {
            let style = ProgressStyle::with_template("{msg}").unwrap_or_else(|_| ProgressStyle::default_spinner());
            ProgressBar::with_draw_target(None, target).with_style(style)
        });
        Live {
            bar,
            progress: Progress::new(total),
            started: Instant::now(),
            drawn: None,
        }
    }

    /// Whether the view is on a terminal.
    pub fn tty(&self) -> bool {
        self.bar.is_some()
    }

    /// A throw finished.
    pub fn throw(&mut self, r: &ThrowRecord) {
        self.progress.add(r);
        match &self.bar {
            Some(bar) => {
                bar.println(describe(r));
                self.draw();
            }
            None => println!("{}", describe(r)),
        }
    }

    /// Redraws the status line (at most every 250 ms unless a throw finished).
    pub fn tick(&mut self) {
        if self.drawn.is_none_or(|d| d.elapsed() > Duration::from_millis(250)) {
            self.draw();
        }
    }

    fn draw(&mut self) {
        if let Some(bar) = &self.bar {
            bar.set_message(self.progress.line(self.started.elapsed().as_secs_f64()));
            self.drawn = Some(Instant::now());
        }
    }

    /// Leaves the status line as it was last.
    pub fn finish(&mut self) {
        let drawn = self.drawn.is_some();
        self.draw();
        if let Some(bar) = &self.bar {
            match drawn {
                true => {
                    bar.finish();
                    // The bar leaves the cursor on its line.
                    println!();
                }
                false => bar.finish_and_clear(),
            }
        }
    }
}

/// One line for the operator.
pub fn describe(r: &ThrowRecord) -> String {
    let err = |e: Option<ZError>| {
        e.map_or("—".to_string(), |e| {
            format!("{:.2} mm, {:.2}°, {:.4} m/s", e.pos_mm, e.phi_deg, e.vy_mps)
        })
    };
    format!(
        "part {}: {}; measured error {}; true error {}",
        r.part,
        r.place(),
        err(r.measured_error),
        err(r.true_error)
    )
}

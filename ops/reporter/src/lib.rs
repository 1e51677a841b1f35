//! # throwcell-reporter — the run report
//!
//! What `throwcell-report` draws from a recorded run (`recording.mcap` with `cell.toml` and
//! `summary.json` or `outcomes.jsonl`); the only operator tool that links plotters.
//!
//! - [`run_data`]: the run directory's files, sorted by throw.
//! - [`series`]: measured and planned θ, θ̇, τ, N, M_A, M_B with limits and margins (Figs. 4, 5).
//! - [`scene`]: the throw to scale (Figs. 3, 10).
//! - [`throw_views`]: a throw's data turned into series and scene.
//! - [`sort_view`]: a sort run's pallets, nests and swept flights (Fig. 10).
//! - [`figures`]: the plots (plotters) of one throw and of a run's throws, as SVG and PNG.
//! - [`html`]: `index.html` with the figures and the summary table.

pub mod figures;
pub mod html;
pub mod run_data;
pub mod scene;
pub mod series;
pub mod sort_view;
pub mod throw_views;

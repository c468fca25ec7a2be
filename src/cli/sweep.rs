//! `rockdem sweep`: every variant of one field, in parallel, resumable.

use super::*;
use anyhow::Result;
use rockdem::app::render::Style;
use rockdem::scene::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct SweepCommand {
    pub scene: PathBuf,
    #[arg(long)]
    pub out: PathBuf,
    /// No GPU pictures (failure.png, failure_sheet.png).
    #[arg(long)]
    pub no_render: bool,
    #[command(flatten)]
    pub render: RenderArgs,
    #[command(flatten)]
    pub executor: cluster::ExecutorArgs,
}

impl SweepCommand {
    pub fn run(&self, quiet: bool) -> Result<()> {
        let style = (!self.no_render).then(|| self.render.style());
        let cluster = self.executor.slurm()?;
        cmd_sweep(
            &self.scene,
            &self.out,
            style.as_ref(),
            cluster.as_ref(),
            quiet,
        )
    }
}

fn cmd_sweep(
    path: &Path,
    dir: &Path,
    style: Option<&Style>,
    cluster: Option<&rockdem::studies::cluster::Slurm>,
    quiet: bool,
) -> Result<()> {
    let base = load_scene(path)?;
    let file = path.display().to_string();
    let Some(sweep) = base.sweep.clone() else {
        return Err(InputError::NoSweep(file).into());
    };
    let scenarios = rockdem::studies::sweep::scenarios(&base, &file).map_err(InputError::from)?;
    let t0 = Instant::now();
    let jobs: Vec<(String, &Scene)> = scenarios
        .iter()
        .map(|s| (s.name.clone(), &s.scene))
        .collect();
    if !run_scenarios(
        dir,
        &format!("{}: {} = …", base.name, sweep.field),
        &jobs,
        sweep.parallel,
        cluster,
        quiet,
    )? {
        return Ok(());
    }
    let rows = rockdem::studies::sweep::write_sweep_table(
        &dir.join("sweep.csv"),
        &sweep.field,
        &scenarios,
        dir,
    )?;
    #[cfg(feature = "plots")]
    rockdem::studies::sweep::write_sweep_pictures(dir, &base, &sweep, &scenarios, &rows)?;
    println!(
        "{} scenarios in {:.0} s; table {}, plots {} and {}",
        scenarios.len(),
        t0.elapsed().as_secs_f64(),
        dir.join("sweep.csv").display(),
        dir.join("sweep.png").display(),
        dir.join("cracks_sheet.png").display()
    );
    let Some(style) = style else {
        return Ok(());
    };
    draw_failure_sheet(dir, &base, &sweep, &scenarios, &rows, style)
}

/// Every scenario's failure.png at one camera and scale, and the sheet of them.
#[cfg(feature = "render")]
fn draw_failure_sheet(
    dir: &Path,
    base: &Scene,
    sweep: &rockdem::scene::SweepSpec,
    scenarios: &[rockdem::studies::sweep::Scenario],
    rows: &[rockdem::studies::sweep::SweepRow],
    style: &Style,
) -> Result<()> {
    use rockdem::app::render::files::{render_runs, LabelledRun, Sheet, FAILURE_FILE};
    // Every scenario's failure.png at one camera and scale, and the sheet of them.
    let mut renderer = open_renderer().map_err(PicturesMissing)?;
    let runs: Vec<LabelledRun> = scenarios
        .iter()
        .zip(rockdem::studies::sweep::sweep_labels(sweep, rows))
        .map(|(s, label)| LabelledRun {
            dir: dir.join(&s.name),
            label,
        })
        .collect();
    let sheet = dir.join("failure_sheet.png");
    let title = format!("{}: failure patterns ({})", base.name, legend_words());
    let missing = render_runs(
        &mut renderer,
        &runs,
        style,
        FAILURE_FILE,
        &Sheet {
            path: &sheet,
            title: &title,
            columns: sheet_columns(runs.len()),
            cell_px: 400,
        },
    )
    .map_err(|e| PicturesMissing(format!("{e:#}")))?;
    for m in &missing {
        eprintln!(
            "warning: {} missing (finished by an older rockdem); left out of the sheet",
            m.display()
        );
    }
    println!("failure pictures drawn; sheet {}", sheet.display());
    Ok(())
}

#[cfg(not(feature = "render"))]
fn draw_failure_sheet(
    _dir: &Path,
    _base: &Scene,
    _sweep: &rockdem::scene::SweepSpec,
    _scenarios: &[rockdem::studies::sweep::Scenario],
    _rows: &[rockdem::studies::sweep::SweepRow],
    _style: &Style,
) -> Result<()> {
    Err(PicturesMissing(super::pictures::NO_RENDER.into()).into())
}

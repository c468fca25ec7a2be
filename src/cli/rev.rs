//! `rockdem rev`: the scale-effect / REV study.

use super::*;
use anyhow::Result;
use rockdem::app::render::Style;
use rockdem::scene::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct RevCommand {
    pub scene: PathBuf,
    #[arg(long)]
    pub out: PathBuf,
    /// No GPU pictures (failure pictures and sheets).
    #[arg(long)]
    pub no_render: bool,
    #[command(flatten)]
    pub render: RenderArgs,
    #[command(flatten)]
    pub executor: cluster::ExecutorArgs,
}

impl RevCommand {
    pub fn run(&self, quiet: bool) -> Result<()> {
        let style = (!self.no_render).then(|| self.render.style());
        let cluster = self.executor.slurm()?;
        cmd_rev(
            &self.scene,
            &self.out,
            style.as_ref(),
            cluster.as_ref(),
            quiet,
        )
    }
}

fn cmd_rev(
    path: &Path,
    dir: &Path,
    style: Option<&Style>,
    cluster: Option<&rockdem::studies::cluster::Slurm>,
    quiet: bool,
) -> Result<()> {
    use rockdem::studies::rev::{resolution_scenarios, scenarios};
    let base = load_scene(path)?;
    let Some(spec) = base.rev.clone() else {
        return Err(InputError::NoRev(path.display().to_string()).into());
    };
    let runs = scenarios(&base);
    let checks = resolution_scenarios(&base);
    let t0 = Instant::now();
    let jobs: Vec<(String, &Scene)> = runs
        .iter()
        .chain(&checks)
        .map(|r| (r.name.clone(), &r.scene))
        .collect();
    let complete = run_scenarios(
        dir,
        &format!(
            "{}: {} sizes × {} orientations × {} realisations{}",
            base.name,
            spec.sizes_m.len(),
            spec.orientations_deg.len(),
            spec.realisations,
            spec.resolution
                .as_ref()
                .map(|r| format!(", and {} m at {} resolutions", r.size_m, r.particles.len()))
                .unwrap_or_default()
        ),
        &jobs,
        spec.parallel,
        cluster,
        quiet,
    )?;
    if !complete {
        return Ok(());
    }
    let report = rockdem::studies::rev::report::study(&base, &spec, &runs, &checks, dir, t0)?;
    let (rows, polar, props, pattern) = (
        &report.rows,
        &report.json.directional_ucs,
        &report.json.properties,
        report.json.pattern_rev_m,
    );
    for entry in polar {
        let (label, d) = (&entry.label, &entry.ucs);
        println!(
            "directional UCS at {label}: {:.1}–{:.1} MPa, max/min {:.2}, principal θ = {:.0}° (paper at 6 m: 52.1–53.86 MPa, 1.03; at 9 m: 50.73–55.62, 1.10)",
            d.min_mpa, d.max_mpa, d.ratio, d.principal_deg
        );
    }
    let tally = &report.json.quasi_static_by_size;
    let (failed, releases, all) = tally.iter().fold((0, 0, 0), |(f, p, n), t| {
        (
            f + t.failed_loading,
            p + t.past_at_releases_only,
            n + t.specimens,
        )
    });
    println!(
        "quasi-static: {failed} of {all} specimens failed the platen-balance check while loading, {releases} more went past it only at load releases (rev.json's quasi_static_by_size)"
    );
    let show = |v: Option<f64>| v.map(|s| format!("{s} m")).unwrap_or("not reached".into());
    println!(
        "{} runs in {:.0} s; REV from E {}, from UCS {}, from CIS {}, from failure patterns {} (paper: 6 m from the properties, 9 m from the patterns)\ntable {}, plot {}, report {}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        show(props[0].rev_m),
        show(props[1].rev_m),
        show(props[2].rev_m),
        show(pattern),
        dir.join("rev.csv").display(),
        dir.join("rev.png").display(),
        dir.join("rev.json").display()
    );
    let Some(style) = style else {
        return Ok(());
    };
    draw_failure_sheets(dir, &spec, &runs, rows, style)
}

/// Per size, the first realisation across orientations, at one camera and scale.
#[cfg(feature = "render")]
fn draw_failure_sheets(
    dir: &Path,
    spec: &rockdem::scene::RevSpec,
    runs: &[rockdem::studies::rev::RevScenario],
    rows: &[rockdem::studies::rev::RevRow],
    style: &Style,
) -> Result<()> {
    use rockdem::app::render::files::{render_runs, LabelledRun, Sheet, FAILURE_FILE};
    // Per size, the first realisation across orientations, at one camera and scale.
    let mut renderer = open_renderer().map_err(PicturesMissing)?;
    for &size in &spec.sizes_m {
        let sheet_runs: Vec<LabelledRun> = runs
            .iter()
            .zip(rows)
            .filter(|(r, _)| r.size_m == size && r.realisation == 0)
            .map(|(r, row)| LabelledRun {
                dir: dir.join(&r.name),
                label: format!("θ = {}°: UCS {:.1} MPa", r.orientation_deg, row.ucs_mpa),
            })
            .collect();
        let sheet = dir.join(format!("failure_sheet_{size}m.png"));
        let title = format!(
            "{} m, realisation 1: failure patterns ({})",
            size,
            legend_words()
        );
        render_runs(
            &mut renderer,
            &sheet_runs,
            style,
            FAILURE_FILE,
            &Sheet {
                path: &sheet,
                title: &title,
                columns: sheet_runs.len().max(1),
                cell_px: 360,
            },
        )
        .map_err(|e| PicturesMissing(format!("{e:#}")))?;
    }
    println!("failure sheets drawn per size in {}", dir.display());
    Ok(())
}

#[cfg(not(feature = "render"))]
fn draw_failure_sheets(
    _dir: &Path,
    _spec: &rockdem::scene::RevSpec,
    _runs: &[rockdem::studies::rev::RevScenario],
    _rows: &[rockdem::studies::rev::RevRow],
    _style: &Style,
) -> Result<()> {
    Err(PicturesMissing(super::pictures::NO_RENDER.into()).into())
}

//! `rockdem render`: saved states drawn again.

use super::*;
#[cfg(feature = "render")]
use anyhow::Context;
use anyhow::Result;
#[cfg(feature = "render")]
use rockdem::app::render::files::{render_runs, write_picture, LabelledRun, Sheet};
#[cfg(feature = "render")]
use rockdem::app::render::{Offscreen, Style};
#[cfg(feature = "render")]
use rockdem::io::output;
#[cfg(feature = "render")]
use std::path::Path;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RenderCommand {
    pub path: PathBuf,
    /// Output PNG (default: render.png in the run folder, or beside the snapshot; for a
    /// sweep, the sheet's name; each scenario gets render.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub render: RenderArgs,
}

impl RenderCommand {
    pub fn run(&self) -> Result<()> {
        #[cfg(feature = "render")]
        return cmd_render(&self.path, self.out.as_deref(), &self.render.style());
        #[cfg(not(feature = "render"))]
        anyhow::bail!(super::pictures::NO_RENDER)
    }
}

#[cfg(feature = "render")]
fn cmd_render(path: &Path, out: Option<&Path>, style: &Style) -> Result<()> {
    let snapshot_file = if path.is_dir() {
        path.join(output::SNAPSHOT_FILE)
    } else {
        path.to_path_buf()
    };
    if snapshot_file.is_file() {
        let snap = output::load_snapshot(&snapshot_file)?;
        let target = match out {
            Some(p) => p.to_path_buf(),
            None => snapshot_file.with_file_name("render.png"),
        };
        let mut r = Offscreen::new().map_err(|e| anyhow::anyhow!("{e}"))?;
        eprintln!("rendering on {}", r.ctx.describe());
        write_picture(&mut r, &snap, style, &target)?;
        println!("{}", target.display());
        return Ok(());
    }
    if !path.is_dir() {
        anyhow::bail!("{}: no such snapshot or folder", path.display());
    }
    // A sweep (or any folder of runs): every subfolder with a saved snapshot.
    let mut runs: Vec<LabelledRun> = std::fs::read_dir(path)
        .with_context(|| format!("cannot read {}", path.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.join(output::SNAPSHOT_FILE).is_file())
        .map(|dir| LabelledRun {
            label: dir
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned(),
            dir,
        })
        .collect();
    if runs.is_empty() {
        anyhow::bail!(
            "{}: neither a snapshot, nor a run folder with {}, nor a folder of such runs",
            path.display(),
            output::SNAPSHOT_FILE
        );
    }
    runs.sort_by(|a, b| a.dir.cmp(&b.dir));
    let sheet = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| path.join("render_sheet.png"));
    let mut r = Offscreen::new().map_err(|e| anyhow::anyhow!("{e}"))?;
    eprintln!("rendering on {}", r.ctx.describe());
    let title = format!("{}: {}", path.display(), legend_words());
    render_runs(
        &mut r,
        &runs,
        style,
        "render.png",
        &Sheet {
            path: &sheet,
            title: &title,
            columns: sheet_columns(runs.len()),
            cell_px: 400,
        },
    )?;
    println!("{} runs drawn; sheet {}", runs.len(), sheet.display());
    Ok(())
}

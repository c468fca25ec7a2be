//! Pictures of finished runs and sweeps, drawn from the snapshots they saved (`final.snap`):
//! each run's `failure.png`, and contact sheets of several runs at one camera and scale.

use super::frames::write_png;
use super::{overlay, view_box, Camera, Offscreen, Style};
use crate::app::render::frames::PictureError;
use crate::io::output::{load_snapshot, SNAPSHOT_FILE};
use crate::lab_test::snapshot::Snapshot;

type Result<T, E = PictureError> = std::result::Result<T, E>;
use image::RgbaImage;
use std::path::{Path, PathBuf};

pub use crate::io::output::FAILURE_FILE;

/// Draws `snap` with its own default camera and writes it to `path`.
pub fn write_picture(
    renderer: &mut Offscreen,
    snap: &Snapshot,
    style: &Style,
    path: &Path,
) -> Result<()> {
    let camera = Camera::for_snapshot(snap, style);
    let picture = renderer.picture(snap, style, &camera)?;
    write_png(path, &picture)
}

/// One camera that shows every snapshot whole at `style`'s size (or its zoom window).
pub fn shared_camera(snaps: &[Snapshot], style: &Style) -> Camera {
    match style.zoom {
        Some(_) => Camera::for_snapshot(&snaps[0], style),
        None => {
            let (lo, hi) = view_box(snaps);
            Camera::fit(lo, hi, style.long_side_px)
        }
    }
}

/// Runs of a sweep or study, each with the label its sheet cell gets.
pub struct LabelledRun {
    pub dir: PathBuf,
    pub label: String,
}

/// A contact sheet: where, its title, columns, and the long side of each cell, pixels.
pub struct Sheet<'a> {
    pub path: &'a Path,
    pub title: &'a str,
    pub columns: usize,
    pub cell_px: u32,
}

/// Writes `file_name` into each run folder, all at one camera and scale, and the contact sheet
/// of them. Returns the runs that had no saved snapshot (finished by an older version), which
/// are left out.
pub fn render_runs(
    renderer: &mut Offscreen,
    runs: &[LabelledRun],
    style: &Style,
    file_name: &str,
    sheet: &Sheet,
) -> Result<Vec<PathBuf>> {
    let mut snaps = Vec::new();
    let mut labels = Vec::new();
    let mut missing = Vec::new();
    for run in runs {
        let path = run.dir.join(SNAPSHOT_FILE);
        if path.exists() {
            snaps.push(load_snapshot(&path)?);
            labels.push((run.dir.clone(), run.label.clone()));
        } else {
            missing.push(path);
        }
    }
    if snaps.is_empty() {
        return Ok(missing);
    }
    let camera = shared_camera(&snaps, style);
    let cell_style = Style {
        long_side_px: sheet.cell_px,
        legend: false,
        title: None,
        ..style.clone()
    };
    let cell_camera = shared_camera(&snaps, &cell_style);
    let mut cells: Vec<(RgbaImage, String)> = Vec::new();
    for (snap, (dir, label)) in snaps.iter().zip(&labels) {
        let full = Style {
            title: Some(label.clone()),
            ..style.clone()
        };
        let picture = renderer.picture(snap, &full, &camera)?;
        write_png(&dir.join(file_name), &picture)?;
        cells.push((
            renderer.picture(snap, &cell_style, &cell_camera)?,
            label.clone(),
        ));
    }
    write_png(
        sheet.path,
        &overlay::contact_sheet(sheet.title, &cells, sheet.columns),
    )?;
    Ok(missing)
}

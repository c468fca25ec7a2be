//! `rockdem calibrate`: stiffness and strengths scaled until UCS and E match.

use super::progress::RunMonitor;
use super::*;
use anyhow::{Context, Result};
use rockdem::io::output::{self, Staging};
use rockdem::lab_test::job::{self};
use rockdem::scene::{Scene, MPA};
use rockdem::studies::calibrate::{calibrate, Targets};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct CalibrateCommand {
    pub scene: PathBuf,
    /// Targets, e.g. ucs_mpa=132.3,young_gpa=12.0.
    #[arg(long)]
    pub target: String,
    #[arg(long)]
    pub out: PathBuf,
    /// Relative tolerance on both targets.
    #[arg(long, default_value_t = 0.02)]
    pub tolerance: f64,
    #[arg(long, default_value_t = 8)]
    pub max_iterations: usize,
}

impl CalibrateCommand {
    pub fn run(&self, quiet: bool) -> Result<()> {
        cmd_calibrate(
            &self.scene,
            &self.target,
            &self.out,
            self.tolerance,
            self.max_iterations,
            quiet,
        )
    }
}

fn parse_targets(text: &str) -> Result<Targets, InputError> {
    let (mut ucs, mut young) = (None, None);
    for part in text.split(',') {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| InputError::Target(text.into()))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| InputError::Target(text.into()))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(InputError::Target(text.into()));
        }
        match k.trim() {
            "ucs_mpa" => ucs = Some(v * MPA),
            "young_gpa" => young = Some(v * 1e9),
            _ => return Err(InputError::Target(text.into())),
        }
    }
    match (ucs, young) {
        (Some(ucs), Some(young)) => Ok(Targets { ucs, young }),
        _ => Err(InputError::Target(text.into())),
    }
}

fn cmd_calibrate(
    path: &Path,
    target: &str,
    dir: &Path,
    tolerance: f64,
    max_iterations: usize,
    quiet: bool,
) -> Result<()> {
    let base = load_scene(path)?;
    let targets = parse_targets(target)?;
    let t0 = Instant::now();
    let mut last: Option<job::JobOutcome> = None;
    let mut measure = |s: &Scene| -> Result<(f64, f64), InputError> {
        let mut bar = RunMonitor::new(quiet, "calibrating");
        let out = job::run(s, &mut bar)?;
        bar.finish();
        let v = (out.results.peak_stress, out.results.young_tangent);
        last = Some(out);
        Ok(v)
    };
    let mut log = |it: &rockdem::studies::calibrate::Iteration| {
        eprintln!(
            "iteration {}: stiffness ×{:.4}, strength ×{:.4} → UCS {:.2} MPa ({:+.2} %), E {:.3} GPa ({:+.2} %)",
            it.iteration,
            it.stiffness_factor,
            it.strength_factor,
            it.ucs_mpa,
            100.0 * it.ucs_error,
            it.young_gpa,
            100.0 * it.young_error
        );
    };
    let (mut calibrated, converged, history) = calibrate(
        &base,
        targets,
        tolerance,
        max_iterations,
        &mut measure,
        &mut log,
    )?;
    calibrated.name = format!("{} (calibrated)", base.name);
    let staging = Staging::new(dir)?;
    let mut w = csv::Writer::from_path(staging.path("calibration.csv"))?;
    for it in &history {
        w.serialize(it)?;
    }
    w.flush()?;
    let header = format!(
        "// Calibrated by `rockdem calibrate` to UCS {:.2} MPa and E {:.3} GPa within {:.1} % ({}),\n// from {}.\n",
        targets.ucs / MPA,
        targets.young / 1e9,
        100.0 * tolerance,
        if converged { "converged" } else { "NOT converged: best iteration kept" },
        path.display()
    );
    std::fs::write(
        staging.path("calibrated.ron"),
        header + &calibrated.to_ron_string(),
    )?;
    let written = staging.commit()?;
    // The final run's own outputs, beside the calibration. A converged calibration's last
    // iteration ran exactly the calibrated scene (the run is deterministic); otherwise the best
    // iteration is run again.
    let final_run = match last {
        Some(out) if converged => out,
        _ => job::run(&calibrated, &mut RunMonitor::new(quiet, "best iteration"))?,
    };
    output::write_run(
        &written.join("run"),
        &calibrated,
        &final_run,
        t0.elapsed().as_secs_f64(),
    )
    .context("writing the calibrated run")?;
    println!(
        "{} after {} iterations: {}\ncalibrated scene in {}",
        if converged {
            "converged"
        } else {
            "did not converge"
        },
        history.len(),
        history
            .last()
            .map(|i| format!("UCS {:.2} MPa, E {:.3} GPa", i.ucs_mpa, i.young_gpa))
            .unwrap_or_default(),
        written.join("calibrated.ron").display()
    );
    if !converged {
        anyhow::bail!(
            "calibration did not reach {:.1} % in {max_iterations} iterations",
            100.0 * tolerance
        );
    }
    Ok(())
}

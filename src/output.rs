//! Writing results: an output folder is complete or absent.
//!
//! Everything is written into a staging folder `DIR.partial` beside the target; only when every
//! file is written does it replace `DIR` (rename). A run that fails or is interrupted leaves no
//! `DIR` that looks complete — only the `.partial` folder, which the next run clears.

use crate::ae::Crack;
use crate::job::JobOutcome;
use crate::loading::CurveRow;
use crate::scene::{Scene, MPA};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A staging folder that becomes the output folder on `commit`.
pub struct Staging {
    pub dir: PathBuf,
    target: PathBuf,
}

impl Staging {
    pub fn new(target: &Path) -> Result<Self> {
        let mut name = target
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_else(|| "out".into());
        name.push(".partial");
        let dir = target.with_file_name(name);
        if dir.exists() {
            std::fs::remove_dir_all(&dir)
                .with_context(|| format!("cannot clear {}", dir.display()))?;
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Self {
            dir,
            target: target.to_path_buf(),
        })
    }

    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }

    /// Replaces the target folder by the staged one.
    pub fn commit(self) -> Result<PathBuf> {
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target)
                .with_context(|| format!("cannot replace {}", self.target.display()))?;
        }
        std::fs::rename(&self.dir, &self.target)
            .with_context(|| format!("cannot move results into {}", self.target.display()))?;
        Ok(self.target)
    }
}

/// The run summary, `summary.json`: stresses in MPa, moduli in GPa.
#[derive(Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub seed: u64,
    pub ucs_mpa: f64,
    pub young_gpa: f64,
    pub young_secant_gpa: f64,
    pub poisson: f64,
    pub cis_mpa: Option<f64>,
    pub cds_mpa: Option<f64>,
    pub peak_strain: f64,
    pub cracks_tensile: usize,
    pub cracks_shear: usize,
    pub cracks_at_peak: usize,
    pub ae_peak_stress_pre_peak_mpa: Option<f64>,
    pub ae_peak_stress_overall_mpa: Option<f64>,
    pub particles: usize,
    pub bonds: usize,
    pub floaters_removed: usize,
    pub porosity: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub steps: u64,
    pub genesis_steps: u64,
    pub timestep_s: f64,
    pub critical_timestep_s: f64,
    pub density_scaling: bool,
    pub platen_imbalance_max: f64,
    pub energy_ratio_max: f64,
    pub stop: String,
    pub warnings: Vec<String>,
    pub wall_s: f64,
    pub genesis_s: f64,
    pub test_s: f64,
    pub particle_steps_per_s: f64,
    pub threads: usize,
}

pub fn summary(scene: &Scene, out: &JobOutcome, wall_s: f64) -> Summary {
    let r = &out.results;
    Summary {
        scene: scene.name.clone(),
        seed: scene.seed,
        ucs_mpa: r.ucs / MPA,
        young_gpa: r.young_tangent / 1e9,
        young_secant_gpa: r.young_secant / 1e9,
        poisson: r.poisson,
        cis_mpa: r.cis.map(|v| v / MPA),
        cds_mpa: r.cds.map(|v| v / MPA),
        peak_strain: r.peak_strain,
        cracks_tensile: r.cracks_tensile,
        cracks_shear: r.cracks_shear,
        cracks_at_peak: r.cracks_at_peak,
        ae_peak_stress_pre_peak_mpa: r.ae_peak_stress_pre_peak.map(|v| v / MPA),
        ae_peak_stress_overall_mpa: r.ae_peak_stress_overall.map(|v| v / MPA),
        particles: out.specimen.model.particles.len(),
        bonds: out.specimen.bonds,
        floaters_removed: out.specimen.floaters_removed,
        porosity: out.specimen.porosity,
        width_m: out.specimen.width,
        height_m: out.specimen.height,
        steps: out.record.steps,
        genesis_steps: out.specimen.genesis_steps,
        timestep_s: out.dt,
        critical_timestep_s: out.critical_dt,
        density_scaling: false,
        platen_imbalance_max: r.platen_imbalance_max,
        energy_ratio_max: r.energy_ratio_max,
        stop: format!("{:?}", out.record.stop),
        warnings: out.warnings.clone(),
        wall_s,
        genesis_s: out.genesis_s,
        test_s: out.test_s,
        particle_steps_per_s: out.particle_steps_per_s,
        threads: rayon::current_num_threads(),
    }
}

pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

/// `curve.csv`: step, time_s, strain_axial, strain_lateral, stress_mpa, cracks_tensile,
/// cracks_shear, then the platen stresses and energies behind the quasi-static checks.
pub fn write_curve(path: &Path, curve: &[CurveRow]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record([
        "step",
        "time_s",
        "strain_axial",
        "strain_lateral",
        "stress_mpa",
        "cracks_tensile",
        "cracks_shear",
        "stress_top_mpa",
        "stress_bottom_mpa",
        "kinetic_energy_j",
        "strain_energy_j",
    ])?;
    for r in curve {
        w.write_record([
            r.step.to_string(),
            format!("{:.9e}", r.time_s),
            format!("{:.9e}", r.strain_axial),
            format!("{:.9e}", r.strain_lateral),
            format!("{:.6}", r.stress / MPA),
            r.cracks_tensile.to_string(),
            r.cracks_shear.to_string(),
            format!("{:.6}", r.stress_top / MPA),
            format!("{:.6}", r.stress_bottom / MPA),
            format!("{:.6e}", r.kinetic_energy),
            format!("{:.6e}", r.strain_energy),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// `cracks.csv`: step, x_m, y_m, kind, angle_deg, stress_mpa.
pub fn write_cracks(path: &Path, cracks: &[Crack]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(["step", "x_m", "y_m", "kind", "angle_deg", "stress_mpa"])?;
    for c in cracks {
        w.write_record([
            c.step.to_string(),
            format!("{:.9e}", c.pos.x),
            format!("{:.9e}", c.pos.y),
            c.kind.name().to_string(),
            format!("{:.4}", c.angle_deg),
            format!("{:.6}", c.stress / MPA),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// `ae.csv`: AE events per step window with the stress at the window's end.
pub fn write_ae(path: &Path, out: &JobOutcome) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(["step_start", "step_end", "events", "stress_mpa", "pre_peak"])?;
    for a in &out.results.ae_windows {
        w.write_record([
            a.step_start.to_string(),
            a.step_end.to_string(),
            a.events.to_string(),
            format!("{:.6}", a.stress / MPA),
            a.pre_peak.to_string(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

//! The scene: everything a run needs, read from a RON file and checked before anything is computed.
//!
//! Field names carry their unit (`_m`, `_mpa`, `_n_per_m`, `_m_s`), so a scene reads without this
//! page; the doc of every field gives its meaning and default. Defaults live only in the `Default`
//! impls below (and `Scene::default_seed`). Inside the program everything is SI: the conversions
//! from MPa happen in the accessor methods here, nowhere else.
//!
//! Parsing takes a string and a name for it (the file path) so that errors can say where they
//! are; reading the file is the caller's business.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The schema version this build reads.
pub const SCENE_VERSION: u32 = 1;

/// A scene that could not be used, with where and why.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// The text is not valid RON for this schema (syntax, unknown or missing field, wrong type).
    #[error("{file}:{line}:{col}: {message}")]
    Parse {
        file: String,
        line: usize,
        col: usize,
        message: String,
    },
    /// The scene parsed but a value is physically impossible or inconsistent.
    #[error("{file}: field `{field}` = {value}: {message}")]
    Invalid {
        file: String,
        field: String,
        value: String,
        message: String,
    },
}

/// One run: a specimen, its material, the solver settings and the laboratory test applied.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Schema version; must be 1.
    pub version: u32,
    /// Free text naming the scene in outputs. Default: empty.
    #[serde(default)]
    pub name: String,
    /// Seed of every random draw (placement, radii, bond strengths). Default: 1.
    #[serde(default = "Scene::default_seed")]
    pub seed: u64,
    /// Geometry and genesis of the bonded specimen.
    #[serde(default)]
    pub specimen: SpecimenSpec,
    /// Micro-parameters of the rock matrix (the seed paper's Table 1).
    #[serde(default)]
    pub material: Material,
    /// Time integration and neighbour search.
    #[serde(default)]
    pub solver: SolverSpec,
    /// The laboratory test: which one, and how it is driven and stopped.
    #[serde(default)]
    pub loading: Loading,
    /// Rock joints (smooth joints) in the specimen. Default: none.
    #[serde(default)]
    pub joints: JointsSpec,
    /// Variants of this scene for `rockdem sweep`. Default None.
    #[serde(default)]
    pub sweep: Option<SweepSpec>,
}

/// Rock joints and the smooth-joint law (seed paper Table 2).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct JointsSpec {
    /// A set of parallel joints across the whole specimen. Default None.
    pub layered: Option<LayeredSpec>,
    /// Joint normal stiffness per unit area of the contact section, Pa/m. Default 2.07e13: Table
    /// 2's 28e9 N/m read as Table 1's is (a particle stiffness, two in series: 14e9 N/m per
    /// contact, as stiff as a rock contact), over the mean section 2·min(R1,R2)·t ≈ 6.75e-4 m²
    /// of the default 10,000-particle specimen (see docs/joints.md).
    pub normal_stiffness_pa_per_m: f64,
    /// Joint shear stiffness per unit area, Pa/m. Default 2.07e13 (Table 2: kn = ks).
    pub shear_stiffness_pa_per_m: f64,
    /// Friction coefficient of the joint faces. Default 0.5 (Table 2).
    pub friction: f64,
    /// Dilation angle of sliding, degrees. Default 0.
    pub dilation_deg: f64,
    /// Joint bond tensile strength σc, MPa. Default 5.0 (Table 2; K = 5 % of 100 MPa).
    pub normal_strength_mpa: f64,
    /// Joint bond cohesion c, MPa. Default 6.575 (Table 2; S = 5 % of 131.5 MPa).
    pub shear_strength_mpa: f64,
    /// Joint bond friction angle φb in τ > c + σ·tan φb, degrees. Default 0 (Table 2 gives none).
    pub bond_friction_deg: f64,
    /// K = S as a fraction: if set, the joint bond strengths are this fraction of the rock's mean
    /// contact-bond strengths (Eqs. 1–2) and the two MPa values above are ignored. Default None.
    pub strength_ratio: Option<f64>,
}

impl Default for JointsSpec {
    fn default() -> Self {
        Self {
            layered: None,
            normal_stiffness_pa_per_m: 2.07e13,
            shear_stiffness_pa_per_m: 2.07e13,
            friction: 0.5,
            dilation_deg: 0.0,
            normal_strength_mpa: 5.0,
            shear_strength_mpa: 6.575,
            bond_friction_deg: 0.0,
            strength_ratio: None,
        }
    }
}

impl JointsSpec {
    /// The joint bond strengths (tensile, cohesion) in MPa, with K = S applied.
    pub fn strengths_mpa(&self, material: &Material) -> (f64, f64) {
        match self.strength_ratio {
            Some(k) => (
                k * material.bond_normal_mean_mpa,
                k * material.bond_shear_mean_mpa,
            ),
            None => (self.normal_strength_mpa, self.shear_strength_mpa),
        }
    }
}

/// Parallel joints at one angle and spacing.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LayeredSpec {
    /// Inclination θ of the joint planes from the horizontal (the platens), degrees,
    /// counter-clockwise: 0 = joints perpendicular to the load, 90 = parallel to it (the seed
    /// paper's and Cho et al.'s θ). Default 45.
    pub angle_deg: f64,
    /// Perpendicular distance between joints, m. Default 0.01 (the paper's 10 mm).
    pub spacing_m: f64,
    /// Shift of the set along its normal from the specimen centre, m. Default 0 (a joint through
    /// the centre).
    pub offset_m: f64,
}

impl Default for LayeredSpec {
    fn default() -> Self {
        Self {
            angle_deg: 45.0,
            spacing_m: 0.01,
            offset_m: 0.0,
        }
    }
}

/// A list of variants of the scene for `rockdem sweep`: one field, several values.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The field to vary, as a dotted path into the scene, e.g. `joints.strength_ratio` or
    /// `joints.layered.angle_deg`.
    pub field: String,
    /// Its values, one scenario each.
    pub values: Vec<f64>,
    /// How to label the field on plots, e.g. "K = S (%)". Default: the field path.
    #[serde(default)]
    pub label: Option<String>,
    /// Plot the field multiplied by this (e.g. 100 for a fraction shown in %). Default 1.
    #[serde(default = "SweepSpec::default_scale")]
    pub plot_scale: f64,
    /// Scenarios run at the same time. Default 2 (the cores of this machine kind).
    #[serde(default = "SweepSpec::default_parallel")]
    pub parallel: usize,
    /// Ranges reported by the paper, drawn on the plots: (observable, min, max), observable one
    /// of `ucs_mpa`, `young_gpa`, `cis_mpa`. Default none.
    #[serde(default)]
    pub reference: Vec<(String, f64, f64)>,
}

impl SweepSpec {
    fn default_scale() -> f64 {
        1.0
    }
    fn default_parallel() -> usize {
        2
    }
}

impl Scene {
    fn default_seed() -> u64 {
        1
    }
}

/// Specimen geometry and the PFC-style genesis procedure.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SpecimenSpec {
    /// Specimen width, m. Default 0.05 (the 50 mm × 100 mm UCS specimen).
    pub width_m: f64,
    /// Specimen height, m. Default 0.1.
    pub height_m: f64,
    /// Disk thickness t, m; forces per unit depth are forces for t = 1. Default 1.0 (as PFC2D).
    pub thickness_m: f64,
    /// Smallest radius Rmin, m. Default 0.275e-3 (about 10,000 particles in 50 × 100 mm).
    pub r_min_m: f64,
    /// Rmax / Rmin; radii are uniform in [Rmin, Rmax]. Default 1.66 (Table 1).
    pub r_max_over_r_min: f64,
    /// Target 2D porosity, 1 − Σ πR² / (W·H), in (0, 1). Default 0.1437 (Table 1).
    pub porosity: f64,
    /// Isotropic stress installed by the wall servo before bonding, MPa. Default 0.1.
    pub isotropic_stress_mpa: f64,
    /// Particles with fewer contacts than this are removed before bonding. Default 3.
    pub min_contacts: usize,
    /// Particle normal stiffness used while the packing is made, N/m; `None` takes the
    /// material's. The packing depends on it (through the dynamics of genesis), not on the
    /// strengths; calibration fixes it so that every iteration, and the calibrated scene, test
    /// the same packing. Default None.
    pub genesis_kn_n_per_m: Option<f64>,
}

impl Default for SpecimenSpec {
    fn default() -> Self {
        Self {
            width_m: 0.05,
            height_m: 0.1,
            thickness_m: 1.0,
            r_min_m: 0.275e-3,
            r_max_over_r_min: 1.66,
            porosity: 0.1437,
            isotropic_stress_mpa: 0.1,
            min_contacts: 3,
            genesis_kn_n_per_m: None,
        }
    }
}

/// Rock-matrix micro-parameters of the linear contact model with contact bonds (PFC convention).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Particle density, kg/m³. Default 2700 (Table 1).
    pub density_kg_m3: f64,
    /// Particle normal stiffness kn, N/m. The contact stiffness is the two particles' in series
    /// (kn/2 for equal particles), as PFC2D's linear model. Default 28e9 (Table 1).
    pub particle_kn_n_per_m: f64,
    /// kn / ks of the particles. Default 1.0 (Table 1).
    pub kn_over_ks: f64,
    /// Coulomb friction coefficient μ between particles. Default 0.8 (Table 1).
    pub friction: f64,
    /// Contact-bond normal (tensile) strength, mean, MPa, over the section 2·min(R1,R2)·t.
    /// Default 100 (Table 1).
    pub bond_normal_mean_mpa: f64,
    /// Contact-bond normal strength, standard deviation, MPa. Default 25 (Table 1).
    pub bond_normal_sd_mpa: f64,
    /// Contact-bond shear strength, mean, MPa, over the same section. Default 131.5 (Table 1).
    pub bond_shear_mean_mpa: f64,
    /// Contact-bond shear strength, standard deviation, MPa. Default 30 (Table 1).
    pub bond_shear_sd_mpa: f64,
    /// Wall (platen) normal stiffness, N/m; `None` takes the particle kn. Default None.
    pub wall_kn_n_per_m: Option<f64>,
    /// Friction coefficient between particles and platens. Default 0.0 (frictionless platens).
    pub platen_friction: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            density_kg_m3: 2700.0,
            particle_kn_n_per_m: 28.0e9,
            kn_over_ks: 1.0,
            friction: 0.8,
            bond_normal_mean_mpa: 100.0,
            bond_normal_sd_mpa: 25.0,
            bond_shear_mean_mpa: 131.5,
            bond_shear_sd_mpa: 30.0,
            wall_kn_n_per_m: None,
            platen_friction: 0.0,
        }
    }
}

impl Material {
    pub fn particle_ks(&self) -> f64 {
        self.particle_kn_n_per_m / self.kn_over_ks
    }
    pub fn wall_kn(&self) -> f64 {
        self.wall_kn_n_per_m.unwrap_or(self.particle_kn_n_per_m)
    }
    pub fn wall_ks(&self) -> f64 {
        self.wall_kn() / self.kn_over_ks
    }
}

/// Time integration and neighbour search.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    /// PFC local damping coefficient α in F_d = −α|F| sign(v), per degree of freedom, in [0, 1).
    /// Default 0.7.
    pub local_damping: f64,
    /// Time step = safety × the smallest critical step √(m/k_tran), √(I/k_rot), in (0, 1].
    /// Default 0.8.
    pub timestep_safety: f64,
    /// A fixed time step, s, instead of the automatic one; refused if above critical. Default None.
    pub fixed_timestep_s: Option<f64>,
    /// Verlet skin as a multiple of Rmin; neighbours are rebuilt when a particle has moved more
    /// than half of it. Default 0.4.
    pub skin_over_r_min: f64,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            local_damping: 0.7,
            timestep_safety: 0.8,
            fixed_timestep_s: None,
            skin_over_r_min: 0.4,
        }
    }
}

/// Which laboratory test the loading drives.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
pub enum TestKind {
    /// Uniaxial compression between rigid platens: bottom fixed, top driven down.
    #[default]
    Ucs,
}

/// How the test is driven, recorded and stopped.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Loading {
    /// The test. Default Ucs.
    pub test: TestKind,
    /// Top-platen speed, m/s (positive: closing). Default 0.1 (axial strain rate 1/s on 100 mm).
    pub platen_velocity_m_s: f64,
    /// Steps over which the platen speed ramps linearly from 0. Default 2000.
    pub ramp_steps: u64,
    /// The test stops once the post-peak stress falls below this fraction of the peak, in (0, 1).
    /// Default 0.7.
    pub stop_fraction: f64,
    /// Safety stop at this axial strain. Default 0.05.
    pub max_axial_strain: f64,
    /// One row of the stress–strain curve every this many steps. Default 50.
    pub record_every_steps: u64,
    /// Largest allowed |σ_top − σ_bottom| / σ_mean before the peak (quasi-static check).
    /// Default 0.05.
    pub platen_balance_tolerance: f64,
    /// Largest allowed kinetic / strain energy before the peak (quasi-static check).
    /// Default 0.01.
    pub energy_ratio_tolerance: f64,
}

impl Default for Loading {
    fn default() -> Self {
        Self {
            test: TestKind::Ucs,
            platen_velocity_m_s: 0.1,
            ramp_steps: 2000,
            stop_fraction: 0.7,
            max_axial_strain: 0.05,
            record_every_steps: 50,
            platen_balance_tolerance: 0.05,
            energy_ratio_tolerance: 0.01,
        }
    }
}

pub const MPA: f64 = 1.0e6;

impl Scene {
    /// Parses and validates a scene; `file` names the source in errors.
    pub fn from_ron_str(text: &str, file: &str) -> Result<Scene, SceneError> {
        let scene: Scene = ron::from_str(text).map_err(|e| SceneError::Parse {
            file: file.to_string(),
            line: e.span.start.line,
            col: e.span.start.col,
            message: e.code.to_string(),
        })?;
        scene.validate(file)?;
        Ok(scene)
    }

    /// The scene as RON text, with every field written out.
    pub fn to_ron_string(&self) -> String {
        let config = ron::ser::PrettyConfig::new().depth_limit(3);
        ron::ser::to_string_pretty(self, config).expect("a scene always serialises")
    }

    /// Checks every value that would make the physics impossible; the first failure is returned.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        let bad = |field: &str, value: String, message: &str| {
            Err(SceneError::Invalid {
                file: file.to_string(),
                field: field.to_string(),
                value,
                message: message.to_string(),
            })
        };
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(field, format!("{v}"), "must be a positive number")
            }
        };
        let non_negative = |field: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(field, format!("{v}"), "must be zero or positive")
            }
        };
        if self.version != SCENE_VERSION {
            return bad(
                "version",
                self.version.to_string(),
                "this build reads scene version 1",
            );
        }
        let s = &self.specimen;
        positive("specimen.width_m", s.width_m)?;
        positive("specimen.height_m", s.height_m)?;
        positive("specimen.thickness_m", s.thickness_m)?;
        positive("specimen.r_min_m", s.r_min_m)?;
        if !(s.r_max_over_r_min.is_finite() && s.r_max_over_r_min >= 1.0) {
            return bad(
                "specimen.r_max_over_r_min",
                format!("{}", s.r_max_over_r_min),
                "Rmax must not be smaller than Rmin (ratio >= 1)",
            );
        }
        if !(s.porosity > 0.0 && s.porosity < 1.0) {
            return bad(
                "specimen.porosity",
                format!("{}", s.porosity),
                "porosity must lie strictly between 0 and 1",
            );
        }
        let r_max = s.r_min_m * s.r_max_over_r_min;
        if 4.0 * r_max > s.width_m.min(s.height_m) {
            return bad(
                "specimen.r_min_m",
                format!("{}", s.r_min_m),
                "particles are too large for the specimen (need at least two diameters across)",
            );
        }
        let approx_count = (1.0 - s.porosity) * s.width_m * s.height_m
            / (std::f64::consts::PI * s.r_min_m * s.r_min_m * 1.8);
        if approx_count > 5.0e6 {
            return bad(
                "specimen.r_min_m",
                format!("{}", s.r_min_m),
                "more than 5 million particles would be generated",
            );
        }
        non_negative("specimen.isotropic_stress_mpa", s.isotropic_stress_mpa)?;
        if let Some(k) = s.genesis_kn_n_per_m {
            positive("specimen.genesis_kn_n_per_m", k)?;
        }
        let m = &self.material;
        positive("material.density_kg_m3", m.density_kg_m3)?;
        positive("material.particle_kn_n_per_m", m.particle_kn_n_per_m)?;
        positive("material.kn_over_ks", m.kn_over_ks)?;
        non_negative("material.friction", m.friction)?;
        non_negative("material.bond_normal_mean_mpa", m.bond_normal_mean_mpa)?;
        non_negative("material.bond_normal_sd_mpa", m.bond_normal_sd_mpa)?;
        non_negative("material.bond_shear_mean_mpa", m.bond_shear_mean_mpa)?;
        non_negative("material.bond_shear_sd_mpa", m.bond_shear_sd_mpa)?;
        if let Some(k) = m.wall_kn_n_per_m {
            positive("material.wall_kn_n_per_m", k)?;
        }
        non_negative("material.platen_friction", m.platen_friction)?;
        let v = &self.solver;
        if !(v.local_damping >= 0.0 && v.local_damping < 1.0) {
            return bad(
                "solver.local_damping",
                format!("{}", v.local_damping),
                "local damping must lie in [0, 1)",
            );
        }
        if !(v.timestep_safety > 0.0 && v.timestep_safety <= 1.0) {
            return bad(
                "solver.timestep_safety",
                format!("{}", v.timestep_safety),
                "the safety factor must lie in (0, 1]",
            );
        }
        if let Some(dt) = v.fixed_timestep_s {
            positive("solver.fixed_timestep_s", dt)?;
            // The stiffest possible situation for the lightest particle: the particle stiffness
            // itself (a rigid neighbour). A fixed step above this bound is unstable for certain;
            // the run re-checks it against the actual contacts once the specimen exists.
            let m_min =
                m.density_kg_m3 * std::f64::consts::PI * s.r_min_m * s.r_min_m * s.thickness_m;
            let bound = (m_min / m.particle_kn_n_per_m.max(m.particle_ks())).sqrt();
            if dt > bound {
                return bad(
                    "solver.fixed_timestep_s",
                    format!("{dt}"),
                    &format!("the time step is above the critical step {bound:.3e} s"),
                );
            }
        }
        positive("solver.skin_over_r_min", v.skin_over_r_min)?;
        let l = &self.loading;
        positive("loading.platen_velocity_m_s", l.platen_velocity_m_s)?;
        if !(l.stop_fraction > 0.0 && l.stop_fraction < 1.0) {
            return bad(
                "loading.stop_fraction",
                format!("{}", l.stop_fraction),
                "must lie strictly between 0 and 1",
            );
        }
        positive("loading.max_axial_strain", l.max_axial_strain)?;
        if l.record_every_steps == 0 {
            return bad(
                "loading.record_every_steps",
                "0".into(),
                "must be at least 1",
            );
        }
        positive(
            "loading.platen_balance_tolerance",
            l.platen_balance_tolerance,
        )?;
        positive("loading.energy_ratio_tolerance", l.energy_ratio_tolerance)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_minimal_scene_takes_the_documented_defaults() {
        let s = Scene::from_ron_str("Scene(version: 1)", "min.ron").unwrap();
        assert_eq!(s.seed, 1);
        assert_eq!(s.specimen.r_max_over_r_min, 1.66);
        assert_eq!(s.specimen.porosity, 0.1437);
        assert_eq!(s.material.particle_kn_n_per_m, 28.0e9);
        assert_eq!(s.material.bond_shear_mean_mpa, 131.5);
        assert_eq!(s.solver.local_damping, 0.7);
        assert_eq!(s.loading.stop_fraction, 0.7);
    }

    #[test]
    fn a_scene_survives_a_round_trip_through_ron() {
        let mut s = Scene::from_ron_str("Scene(version: 1)", "min.ron").unwrap();
        s.material.wall_kn_n_per_m = Some(1.0e10);
        let back = Scene::from_ron_str(&s.to_ron_string(), "back.ron").unwrap();
        assert_eq!(s, back);
    }
}

//! The representative elementary volume (REV): the specimen size beyond which a rock mass's
//! measured behaviour stops depending on the specimen's size and on where and how it was cut.
//!
//! Two criteria, as the seed paper judges the REV twice (Section 3.3):
//! - **From properties** (E, UCS or CIS): at each size there are samples over orientations and
//!   network realisations. The REV is the smallest size from which on, for every larger size,
//!   (a) the mean changes from one size to the next by at most `mean_tolerance` of the smaller
//!   size's mean, and (b) the coefficient of variation of the samples is at most
//!   `spread_tolerance`. Both must hold at every size from the REV up, so a series that settles
//!   and then wanders again has its REV after the wandering.
//! - **From failure patterns**: at each size, the patterns of the different orientations compared
//!   pairwise with `pattern::similarity`. The REV is the smallest size from which on the mean
//!   pairwise similarity is at least `similarity_threshold` at every larger size.
//!
//! A size is an REV only if at least one larger size confirms it. `None` means the tested sizes
//! do not reach an REV under the criterion.

pub use crate::lab_test::dfn::mean_sd;
#[cfg(feature = "plots")]
pub mod plots;
pub mod report;

use crate::lab_test::measurement::f64_nan;
use crate::lab_test::pattern::{similarity, FailurePattern};
use crate::scene::{RevCriteria, Scene};
use serde::{Deserialize, Serialize};

/// One specimen of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct RevScenario {
    pub size_m: f64,
    pub orientation_deg: f64,
    /// 0-based.
    pub realisation: usize,
    /// Particles per specimen, about.
    pub particles: usize,
    /// Folder name: `s01.50m_o030_r1`.
    pub name: String,
    pub scene: Scene,
}

/// The study's specimens, size by size, realisation by realisation, orientation by orientation.
/// Each is the base scene with: a square specimen of the size; Rmin such that it holds about
/// `particles` disks (`SpecimenSpec::r_min_for`: from the mean disk area of the size distribution);
/// the study's platen speed; the joint stiffness per area scaled with 1/Rmin (so a joint contact
/// stays as stiff as at the base resolution); a network domain just large enough for the cut
/// at any rotation (the diagonal, plus two mean trace lengths so traces that end near the edge
/// are drawn whole); the rotation; and a seed per (size, realisation), the same for every
/// orientation of a size, so the orientations of a size cut one network.
pub fn scenarios(base: &Scene) -> Vec<RevScenario> {
    let Some(spec) = &base.rev else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (k, &size) in spec.sizes_m.iter().enumerate() {
        let particles = particles_at(base, spec, size);
        for r in 0..spec.realisations {
            for &theta in &spec.orientations_deg {
                out.push(RevScenario {
                    size_m: size,
                    orientation_deg: theta,
                    realisation: r,
                    particles,
                    name: format!("s{size:05.2}m_o{:03.0}_r{}", theta, r + 1),
                    scene: specimen(base, spec, size, k, r, theta, particles),
                });
            }
        }
    }
    out
}

/// The particles of a specimen of `size`: the study's `particles`, or with `grains_per_spacing`
/// at least enough that that many mean grain diameters (Rmin + Rmax) fit across the smallest mean
/// spacing of the network's sets.
pub fn particles_at(base: &Scene, spec: &crate::scene::RevSpec, size: f64) -> usize {
    match (spec.grains_per_spacing, smallest_mean_spacing(base)) {
        (Some(g), Some(spacing)) if spacing.is_finite() => {
            let mut at = base.specimen.clone();
            at.r_min_m = spacing / g / (1.0 + at.r_max_over_r_min);
            spec.particles
                .max(at.particles_in(size * size).round() as usize)
        }
        _ => spec.particles,
    }
}

/// The smallest mean spacing of the scene's joint sets, m (None without a network; infinite
/// with no sets).
fn smallest_mean_spacing(base: &Scene) -> Option<f64> {
    base.dfn.as_ref().map(|d| {
        d.sets
            .iter()
            .map(|s| s.spacing_m.mean)
            .fold(f64::INFINITY, f64::min)
    })
}

/// The resolution check's specimens: its size at each particle count, every realisation and
/// orientation. Where the size is one of the study's, the networks are that size's (same seeds;
/// the network has its own random stream, so it does not change with the packing).
pub fn resolution_scenarios(base: &Scene) -> Vec<RevScenario> {
    let Some(spec) = &base.rev else {
        return Vec::new();
    };
    let Some(check) = &spec.resolution else {
        return Vec::new();
    };
    let size = check.size_m;
    let k = spec
        .sizes_m
        .iter()
        .position(|&s| s == size)
        .unwrap_or(spec.sizes_m.len());
    let mut out = Vec::new();
    for &n in &check.particles {
        for r in 0..spec.realisations {
            for &theta in &spec.orientations_deg {
                out.push(RevScenario {
                    size_m: size,
                    orientation_deg: theta,
                    realisation: r,
                    particles: n,
                    name: format!(
                        "resolution/s{size:05.2}m_p{n:06}_o{:03.0}_r{}",
                        theta,
                        r + 1
                    ),
                    scene: specimen(base, spec, size, k, r, theta, n),
                });
            }
        }
    }
    out
}

/// One specimen of the study: the base scene cut to `size` at rotation `theta`, with about
/// `particles` disks, the network of seed index `k` and realisation `r`.
fn specimen(
    base: &Scene,
    spec: &crate::scene::RevSpec,
    size: f64,
    k: usize,
    r: usize,
    theta: f64,
    particles: usize,
) -> Scene {
    let longest = base
        .dfn
        .as_ref()
        .map(|d| {
            d.sets
                .iter()
                .map(|s| s.trace_length_m.mean)
                .fold(0.0, f64::max)
        })
        .unwrap_or(0.0);
    let mut scene = base.clone();
    scene.rev = None;
    scene.sweep = None;
    scene.seed = base.seed.wrapping_add(1000 * k as u64 + r as u64);
    scene.specimen.width_m = size;
    scene.specimen.height_m = size;
    scene.specimen.r_min_m = scene.specimen.r_min_for(size * size, particles);
    scene.loading.platen_velocity_m_s = spec.platen_velocity_m_s;
    // The joint stiffness is per unit area of a contact's section (2·min R·t), which grows with
    // the grains: scaled by Rmin_base / Rmin, a joint contact keeps the stiffness in N/m it has
    // at the base scene's resolution (as stiff as a grain contact, the reading of Table 2),
    // instead of stiffening with the grain size.
    let scale = base.specimen.r_min_m / scene.specimen.r_min_m;
    scene.joints.normal_stiffness_pa_per_m *= scale;
    scene.joints.shear_stiffness_pa_per_m *= scale;
    if let Some(d) = scene.dfn.as_mut() {
        let side = size * std::f64::consts::SQRT_2 + 2.0 * longest;
        d.domain_m = (side, side);
        d.specimen_rotation_deg = theta;
        d.import = true;
    }
    scene.name = format!(
        "{} {size} m θ={theta}° r{} ({particles} particles)",
        base.name,
        r + 1
    );
    scene
}

/// The uniaxial strength of a rock mass by the generalised Hoek–Brown criterion (Hoek, Carranza-
/// Torres & Corkum 2002, undisturbed, D = 0): σcm = σci·s^a with s = exp((GSI − 100)/9) and
/// a = 1/2 + (e^(−GSI/15) − e^(−20/3))/6. An empirical yardstick for a jointed mass, from the
/// intact strength and the Geological Strength Index.
pub fn hoek_brown_mass_ucs(intact_ucs: f64, gsi: f64) -> f64 {
    let s = ((gsi - 100.0) / 9.0).exp();
    let a = 0.5 + ((-gsi / 15.0).exp() - (-20.0f64 / 3.0).exp()) / 6.0;
    intact_ucs * s.powf(a)
}

/// The UCS of one size by orientation (the paper's Fig. 16): mean and sd over realisations per
/// orientation, the principal direction (the strongest orientation) and the anisotropy ratio.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirectionalUcs {
    pub size_m: f64,
    /// (orientation °, mean MPa, sd MPa, samples).
    pub by_orientation: Vec<(f64, f64, f64, usize)>,
    /// Orientation of the largest mean UCS, °.
    pub principal_deg: f64,
    pub min_mpa: f64,
    pub max_mpa: f64,
    /// max / min of the orientation means.
    pub ratio: f64,
}

/// The directional UCS of `size` from the rows, or None when no row has that size.
pub fn directional_ucs(rows: &[RevRow], size: f64) -> Option<DirectionalUcs> {
    let mut thetas: Vec<f64> = rows
        .iter()
        .filter(|r| r.size_m == size)
        .map(|r| r.orientation_deg)
        .collect();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    let by_orientation: Vec<(f64, f64, f64, usize)> = thetas
        .iter()
        .map(|&t| {
            let v: Vec<f64> = rows
                .iter()
                .filter(|r| r.size_m == size && r.orientation_deg == t && r.ucs_mpa.is_finite())
                .map(|r| r.ucs_mpa)
                .collect();
            let (m, sd) = mean_sd(&v);
            (t, m, sd, v.len())
        })
        .filter(|b| b.3 > 0)
        .collect();
    let max = by_orientation.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let min = by_orientation.iter().min_by(|a, b| a.1.total_cmp(&b.1))?;
    Some(DirectionalUcs {
        size_m: size,
        principal_deg: max.0,
        min_mpa: min.1,
        max_mpa: max.1,
        ratio: max.1 / min.1,
        by_orientation,
    })
}

/// One finished specimen, as rev.csv has it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RevRow {
    pub size_m: f64,
    pub orientation_deg: f64,
    pub realisation: usize,
    pub particles: usize,
    /// The 40–60 % tangent (the study's E).
    pub young_gpa: f64,
    pub ucs_mpa: f64,
    pub cis_mpa: f64,
    /// The secant at 50 % and the tangent over 70–95 % of the peak, the other readings of E.
    #[serde(default)]
    pub young_secant_gpa: f64,
    #[serde(default)]
    pub young_upper_gpa: f64,
    /// Share of the contacts across joints, and contacts per particle: how far the specimen
    /// is still rock at its resolution.
    #[serde(default)]
    pub joint_contact_fraction: f64,
    #[serde(default)]
    pub coordination: f64,
    /// The specimen's Rmin, m: its resolution (`rev.particles`, `rev.grains_per_spacing`).
    #[serde(default)]
    pub r_min_m: f64,
    /// The platen imbalance before the peak, over every checked row and outside load releases
    /// (the balance check, `lab_test::quasi_static`): whether the specimen was loaded
    /// quasi-statically.
    #[serde(default)]
    pub platen_imbalance_max: f64,
    #[serde(default = "f64_nan")]
    pub platen_imbalance_loading_max: f64,
    pub cracks_tensile: usize,
    pub cracks_shear: usize,
    pub cracks_joint_tensile: usize,
    pub cracks_joint_shear: usize,
}

/// Per property: the samples of each size and the REV they give.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PropertyRev {
    pub property: String,
    /// (size, mean, sd, samples) per size.
    pub by_size: Vec<(f64, f64, f64, usize)>,
    pub rev_m: Option<f64>,
}

/// The REV of each property (E, UCS, CIS) from the rows.
pub fn property_revs(rows: &[RevRow], c: &RevCriteria) -> Vec<PropertyRev> {
    let mut sizes: Vec<f64> = rows.iter().map(|r| r.size_m).collect();
    sizes.sort_by(f64::total_cmp);
    sizes.dedup();
    type Getter = fn(&RevRow) -> f64;
    let props: [(&str, Getter); 3] = [
        ("young_gpa", |r| r.young_gpa),
        ("ucs_mpa", |r| r.ucs_mpa),
        ("cis_mpa", |r| r.cis_mpa),
    ];
    props
        .iter()
        .map(|(name, get)| {
            let series: Vec<SizeSamples> = sizes
                .iter()
                .map(|&s| SizeSamples {
                    size_m: s,
                    values: rows
                        .iter()
                        .filter(|r| r.size_m == s)
                        .map(get)
                        .filter(|v| v.is_finite())
                        .collect(),
                })
                .collect();
            PropertyRev {
                property: name.to_string(),
                by_size: series
                    .iter()
                    .map(|x| {
                        let (m, sd) = mean_sd(&x.values);
                        (x.size_m, m, sd, x.values.len())
                    })
                    .collect(),
                rev_m: property_rev(&series, c),
            }
        })
        .collect()
}

/// One size's samples of a property.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeSamples {
    pub size_m: f64,
    pub values: Vec<f64>,
}

/// The REV by the property criterion, over sizes given in any order.
pub fn property_rev(series: &[SizeSamples], c: &RevCriteria) -> Option<f64> {
    let mut s: Vec<&SizeSamples> = series.iter().filter(|s| !s.values.is_empty()).collect();
    s.sort_by(|a, b| a.size_m.total_cmp(&b.size_m));
    let stats: Vec<(f64, f64, f64)> = s
        .iter()
        .map(|x| {
            let (m, sd) = mean_sd(&x.values);
            (x.size_m, m, sd / m.abs().max(1e-300))
        })
        .collect();
    // ok[k]: size k meets the spread limit, and its mean is within the tolerance of the next
    // size's (the largest size has no next: the spread alone).
    let ok: Vec<bool> = (0..stats.len())
        .map(|k| {
            let (_, m, cv) = stats[k];
            let steady = match stats.get(k + 1) {
                Some(&(_, next, _)) => (next - m).abs() <= c.mean_tolerance * m.abs(),
                None => true,
            };
            cv <= c.spread_tolerance && steady
        })
        .collect();
    first_of_tail(&ok).map(|k| stats[k].0)
}

/// Mean pairwise similarity of a set of patterns (1 for fewer than two).
pub fn mean_pairwise_similarity(patterns: &[FailurePattern]) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for i in 0..patterns.len() {
        for j in i + 1..patterns.len() {
            sum += similarity(&patterns[i], &patterns[j]);
            n += 1;
        }
    }
    if n == 0 {
        1.0
    } else {
        sum / n as f64
    }
}

/// The REV by the failure-pattern criterion: (size, mean pairwise similarity) per size.
pub fn pattern_rev(similarities: &[(f64, f64)], c: &RevCriteria) -> Option<f64> {
    let mut s = similarities.to_vec();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ok: Vec<bool> = s
        .iter()
        .map(|(_, sim)| *sim >= c.similarity_threshold)
        .collect();
    first_of_tail(&ok).map(|k| s[k].0)
}

/// The first index from which every entry is true — if at least two are (a size is an REV only
/// when a larger one confirms it).
fn first_of_tail(ok: &[bool]) -> Option<usize> {
    let mut first = None;
    for (k, &good) in ok.iter().enumerate().rev() {
        if !good {
            break;
        }
        first = Some(k);
    }
    first.filter(|&k| k + 1 < ok.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::bonds::CrackKind;
    use crate::lab_test::pattern::CrackMark;
    use glam::DVec2;

    /// A synthetic scale effect with a known REV: the mean falls as 1 + 2·e^(−s) towards 1 and
    /// the coefficient of variation shrinks as 0.45/s (three samples m − d, m, m + d have sample
    /// sd d). With 5 % on the mean step and 10 % on the spread: the spread passes from 5 m on
    /// (0.09; 0.1125 at 4 m), the mean step from 4 m on (4 → 5 m: 2.2 %; 3 → 4 m: 5.7 %).
    #[test]
    fn property_rev_of_a_known_series() {
        let series: Vec<SizeSamples> = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0]
            .iter()
            .map(|&s: &f64| {
                let m = 1.0 + 2.0 * (-s).exp();
                let d = 0.45 / s * m;
                SizeSamples {
                    size_m: s,
                    values: vec![m - d, m, m + d],
                }
            })
            .collect();
        for s in &series {
            let (m, sd) = mean_sd(&s.values);
            assert!((sd / m - 0.45 / s.size_m).abs() < 1e-9, "{}", s.size_m);
        }
        let c = RevCriteria::default();
        assert_eq!(property_rev(&series, &c), Some(5.0));
        // Looser spread: the mean criterion alone decides, so 4 m.
        let loose = RevCriteria {
            spread_tolerance: 1.0,
            ..c
        };
        assert_eq!(property_rev(&series, &loose), Some(4.0));
        // A series that wanders again at the largest size has no REV below it.
        let mut wander = series.clone();
        wander
            .last_mut()
            .unwrap()
            .values
            .iter_mut()
            .for_each(|v| *v *= 1.3);
        assert_eq!(property_rev(&wander, &c), None);
    }

    /// The study's specimens: every size × realisation × orientation, the orientations of a size
    /// and realisation sharing one seed, the particle budget kept, and a joint contact's
    /// stiffness (per-area value × section ∝ Rmin) the same at every size.
    #[test]
    fn scenarios_keep_the_particle_budget_and_the_joint_contact_stiffness() {
        let base = tiny_rev();
        let runs = scenarios(&base);
        assert_eq!(runs.len(), 3 * 2);
        let k0 = base.joints.normal_stiffness_pa_per_m * base.specimen.r_min_m;
        for r in &runs {
            let s = &r.scene;
            let k = s.joints.normal_stiffness_pa_per_m * s.specimen.r_min_m;
            assert!((k / k0 - 1.0).abs() < 1e-12);
            let n = s
                .specimen
                .particles_in(s.specimen.width_m * s.specimen.height_m);
            assert!((n / 250.0 - 1.0).abs() < 1e-9, "{n}");
            assert_eq!(
                s.dfn.as_ref().unwrap().specimen_rotation_deg,
                r.orientation_deg
            );
            assert!(s.rev.is_none());
        }
        assert_eq!(
            runs[0].scene.seed, runs[1].scene.seed,
            "orientations of a size share a network"
        );
        assert_ne!(runs[0].scene.seed, runs[2].scene.seed, "sizes do not");
    }

    /// Against values worked by hand: GSI 100 is the intact rock (s = 1); GSI 50: s = e^(−50/9)
    /// = 0.0038659, a = 0.505734, s^a = 0.060227.
    #[test]
    fn hoek_brown_mass_strength() {
        assert!((hoek_brown_mass_ucs(132.3, 100.0) - 132.3).abs() < 1e-9);
        let v = hoek_brown_mass_ucs(132.3, 50.0) / 132.3;
        assert!((v - 0.060227).abs() < 1e-6, "{v}");
        assert!(hoek_brown_mass_ucs(1.0, 60.0) > hoek_brown_mass_ucs(1.0, 50.0));
    }

    #[test]
    fn the_quasi_static_tally_counts_the_loadings_failures_apart_from_the_releases() {
        let with = |size: f64, all: f64, loading: f64| RevRow {
            platen_imbalance_max: all,
            platen_imbalance_loading_max: loading,
            ..row(size, 0.0, 1, 1.0)
        };
        let rows = [
            with(1.0, 0.03, 0.03),     // within
            with(1.0, 0.10, 0.02),     // past only at a release
            with(1.0, 0.08, 0.06),     // failed while loading
            with(1.0, 0.07, f64::NAN), // a run from before the split keeps its verdict
            with(2.0, 0.01, 0.01),
        ];
        let t = super::report::quasi_static_by_size(&rows, &[1.0, 2.0], 0.05);
        assert_eq!((t[0].specimens, t[0].failed_loading), (4, 2));
        assert_eq!(t[0].past_at_releases_only, 1);
        assert_eq!((t[0].worst_loading, t[0].worst), (0.06, 0.10));
        assert_eq!(
            (
                t[1].specimens,
                t[1].failed_loading,
                t[1].past_at_releases_only
            ),
            (1, 0, 0)
        );
    }

    fn row(size: f64, theta: f64, r: usize, ucs: f64) -> RevRow {
        RevRow {
            size_m: size,
            orientation_deg: theta,
            realisation: r,
            particles: 100,
            young_gpa: 1.0,
            ucs_mpa: ucs,
            cis_mpa: ucs / 2.0,
            young_secant_gpa: 1.0,
            young_upper_gpa: 1.0,
            joint_contact_fraction: 0.0,
            coordination: 4.0,
            platen_imbalance_max: 0.0,
            platen_imbalance_loading_max: 0.0,
            r_min_m: 0.01,
            cracks_tensile: 0,
            cracks_shear: 0,
            cracks_joint_tensile: 0,
            cracks_joint_shear: 0,
        }
    }

    #[test]
    fn directional_ucs_finds_the_strongest_rotation_and_the_ratio() {
        let mut rows = Vec::new();
        for (theta, ucs) in [(0.0, 10.0), (60.0, 40.0), (120.0, 20.0)] {
            rows.push(row(6.0, theta, 1, ucs - 1.0));
            rows.push(row(6.0, theta, 2, ucs + 1.0));
            rows.push(row(9.0, theta, 1, 99.0));
        }
        let d = directional_ucs(&rows, 6.0).unwrap();
        assert_eq!(d.by_orientation.len(), 3);
        assert_eq!(d.principal_deg, 60.0);
        assert!((d.max_mpa - 40.0).abs() < 1e-12 && (d.min_mpa - 10.0).abs() < 1e-12);
        assert!((d.ratio - 4.0).abs() < 1e-12);
        // Sample sd of 39 and 41.
        assert!((d.by_orientation[1].2 - 2f64.sqrt()).abs() < 1e-12);
        assert!(directional_ucs(&rows, 3.0).is_none());
    }

    fn tiny_rev() -> Scene {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/tiny_rev.ron"),
        )
        .unwrap();
        Scene::from_ron_str(&text, "tiny_rev.ron").unwrap()
    }

    /// The resolution check cuts the same size at each particle count, with the study's seed
    /// for that size, so the networks are the study's.
    #[test]
    fn resolution_check_reuses_the_study_networks() {
        let mut base = tiny_rev();
        base.rev.as_mut().unwrap().resolution = None;
        assert!(resolution_scenarios(&base).is_empty());
        let size = base.rev.as_ref().unwrap().sizes_m[1];
        base.rev.as_mut().unwrap().resolution = Some(crate::scene::ResolutionCheck {
            size_m: size,
            particles: vec![100, 400],
        });
        let study = scenarios(&base);
        let check = resolution_scenarios(&base);
        assert_eq!(check.len(), 2 * study.len() / 3);
        let same_size: Vec<&RevScenario> = study.iter().filter(|s| s.size_m == size).collect();
        for c in &check {
            assert!(c.name.starts_with("resolution/"));
            assert_eq!(c.scene.seed, same_size[0].scene.seed);
            let ratio = c.scene.specimen.r_min_m / same_size[0].scene.specimen.r_min_m;
            let expect = (250.0 / c.particles as f64).sqrt();
            assert!((ratio / expect - 1.0).abs() < 1e-12);
        }
    }

    /// With `grains_per_spacing`, the mean grain diameter Rmin + Rmax of every specimen past the
    /// floor's size is the smallest mean spacing over g; below it the floor holds, and Rmin is
    /// the study's as before.
    #[test]
    fn the_resolution_tied_to_the_rock_keeps_the_grain_size() {
        let mut base = tiny_rev();
        // A rule coarser than the floor everywhere leaves the study as it was, to the bit.
        let before = scenarios(&base);
        base.rev.as_mut().unwrap().grains_per_spacing = Some(0.1);
        let coarse = scenarios(&base);
        assert_eq!(coarse.len(), before.len());
        for (a, b) in coarse.iter().zip(&before) {
            assert_eq!((a.particles, &a.scene), (b.particles, &b.scene));
        }
        let spacing = smallest_mean_spacing(&base).unwrap();
        let q = base.specimen.r_max_over_r_min;
        let spec = base.rev.as_mut().unwrap();
        spec.sizes_m = vec![0.01, 4.0, 8.0];
        spec.particles = 60;
        spec.grains_per_spacing = Some(3.0);
        let study = scenarios(&base);
        assert_eq!(
            study[0].particles, 60,
            "the floor holds at the smallest size"
        );
        let large: Vec<&RevScenario> = study.iter().filter(|s| s.size_m > 1.0).collect();
        for s in &large {
            let d = s.scene.specimen.r_min_m * (1.0 + q);
            assert!(
                (spacing / d / 3.0 - 1.0).abs() < 1e-3,
                "{} m: {d}",
                s.size_m
            );
        }
        let (n4, n8) = (
            large[0].particles as f64,
            large.last().unwrap().particles as f64,
        );
        assert!((n8 / n4 / 4.0 - 1.0).abs() < 1e-3, "{n4} {n8}");
    }

    fn pattern(angle: f64, n: usize) -> FailurePattern {
        FailurePattern {
            lo: DVec2::ZERO,
            hi: DVec2::ONE,
            cracks: (0..n)
                .map(|k| CrackMark {
                    pos: DVec2::new((k as f64 + 0.5) / n as f64, (k as f64 + 0.5) / n as f64),
                    angle_deg: angle,
                    kind: CrackKind::Tensile,
                })
                .collect(),
        }
    }

    #[test]
    fn pattern_rev_is_where_orientations_stop_mattering() {
        // Alike patterns score 1, a pattern at another angle in the same places scores lower.
        let same = [pattern(30.0, 40), pattern(30.0, 40), pattern(30.0, 40)];
        assert!((mean_pairwise_similarity(&same) - 1.0).abs() < 1e-12);
        let differ = [pattern(30.0, 40), pattern(120.0, 40)];
        assert!(mean_pairwise_similarity(&differ) < 0.75);
        let sims = [(1.0, 0.4), (2.0, 0.6), (6.0, 0.8), (9.0, 0.82), (13.0, 0.9)];
        assert_eq!(pattern_rev(&sims, &RevCriteria::default()), Some(6.0));
        let late = [(1.0, 0.9), (2.0, 0.6), (6.0, 0.7), (9.0, 0.8), (13.0, 0.9)];
        assert_eq!(pattern_rev(&late, &RevCriteria::default()), Some(9.0));
        assert_eq!(pattern_rev(&[(13.0, 0.5)], &RevCriteria::default()), None);
    }
}

//! The REV study's report, from the finished runs: `rev.csv` and `resolution.csv` (one row a
//! specimen), the REV by each property and by failure patterns, the directional UCS, the
//! resolution check and the Hoek–Brown comparison (`rev.json`), and the pictures.

use super::{
    directional_ucs, hoek_brown_mass_ucs, mean_pairwise_similarity, mean_sd, pattern_rev,
    property_revs, DirectionalUcs, PropertyRev, RevRow, RevScenario,
};
use crate::io::error::{CsvOut, FileError};
use crate::io::output::{read_pattern, read_summary, write_json};
use crate::scene::{RevCriteria, RevSpec, Scene};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

type Result<T, E = FileError> = std::result::Result<T, E>;

/// `rev.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RevReport {
    pub criteria: RevCriteria,
    /// E, UCS, CIS in that order.
    pub properties: Vec<PropertyRev>,
    /// (size m, mean pairwise similarity of the failure patterns across orientations).
    pub pattern_similarity_by_size: Vec<(f64, f64)>,
    pub pattern_rev_m: Option<f64>,
    pub directional_ucs: Vec<LabelledDirectionalUcs>,
    pub resolution: Vec<ResolutionEntry>,
    pub hoek_brown_mass_ucs_mpa: Option<Vec<HoekBrownMass>>,
    /// Per size, how many specimens failed the platen-balance check while loading, and how many
    /// more went past its tolerance only at load releases.
    pub quasi_static_by_size: Vec<QuasiStaticTally>,
    pub paper: PaperRev,
    pub runs: usize,
    pub wall_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct LabelledDirectionalUcs {
    pub label: String,
    pub ucs: DirectionalUcs,
}

/// The resolution check at one particle count: mean and sd over orientations and realisations.
#[derive(Debug, Clone, Serialize)]
pub struct ResolutionEntry {
    pub size_m: f64,
    pub particles_requested: usize,
    pub particles_mean: f64,
    pub young_gpa: [f64; 2],
    pub ucs_mpa: [f64; 2],
    pub cis_mpa: [f64; 2],
    pub specimens: usize,
}

/// The platen-balance check over one size's specimens (`lab_test::quasi_static`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuasiStaticTally {
    pub size_m: f64,
    pub specimens: usize,
    /// Specimens whose platens disagreed past the tolerance while loading: not quasi-static.
    pub failed_loading: usize,
    /// Specimens within it while loading whose platens disagreed past it at load releases.
    pub past_at_releases_only: usize,
    /// The worst imbalance while loading, and at releases.
    pub worst_loading: f64,
    pub worst: f64,
}

/// The tally per size of `rows`, against the balance `tolerance`.
pub fn quasi_static_by_size(
    rows: &[RevRow],
    sizes: &[f64],
    tolerance: f64,
) -> Vec<QuasiStaticTally> {
    sizes
        .iter()
        .map(|&size| {
            let of_size: Vec<&RevRow> = rows.iter().filter(|r| r.size_m == size).collect();
            // A run from before the split (NaN) keeps the verdict of its whole-curve reading.
            let failed = |r: &&&RevRow| {
                r.platen_imbalance_loading_max > tolerance
                    || (r.platen_imbalance_loading_max.is_nan()
                        && r.platen_imbalance_max > tolerance)
            };
            QuasiStaticTally {
                size_m: size,
                specimens: of_size.len(),
                failed_loading: of_size.iter().filter(failed).count(),
                past_at_releases_only: of_size
                    .iter()
                    .filter(|r| !failed(r) && r.platen_imbalance_max > tolerance)
                    .count(),
                worst_loading: of_size
                    .iter()
                    .map(|r| r.platen_imbalance_loading_max)
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max),
                worst: of_size
                    .iter()
                    .map(|r| r.platen_imbalance_max)
                    .fold(0.0, f64::max),
            }
        })
        .collect()
}

/// The rock mass's UCS by the Hoek–Brown criterion at one GSI, for comparison.
#[derive(Debug, Clone, Serialize)]
pub struct HoekBrownMass {
    pub gsi: f64,
    pub ucs_mpa: f64,
}

/// The seed paper's figures the study is compared with.
#[derive(Debug, Clone, Serialize)]
pub struct PaperRev {
    pub rev_from_properties_m: f64,
    pub rev_from_failure_patterns_m: f64,
    pub young_gpa_6m_120deg: f64,
    pub ucs_mpa_6m_120deg: f64,
    pub directional_ucs_6m_mpa: [f64; 2],
    pub ratio_6m: f64,
    pub directional_ucs_9m_mpa: [f64; 2],
    pub ratio_9m: f64,
}

impl Default for PaperRev {
    fn default() -> Self {
        Self {
            rev_from_properties_m: 6.0,
            rev_from_failure_patterns_m: 9.0,
            young_gpa_6m_120deg: 12.38,
            ucs_mpa_6m_120deg: 53.86,
            directional_ucs_6m_mpa: [52.1, 53.86],
            ratio_6m: 1.03,
            directional_ucs_9m_mpa: [50.73, 55.62],
            ratio_9m: 1.10,
        }
    }
}

/// The study's results: the report and the rows behind it (`runs`' order).
pub struct RevStudy {
    pub json: RevReport,
    pub rows: Vec<RevRow>,
}

#[cfg_attr(not(feature = "plots"), allow(unused_variables))]
/// Reads every finished run of the study in `dir` and writes the study's tables, report and
/// plots there; `t0` is when the study started (for `wall_s`).
pub fn study(
    base: &Scene,
    spec: &RevSpec,
    runs: &[RevScenario],
    checks: &[RevScenario],
    dir: &Path,
    t0: Instant,
) -> Result<RevStudy> {
    let row_of = |r: &RevScenario| -> Result<RevRow> {
        let s = read_summary(&dir.join(&r.name))?;
        Ok(RevRow {
            size_m: r.size_m,
            orientation_deg: r.orientation_deg,
            realisation: r.realisation + 1,
            particles: s.particles,
            young_gpa: s.young_gpa,
            ucs_mpa: s.ucs_mpa,
            cis_mpa: s.cis_mpa.unwrap_or(f64::NAN),
            young_secant_gpa: s.young_secant_gpa,
            young_upper_gpa: s.young_upper_gpa,
            joint_contact_fraction: s.joint_contact_fraction,
            coordination: s.coordination,
            r_min_m: r.scene.specimen.r_min_m,
            platen_imbalance_max: s.platen_imbalance_max,
            platen_imbalance_loading_max: s.platen_imbalance_loading_max,
            cracks_tensile: s.cracks_tensile,
            cracks_shear: s.cracks_shear,
            cracks_joint_tensile: s.cracks_joint_tensile,
            cracks_joint_shear: s.cracks_joint_shear,
        })
    };
    let rows = runs.iter().map(row_of).collect::<Result<Vec<_>>>()?;
    let check_rows = checks.iter().map(row_of).collect::<Result<Vec<_>>>()?;
    for (file, rows) in [("rev.csv", &rows), ("resolution.csv", &check_rows)] {
        if rows.is_empty() {
            continue;
        }
        let mut w = CsvOut::create(&dir.join(file))?;
        for r in rows {
            w.serialize(r)?;
        }
        w.finish()?;
    }
    let c = &spec.criteria;
    let props = property_revs(&rows, c);
    // Failure patterns: per size, the orientations of each realisation compared pairwise, the
    // mean over realisations.
    let mut by_size = Vec::new();
    for &size in &spec.sizes_m {
        let mut sims = Vec::new();
        for real in 0..spec.realisations {
            let mut patterns = Vec::new();
            for r in runs
                .iter()
                .filter(|r| r.size_m == size && r.realisation == real)
            {
                patterns.push(read_pattern(&dir.join(&r.name))?.0);
            }
            sims.push(mean_pairwise_similarity(&patterns));
        }
        by_size.push((size, sims.iter().sum::<f64>() / sims.len().max(1) as f64));
    }
    let pattern = pattern_rev(&by_size, c);
    // Directional UCS at 6 m (the paper's) and at the REV by UCS (or, when none is reached, the
    // largest size).
    let largest = spec.sizes_m.iter().copied().fold(f64::NAN, f64::max);
    let mut polar = Vec::new();
    if let Some(d) = directional_ucs(&rows, 6.0) {
        polar.push(("6 m (the paper's REV)".to_string(), d));
    }
    let (rev_size, rev_label) = match props[1].rev_m {
        Some(s) => (s, format!("{s} m (REV by UCS)")),
        None => (largest, format!("{largest} m (largest; no REV by UCS)")),
    };
    if rev_size != 6.0 {
        if let Some(d) = directional_ucs(&rows, rev_size) {
            polar.push((rev_label, d));
        }
    }
    // The resolution check per particle count: mean and sd over orientations and realisations.
    let resolution: Vec<ResolutionEntry> = spec
        .resolution
        .iter()
        .flat_map(|res| res.particles.iter().map(move |&n| (res.size_m, n)))
        .map(|(size, n)| {
            let pick: Vec<&RevRow> = checks
                .iter()
                .zip(&check_rows)
                .filter(|(s, _)| s.particles == n)
                .map(|(_, r)| r)
                .collect();
            let stat = |get: fn(&RevRow) -> f64| {
                let v: Vec<f64> = pick
                    .iter()
                    .map(|r| get(r))
                    .filter(|v| v.is_finite())
                    .collect();
                mean_sd(&v)
            };
            let (e, e_sd) = stat(|r| r.young_gpa);
            let (u, u_sd) = stat(|r| r.ucs_mpa);
            let (ci, ci_sd) = stat(|r| r.cis_mpa);
            let (p, _) = stat(|r| r.particles as f64);
            ResolutionEntry {
                size_m: size,
                particles_requested: n,
                particles_mean: p,
                young_gpa: [e, e_sd],
                ucs_mpa: [u, u_sd],
                cis_mpa: [ci, ci_sd],
                specimens: pick.len(),
            }
        })
        .collect();
    let report = RevReport {
        criteria: *c,
        properties: props.clone(),
        pattern_similarity_by_size: by_size,
        pattern_rev_m: pattern,
        directional_ucs: polar
            .iter()
            .map(|(label, ucs)| LabelledDirectionalUcs {
                label: label.clone(),
                ucs: ucs.clone(),
            })
            .collect(),
        resolution,
        hoek_brown_mass_ucs_mpa: spec.intact_ucs_mpa.map(|ci| {
            [40.0, 50.0, 60.0, 70.0, 80.0]
                .iter()
                .map(|&gsi| HoekBrownMass {
                    gsi,
                    ucs_mpa: hoek_brown_mass_ucs(ci, gsi),
                })
                .collect()
        }),
        quasi_static_by_size: quasi_static_by_size(
            &rows,
            &spec.sizes_m,
            base.loading.platen_balance_tolerance,
        ),
        paper: PaperRev::default(),
        runs: rows.len(),
        wall_s: t0.elapsed().as_secs_f64(),
    };
    // Through a JSON tree, whose objects keep their keys sorted (as rev.json always had them).
    write_json(
        &dir.join("rev.json"),
        &serde_json::to_value(&report).expect("plain data"),
    )?;
    #[cfg(feature = "plots")]
    super::plots::write_study_plots(dir, base, spec, &rows, &props, &polar, checks, &check_rows)?;
    Ok(RevStudy { json: report, rows })
}

//! The gap's reports: gap.json and gap.md with their plots, and the self-test's selftest.json
//! and selftest.md. A reader gets the verdict from the first line of gap.md and the evidence
//! from its tables and three pictures.

use super::study::{CaseKind, CaseResult};
use super::{Diagnosis, Residual, Thresholds, Verdict};
use crate::io::plot::{err, register_font};
use anyhow::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Everything gap.json holds.
#[derive(Debug, Clone, Serialize)]
pub struct GapReport {
    pub lab: String,
    pub lab_file: String,
    pub scene: String,
    pub seeds: usize,
    /// Seeds of the base and the resolution entries (`study::LibrarySeeds`).
    pub base_seeds: usize,
    pub particles: usize,
    pub calibration: Vec<crate::studies::calibrate::Iteration>,
    pub calibration_converged: bool,
    pub diagnosis: Diagnosis,
    /// The winner re-run re-calibrated: its residuals (UCS and E as measured), if one won.
    pub after: Option<Vec<Residual>>,
    pub chi2_before: f64,
    pub chi2_after_fit: Option<f64>,
    pub chi2_after_rerun: Option<f64>,
    pub runs: usize,
    pub wall_s: f64,
    /// Normalised curves (ε·E/UCS, σ/UCS) for the picture: lab, base, winner.
    #[serde(skip)]
    pub curves: Vec<(String, Vec<(f64, f64)>)>,
}

/// Normalised curve: (ε·E/UCS, σ/UCS) with E the 40–60 % tangent.
pub fn normalised(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let peak = points.iter().map(|p| p.1).fold(0.0, f64::max);
    if peak <= 0.0 {
        return Vec::new();
    }
    let k = points.iter().position(|p| p.1 == peak).unwrap_or(0);
    let w: Vec<(f64, f64)> = points[..=k]
        .iter()
        .copied()
        .filter(|p| p.1 >= 0.4 * peak && p.1 <= 0.6 * peak)
        .collect();
    if w.len() < 2 {
        return Vec::new();
    }
    let young = crate::lab_test::measurement::slope(&w);
    points
        .iter()
        .map(|p| (p.0 * young / peak, p.1 / peak))
        .collect()
}

fn verdict_sentence(r: &GapReport) -> String {
    let d = &r.diagnosis;
    let beyond: Vec<String> = d
        .before
        .iter()
        .filter(|x| x.beyond_noise)
        .map(|x| {
            format!(
                "{} ({}, z = {:+.1}{})",
                x.observable,
                x.stage,
                x.z,
                if x.structural == Some(true) {
                    ", structural"
                } else {
                    ""
                }
            )
        })
        .collect();
    // No single residual beyond noise: the largest ones, which together make the gap.
    let beyond = if beyond.is_empty() {
        let mut held: Vec<_> = d.before.iter().filter(|x| !x.calibration).collect();
        held.sort_by(|a, b| b.z.abs().total_cmp(&a.z.abs()));
        let largest: Vec<String> = held
            .iter()
            .take(3)
            .map(|x| format!("{} ({}, z = {:+.1})", x.observable, x.stage, x.z))
            .collect();
        vec![format!(
            "no single observable beyond noise but several together — largest {}",
            largest.join(", ")
        )]
    } else {
        beyond
    };
    match d.verdict {
        Verdict::NoSignificantGap => format!(
            "No significant gap: on the {} held-out observable(s) the calibrated model stays within the noise of the lab and of its own seeds (every |z| ≤ {}, held-out χ² {:.1} within its limit {:.1}).",
            d.held_out, fmt(d.z_limit), r.chi2_before, d.chi2_limit
        ),
        Verdict::Effect { effect, strength } => format!(
            "The calibrated model departs from the lab in {}. Best explained by **{}** ({} = {:.3}): held-out χ² {:.1} → {:.1}{}.",
            beyond.join(", "),
            effect.name(),
            effect.parameter(),
            strength,
            r.chi2_before,
            r.chi2_after_fit.unwrap_or(f64::NAN),
            r.chi2_after_rerun
                .map(|c| format!(" (re-run re-calibrated: {c:.1})"))
                .unwrap_or_default()
        ),
        Verdict::Unexplained => format!(
            "The calibrated model departs from the lab in {}, and no effect of the library explains it within the noise: **unexplained**.",
            beyond.join(", ")
        ),
    }
}

fn fmt(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// gap.json, gap.md, residuals.png, ranking.png, curves.png into `dir`.
pub fn write_gap(dir: &Path, r: &GapReport) -> Result<()> {
    crate::io::output::write_json(&dir.join("gap.json"), r)?;
    residuals_png(&dir.join("residuals.png"), r)?;
    ranking_png(&dir.join("ranking.png"), &r.diagnosis)?;
    curves_png(&dir.join("curves.png"), &r.curves)?;
    let d = &r.diagnosis;
    let mut md = String::new();
    writeln!(md, "# Sim-to-real gap: {} against {}\n", r.lab, r.scene)?;
    writeln!(
        md,
        "**Verdict: {}** (confidence {:.2}). {}\n",
        d.verdict.label(),
        d.confidence,
        verdict_sentence(r)
    )?;
    writeln!(md, "## Where: residuals of the calibrated base model\n")?;
    writeln!(
        md,
        "z = (model − lab)/√((σ_lab² + σ_model²)/m + σ_model²/n): σ_lab the lab's per-specimen sd, m the specimens its value averages, σ_model the model's seed-to-seed spread, n = {} seeds of the base ({} for each effect, on the base's packings; curve stages: medians, m and n what a median of that many is worth). Beyond noise when |z| > {} ({} for one observable, corrected for the {} judged together). \"Structural\": moving the calibration knobs within ±2 sd of the lab's UCS and E cannot remove it. The calibration rows show how close the calibrated model came.\n",
        r.base_seeds,
        r.seeds,
        fmt(d.z_limit),
        d.thresholds.z_significant,
        d.held_out
    )?;
    writeln!(
        md,
        "| observable | stage / region | lab | model | z | beyond noise | structural |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for x in &d.before {
        writeln!(
            md,
            "| {}{} | {} | {} ± {} | {} ± {} | {:+.2} | {} | {} |",
            x.observable,
            if x.calibration {
                " (calibrated on)"
            } else {
                ""
            },
            x.stage,
            fmt(x.lab),
            fmt(x.lab_sd),
            fmt(x.sim),
            fmt(x.sim_sd),
            x.z,
            if x.beyond_noise { "**yes**" } else { "no" },
            match x.structural {
                Some(true) => "yes",
                Some(false) => "no (tuning)",
                None => "",
            }
        )?;
    }
    writeln!(md, "\n![residuals](residuals.png)\n")?;
    writeln!(md, "## Which effect: candidates, best first\n")?;
    writeln!(
        md,
        "Each effect fitted at its best strength (interpolated in the library); score = χ² + the effect's penalty (twice what fitting its strength takes off χ² on average on records without an effect: its effective number of parameters × 2, as in Akaike's criterion); weight = Akaike weight. An effect is named only if it undercuts the base's score by more than {} — what the best effect does on all but {:.0} % of {} simulated records without an effect, with this record's uncertainties — and leaves no residual beyond noise.\n",
        fmt(d.improvement_limit),
        100.0 * d.thresholds.false_alarm,
        super::NULL_RECORDS
    )?;
    writeln!(
        md,
        "| candidate | fitted strength | χ² held out | penalty | score | weight | why it would matter |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for c in &d.ranking {
        writeln!(
            md,
            "| {} | {} | {:.1} | {:.2} | {:.1} | {:.3} | {} |",
            c.effect.map(|e| e.name()).unwrap_or("base (no effect)"),
            c.effect
                .zip(c.strength)
                .map(|(e, s)| format!("{} = {s:.3}", e.parameter()))
                .unwrap_or_default(),
            c.chi2,
            c.penalty,
            c.score,
            c.weight,
            c.effect.map(|e| e.explanation()).unwrap_or("")
        )?;
    }
    writeln!(md, "\n![ranking](ranking.png)\n")?;
    if let Some(after) = &r.after {
        writeln!(
            md,
            "## How far it shrinks: the winner re-run and re-calibrated\n"
        )?;
        writeln!(md, "| observable | lab | before (z) | after (z) |")?;
        writeln!(md, "|---|---|---|---|")?;
        for a in after {
            let b = d.before.iter().find(|b| b.observable == a.observable);
            writeln!(
                md,
                "| {} | {} | {} ({:+.2}) | {} ({:+.2}) |",
                a.observable,
                fmt(a.lab),
                b.map(|b| fmt(b.sim)).unwrap_or_default(),
                b.map(|b| b.z).unwrap_or(f64::NAN),
                fmt(a.sim),
                a.z
            )?;
        }
        writeln!(md)?;
    }
    writeln!(md, "![curves](curves.png)\n")?;
    writeln!(md, "## Settings\n")?;
    writeln!(
        md,
        "Lab record `{}`; scene `{}` at ~{} particles, {} seeds ({} for the base and the resolution entries); {} programme runs in {:.0} s. Calibration on UCS and E: {} iteration(s), {}.",
        r.lab_file,
        r.scene,
        r.particles,
        r.seeds,
        r.base_seeds,
        r.runs,
        r.wall_s,
        r.calibration.len(),
        if r.calibration_converged {
            "converged within 3 %"
        } else {
            "not converged (best iteration taken)"
        }
    )?;
    std::fs::write(dir.join("gap.md"), md)?;
    Ok(())
}

fn residuals_png(path: &Path, r: &GapReport) -> Result<()> {
    register_font();
    let d = &r.diagnosis;
    let rows: Vec<&Residual> = d.before.iter().collect();
    let n = rows.len().max(1);
    let root = BitMapBackend::new(path, (1000, 120 + 34 * n as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let zmax = rows
        .iter()
        .map(|x| x.z.abs())
        .chain(r.after.iter().flatten().map(|x| x.z.abs()))
        .filter(|v| v.is_finite())
        .fold(d.z_limit * 1.5, f64::max)
        .min(50.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "residual z (grey: calibrated base; blue: winning effect, re-run; red: |z| = {:.2}, beyond noise outside)",
                d.z_limit
            ),
            ("sans-serif", 16),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(330)
        .build_cartesian_2d(-zmax..zmax, 0.0..n as f64)
        .map_err(err)?;
    let labels: Vec<String> = rows
        .iter()
        .map(|x| format!("{} ({})", x.observable, x.stage))
        .collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc("z")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    row_labels(&root, &chart, -zmax, &labels)?;
    let grey = RGBColor(150, 150, 150);
    let blue = RGBColor(40, 90, 170);
    for (k, x) in rows.iter().enumerate() {
        let y = (n - 1 - k) as f64;
        let z = x.z.clamp(-zmax, zmax);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, y + 0.55), (z, y + 0.9)],
                grey.filled(),
            )))
            .map_err(err)?;
        if let Some(a) = r
            .after
            .iter()
            .flatten()
            .find(|a| a.observable == x.observable)
        {
            let z = a.z.clamp(-zmax, zmax);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, y + 0.15), (z, y + 0.5)],
                    blue.filled(),
                )))
                .map_err(err)?;
        }
    }
    let red = RGBColor(200, 30, 30);
    for s in [-1.0, 1.0] {
        let z = s * d.z_limit;
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(z, 0.0), (z, n as f64)],
                red.stroke_width(1),
            )))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Row labels left of the plot, one per unit row from the top (row k spans y ∈ [n−1−k, n−k]).
fn row_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &ChartContext<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_left: f64,
    labels: &[String],
) -> Result<()> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let n = labels.len();
    for (k, label) in labels.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(x_left, (n - 1 - k) as f64 + 0.5));
        root.draw(&Text::new(
            label.clone(),
            (px - 8, py),
            TextStyle::from(("sans-serif", 13).into_font())
                .pos(Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(err)?;
    }
    Ok(())
}

fn ranking_png(path: &Path, d: &Diagnosis) -> Result<()> {
    register_font();
    let n = d.ranking.len().max(1);
    let root = BitMapBackend::new(path, (900, 100 + 34 * n as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "candidates: Akaike weight (score = χ² + penalty)",
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(200)
        .build_cartesian_2d(0.0..1.0, 0.0..n as f64)
        .map_err(err)?;
    let labels: Vec<String> = d
        .ranking
        .iter()
        .map(|c| {
            c.effect
                .map(|e| e.name().to_string())
                .unwrap_or("base (no effect)".into())
        })
        .collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc("weight")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    row_labels(&root, &chart, 0.0, &labels)?;
    for (k, c) in d.ranking.iter().enumerate() {
        let y = (n - 1 - k) as f64;
        let colour = if k == 0 {
            RGBColor(40, 90, 170)
        } else {
            RGBColor(160, 160, 160)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, y + 0.2), (c.weight.max(0.002), y + 0.8)],
                colour.filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("χ² {:.1}", c.chi2),
                (c.weight.max(0.002) + 0.01, y + 0.65),
                ("sans-serif", 12),
            )))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

fn curves_png(path: &Path, curves: &[(String, Vec<(f64, f64)>)]) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (1000, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let x_hi = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .filter(|v| v.is_finite())
        .fold(1.2, f64::max)
        .min(4.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "UCS test, normalised: σ/UCS against ε·E/UCS (a straight line to the peak is the diagonal)",
            ("sans-serif", 17),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_hi, 0.0..1.08)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("ε·E/UCS")
        .y_desc("σ/UCS")
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    let colours = [
        RGBColor(0, 0, 0),
        RGBColor(150, 150, 150),
        RGBColor(40, 90, 170),
    ];
    for (k, (label, pts)) in curves.iter().enumerate() {
        let c = colours[k % colours.len()];
        chart
            .draw_series(LineSeries::new(
                pts.iter().copied().filter(|p| p.0 <= x_hi),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Everything selftest.json holds.
#[derive(Debug, Clone, Serialize)]
pub struct SelftestReport {
    pub particles: usize,
    pub seeds: usize,
    /// Seeds of the base and the resolution entries (`study::LibrarySeeds`).
    pub base_seeds: usize,
    /// Specimens per synthetic record.
    pub specimens: usize,
    /// The scene seeds (packings) the library's runs and the cases' runs take, first and last:
    /// two self-tests whose ranges meet share packings, and are not independent checks.
    pub library_packings: (u64, u64),
    pub case_packings: (u64, u64),
    pub cases: Vec<CaseResult>,
    pub thresholds: Thresholds,
    pub tuning_accuracy: f64,
    /// Accuracy on the tuning cases at each grid point: (|z| for one observable, false-alarm
    /// share, accuracy).
    pub tuning_grid: Vec<(f64, f64, f64)>,
    pub scoring_cases: usize,
    pub top1_accuracy: f64,
    /// Of the scoring cases made with a library effect: correctly named.
    pub effect_accuracy: f64,
    /// Of the scoring no-effect cases: answered "no significant gap".
    pub no_effect_correct: f64,
    /// Of the scoring no-effect cases: an effect named (a false positive).
    pub false_positive_rate: f64,
    /// Of the scoring cases from outside the library: answered "unexplained".
    pub foreign_unexplained: f64,
    /// Mean held-out χ² before and after on the correctly attributed effect cases.
    pub shrink_before: f64,
    pub shrink_after: f64,
    /// Rows: true class; columns: verdict; counts over scoring cases.
    pub confusion: Vec<(String, Vec<(String, usize)>)>,
    pub library_runs: usize,
    pub wall_s: f64,
    /// Of the scoring effect cases whose true strength clears the naming margin without noise
    /// (expected shift above its record's improvement limit + the penalty): how many, and the
    /// fraction named correctly.
    pub detectable_cases: usize,
    pub detectable_accuracy: f64,
    /// Each library strength's expected shift: (effect, strength, held-out χ² against the base).
    pub detectability: Vec<(String, f64, f64)>,
}

/// What a self-test knew besides its cases' verdicts: how its library and records were made,
/// what tuning found, and how visible each library strength is; `SelftestReport::new` adds the
/// scores.
#[derive(Debug, Clone)]
pub struct SelftestSetup {
    pub particles: usize,
    pub seeds: super::study::LibrarySeeds,
    pub specimens: usize,
    pub library_packings: (u64, u64),
    pub case_packings: (u64, u64),
    pub library_runs: usize,
    pub wall_s: f64,
    pub thresholds: Thresholds,
    pub tuning_accuracy: f64,
    pub tuning_grid: Vec<(f64, f64, f64)>,
    pub detectability: Vec<(String, f64, f64)>,
}

impl SelftestReport {
    pub fn new(cases: Vec<CaseResult>, setup: SelftestSetup) -> Self {
        let scoring: Vec<&CaseResult> = cases.iter().filter(|c| !c.tuning).collect();
        let frac = |sel: &dyn Fn(&CaseResult) -> bool, ok: &dyn Fn(&CaseResult) -> bool| {
            let s: Vec<&&CaseResult> = scoring.iter().filter(|c| sel(c)).collect();
            if s.is_empty() {
                f64::NAN
            } else {
                s.iter().filter(|c| ok(c)).count() as f64 / s.len() as f64
            }
        };
        let is_effect = |c: &CaseResult| matches!(c.kind, CaseKind::Library(_));
        let is_none = |c: &CaseResult| c.kind == CaseKind::None;
        let is_foreign =
            |c: &CaseResult| matches!(c.kind, CaseKind::StiffnessRatio | CaseKind::BondShearRatio);
        let detectable = |c: &CaseResult| {
            c.expected_shift
                .zip(c.naming_margin)
                .is_some_and(|(s, m)| s > m)
        };
        let effect_names: Vec<String> = super::Effect::ALL
            .iter()
            .map(|e| e.name().to_string())
            .collect();
        let good: Vec<&&CaseResult> = scoring
            .iter()
            .filter(|c| is_effect(c) && c.correct)
            .collect();
        let mean = |f: &dyn Fn(&CaseResult) -> f64| {
            good.iter().map(|c| f(c)).sum::<f64>() / good.len().max(1) as f64
        };
        let mut columns: Vec<String> = vec!["no significant gap".into()];
        columns.extend(effect_names.iter().cloned());
        columns.push("unexplained".into());
        // Rows in the report's order: none, the library's effects, the foreign changes.
        let mut rows = vec![CaseKind::None];
        rows.extend(super::Effect::ALL.iter().map(|e| CaseKind::Library(*e)));
        rows.extend([CaseKind::StiffnessRatio, CaseKind::BondShearRatio]);
        let confusion = rows
            .into_iter()
            .map(|k| {
                (
                    k.label(),
                    columns
                        .iter()
                        .map(|col| {
                            (
                                col.clone(),
                                scoring
                                    .iter()
                                    .filter(|c| c.kind == k && &c.verdict == col)
                                    .count(),
                            )
                        })
                        .collect(),
                )
            })
            .collect();
        Self {
            particles: setup.particles,
            seeds: setup.seeds.seeds(),
            base_seeds: setup.seeds.base(),
            specimens: setup.specimens,
            library_packings: setup.library_packings,
            case_packings: setup.case_packings,
            thresholds: setup.thresholds,
            tuning_accuracy: setup.tuning_accuracy,
            tuning_grid: setup.tuning_grid,
            scoring_cases: scoring.len(),
            top1_accuracy: frac(&|_| true, &|c| c.correct),
            effect_accuracy: frac(&is_effect, &|c| c.correct),
            no_effect_correct: frac(&is_none, &|c| c.correct),
            false_positive_rate: frac(&is_none, &|c| effect_names.contains(&c.verdict)),
            foreign_unexplained: frac(&is_foreign, &|c| c.correct),
            shrink_before: mean(&|c| c.chi2_before),
            shrink_after: mean(&|c| c.chi2_after),
            confusion,
            library_runs: setup.library_runs,
            wall_s: setup.wall_s,
            detectable_cases: scoring.iter().filter(|c| detectable(c)).count(),
            detectable_accuracy: frac(&detectable, &|c| c.correct),
            detectability: setup.detectability,
            cases,
        }
    }
}

/// selftest.json and selftest.md into `dir`.
pub fn write_selftest(dir: &Path, r: &SelftestReport) -> Result<()> {
    crate::io::output::write_json(&dir.join("selftest.json"), r)?;
    let mut md = String::new();
    writeln!(md, "# rockdem gap selftest\n")?;
    writeln!(
        md,
        "**Top-1 accuracy {:.0} % over {} blind scoring cases** (effect named correctly {:.0} %, no-effect cases answered \"no significant gap\" {:.0} %, false positives {:.0} %, changes outside the library answered \"unexplained\" {:.0} %). Held-out χ² on correctly attributed cases: {:.1} → {:.1}.\n",
        100.0 * r.top1_accuracy,
        r.scoring_cases,
        100.0 * r.effect_accuracy,
        100.0 * r.no_effect_correct,
        100.0 * r.false_positive_rate,
        100.0 * r.foreign_unexplained,
        r.shrink_before,
        r.shrink_after
    )?;
    writeln!(
        md,
        "Thresholds: |z| > {} for one observable (corrected for the number judged together), chosen on the {} tuning cases (accuracy there {:.0} %); an effect named on at most {:.0} % of records without one (fixed, not tuned: the tuning cases hold too few no-effect records to see its cost). The scoring cases were not used to choose them. Each case: {} specimens of fresh seeds, made with the effect at a random strength within the library's range (never within a quarter of the way to the base where the range crosses it: the Weibull modulus, the resolution), the record (their mean values with the documented measurement noise, every specimen's curve, all their cracks) written to disk; the diagnosis reads only the record. {} library runs, ~{} particles, {} seeds ({} for the base and the resolution entries); {:.0} s in all.\n",
        r.thresholds.z_significant,
        r.cases.iter().filter(|c| c.tuning).count(),
        100.0 * r.tuning_accuracy,
        100.0 * r.thresholds.false_alarm,
        r.specimens,
        r.library_runs,
        r.particles,
        r.seeds,
        r.base_seeds,
        r.wall_s
    )?;
    writeln!(
        md,
        "Packings (scene seeds): the library's {}–{}, the cases' {}–{}. A self-test whose ranges meet these shares packings with this one and is not an independent check of it.\n",
        r.library_packings.0, r.library_packings.1, r.case_packings.0, r.case_packings.1
    )?;
    writeln!(
        md,
        "## Confusion matrix (scoring cases; rows: truth, columns: verdict)\n"
    )?;
    let cols: Vec<String> = r
        .confusion
        .first()
        .map(|row| row.1.iter().map(|c| c.0.clone()).collect())
        .unwrap_or_default();
    writeln!(md, "| truth \\ verdict | {} |", cols.join(" | "))?;
    writeln!(md, "|---|{}", "---|".repeat(cols.len()))?;
    for (truth, row) in &r.confusion {
        writeln!(
            md,
            "| {} | {} |",
            truth,
            row.iter()
                .map(|c| if c.1 == 0 {
                    "·".to_string()
                } else {
                    c.1.to_string()
                })
                .collect::<Vec<_>>()
                .join(" | ")
        )?;
    }
    if !r.tuning_grid.is_empty() {
        writeln!(md, "\n## Tuning\n")?;
        writeln!(
            md,
            "Accuracy on the tuning cases at each threshold pair (rows: |z| for one observable; columns: the share of records without an effect on which one may be named, which sets the improvement needed). Only the row is chosen, in the fixed column; the chosen pair is in bold.\n"
        )?;
        let mut ms: Vec<f64> = r.tuning_grid.iter().map(|g| g.1).collect();
        ms.sort_by(f64::total_cmp);
        ms.dedup();
        writeln!(
            md,
            "| \\|z\\| \\ false alarms | {} |",
            ms.iter()
                .map(|m| format!("{:.0} %", 100.0 * m))
                .collect::<Vec<_>>()
                .join(" | ")
        )?;
        writeln!(md, "|---|{}", "---|".repeat(ms.len()))?;
        let mut zs: Vec<f64> = r.tuning_grid.iter().map(|g| g.0).collect();
        zs.sort_by(f64::total_cmp);
        zs.dedup();
        for z in zs {
            let cells: Vec<String> = ms
                .iter()
                .map(|m| {
                    let a = r
                        .tuning_grid
                        .iter()
                        .find(|g| g.0 == z && g.1 == *m)
                        .map(|g| g.2)
                        .unwrap_or(f64::NAN);
                    let text = format!("{:.0} %", 100.0 * a);
                    if z == r.thresholds.z_significant && *m == r.thresholds.false_alarm {
                        format!("**{text}**")
                    } else {
                        text
                    }
                })
                .collect();
            writeln!(md, "| {z} | {} |", cells.join(" | "))?;
        }
    }
    writeln!(md, "\n## Detectability\n")?;
    let limit = r
        .cases
        .first()
        .map(|c| c.improvement_limit)
        .unwrap_or(f64::NAN);
    writeln!(
        md,
        "The held-out χ² a noise-free record made with each library strength would show against the base, with the uncertainties of a case record. The naming rule asks the best effect to undercut the base's score, after its own penalty (1–2), by more than it does on all but {:.0} % of simulated records without an effect: by {:.1} for these records, so an effect whose shift is below that plus its penalty cannot be named even without noise. Of the {} scoring effect cases, {} have a true strength above that margin; {:.0} % of those were named correctly.\n",
        100.0 * r.thresholds.false_alarm,
        limit,
        r.cases.iter().filter(|c| !c.tuning && c.expected_shift.is_some()).count(),
        r.detectable_cases,
        100.0 * r.detectable_accuracy
    )?;
    writeln!(md, "| effect | strength | expected χ² shift |")?;
    writeln!(md, "|---|---|---|")?;
    for (e, g, shift) in &r.detectability {
        writeln!(md, "| {e} | {g} | {shift:.1} |")?;
    }
    writeln!(md, "\n## Cases\n")?;
    writeln!(
        md,
        "| case | set | truth | strength | expected shift | verdict | correct | χ² before → after | largest residuals (z) |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|")?;
    for c in &r.cases {
        writeln!(
            md,
            "| {} | {} | {} | {:.3} | {} | {} | {} | {:.1} → {:.1} | {} |",
            c.case,
            if c.tuning { "tuning" } else { "scoring" },
            c.kind.label(),
            c.strength,
            c.expected_shift
                .map(|s| format!("{s:.1}"))
                .unwrap_or_else(|| "—".into()),
            c.verdict,
            if c.correct { "yes" } else { "**no**" },
            c.chi2_before,
            c.chi2_after,
            c.largest
                .iter()
                .map(|(o, z)| format!("{o} {z:+.1}"))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    std::fs::write(dir.join("selftest.md"), md)?;
    Ok(())
}

//! Pictures of a test: the stress–strain curve with the AE rate, and the crack map.
//! PNG via plotters, with the DejaVu Sans font shipped in `assets/fonts` (no system fonts needed).

use crate::bonds::CrackKind;
use crate::job::JobOutcome;
use crate::scene::MPA;
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const TENSILE: RGBColor = RGBColor(200, 30, 30);
const SHEAR: RGBColor = RGBColor(30, 90, 210);

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e:?}")
}

/// Stress–strain (axial and lateral) with AE events per step window as bars on a second axis.
pub fn curve_png(path: &Path, title: &str, out: &JobOutcome) -> Result<()> {
    register_font();
    let curve = &out.record.curve;
    let r = &out.results;
    let root = BitMapBackend::new(path, (1100, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let max_stress = (r.ucs / MPA * 1.1).max(1.0);
    let max_axial = curve.iter().map(|c| c.strain_axial).fold(1e-6, f64::max) * 100.0;
    let min_lat = curve.iter().map(|c| c.strain_lateral).fold(0.0, f64::min) * 100.0;
    let x_lo = (min_lat * 1.1).min(-0.05 * max_axial);
    let x_hi = max_axial * 1.05;
    let windows = &r.ae_windows;
    let max_events = windows.iter().map(|w| w.events).max().unwrap_or(1).max(1) as f64;
    let strain_of_step = |step: u64| {
        let k = curve
            .partition_point(|c| c.step < step)
            .min(curve.len() - 1);
        curve[k].strain_axial * 100.0
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .right_y_label_area_size(70)
        .build_cartesian_2d(x_lo..x_hi, 0.0..max_stress)
        .map_err(err)?
        .set_secondary_coord(x_lo..x_hi, 0.0..max_events * 1.15);
    chart
        .configure_mesh()
        .x_desc("strain (%)  — lateral left of 0, axial right of 0; compression positive")
        .y_desc("axial stress (MPa)")
        .label_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    chart
        .configure_secondary_axes()
        .y_desc("AE events per window (bond breaks)")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    let bar = RGBAColor(120, 120, 120, 0.45);
    chart
        .draw_secondary_series(windows.iter().filter(|w| w.events > 0).map(|w| {
            let x0 = strain_of_step(w.step_start);
            let x1 = strain_of_step(w.step_end).max(x0 + 1e-6);
            Rectangle::new([(x0, 0.0), (x1, w.events as f64)], bar.filled())
        }))
        .map_err(err)?
        .label(format!(
            "AE events per {} steps",
            windows
                .first()
                .map(|w| w.step_end - w.step_start)
                .unwrap_or(0)
        ))
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], bar.filled()));
    chart
        .draw_series(LineSeries::new(
            curve
                .iter()
                .map(|c| (c.strain_axial * 100.0, c.stress / MPA)),
            BLACK.stroke_width(2),
        ))
        .map_err(err)?
        .label("axial strain")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            curve
                .iter()
                .map(|c| (c.strain_lateral * 100.0, c.stress / MPA)),
            RGBColor(0, 130, 70).stroke_width(2),
        ))
        .map_err(err)?
        .label("lateral strain")
        .legend(|(x, y)| {
            PathElement::new([(x, y), (x + 20, y)], RGBColor(0, 130, 70).stroke_width(2))
        });
    let mut marks = vec![(r.ucs / MPA, "UCS".to_string(), RED)];
    if let Some(cis) = r.cis {
        marks.push((cis / MPA, "CIS".into(), RGBColor(230, 140, 0)));
    }
    if let Some(cds) = r.cds {
        marks.push((cds / MPA, "CDS".into(), RGBColor(140, 60, 180)));
    }
    for (value, name, color) in marks {
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(x_lo, value), (x_hi, value)],
                color.stroke_width(1),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{name} {value:.1} MPa"),
                (x_lo + 0.02 * (x_hi - x_lo), value),
                ("sans-serif", 15).into_font().color(&color),
            )))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The failure pattern: the specimen outline and every crack as a segment across its bond,
/// tensile red, shear blue.
pub fn cracks_png(path: &Path, title: &str, out: &JobOutcome) -> Result<()> {
    register_font();
    let s = &out.specimen;
    let (lo, hi) = s.model.extent();
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    let px_h = 900u32;
    let px_w = ((px_h as f64 * w / h) as u32 + 40).max(300);
    let root = BitMapBackend::new(path, (px_w, px_h + 70)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)
        .map_err(err)?;
    let p = &s.model.particles;
    chart
        .draw_series(p.body.iter().zip(&p.radius).map(|(b, r)| {
            let px = (*r / h * px_h as f64).max(1.0) as i32;
            Circle::new((b.pos.x, b.pos.y), px, RGBColor(225, 225, 225).filled())
        }))
        .map_err(err)?;
    let r_mean = p.radius.iter().sum::<f64>() / p.len().max(1) as f64;
    for (kind, color) in [(CrackKind::Tensile, TENSILE), (CrackKind::Shear, SHEAR)] {
        chart
            .draw_series(
                out.record
                    .cracks
                    .iter()
                    .filter(|c| c.kind == kind)
                    .map(|c| {
                        let a = c.angle_deg.to_radians();
                        let d = glam::DVec2::new(a.cos(), a.sin()) * r_mean;
                        PathElement::new(
                            [
                                (c.pos.x - d.x, c.pos.y - d.y),
                                (c.pos.x + d.x, c.pos.y + d.y),
                            ],
                            color.stroke_width(2),
                        )
                    }),
            )
            .map_err(err)?
            .label(format!(
                "{} cracks: {}",
                kind.name(),
                out.record.cracks.iter().filter(|c| c.kind == kind).count()
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], color.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

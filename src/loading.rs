//! Laboratory loading tests driven on a specimen: for now the uniaxial compression test.
//!
//! UCS: the bottom platen is fixed, the top platen moves down at the scene's speed after a linear
//! start-up ramp. Every step the bond breaks become cracks in the log, each stamped with the axial
//! stress of that moment; every `record_every_steps` a row of the stress–strain curve is taken.
//! The test stops once the stress has fallen below `stop_fraction` of its peak, at the safety
//! strain, or when the observer asks it to.
//!
//! Axial stress is the mean of the two platen forces over the specimen's width × thickness; axial
//! strain comes from the platen separation; lateral strain from the mean x of two particle gauges
//! along the left and right edges (middle half of the height). Compression is positive, so a
//! specimen that bulges has a negative lateral strain.

use crate::ae::Crack;
use crate::model::Model;
use crate::scene::Loading;
use crate::solver::Solver;
use crate::specimen::Specimen;
use crate::walls::{ramped_speed, WallRole};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// One row of the stress–strain record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurveRow {
    pub step: u64,
    pub time_s: f64,
    /// Axial strain, compression positive.
    pub strain_axial: f64,
    /// Lateral strain, compression positive (negative as the specimen widens).
    pub strain_lateral: f64,
    /// Axial stress, mean of both platens, Pa.
    pub stress: f64,
    /// Stress on the top platen, Pa.
    pub stress_top: f64,
    /// Stress on the bottom platen, Pa.
    pub stress_bottom: f64,
    pub cracks_tensile: usize,
    pub cracks_shear: usize,
    /// Kinetic energy of the particles, J.
    pub kinetic_energy: f64,
    /// Elastic energy in the contact springs, J.
    pub strain_energy: f64,
}

/// Why a test ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The stress fell below the stop fraction of the peak.
    PostPeak,
    /// The safety strain was reached first.
    MaxStrain,
    /// The observer stopped it (interrupted).
    Interrupted,
}

/// Everything a test recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TestRecord {
    pub curve: Vec<CurveRow>,
    pub cracks: Vec<Crack>,
    pub stop: StopReason,
    /// Steps taken in the test (genesis not counted).
    pub steps: u64,
    /// Width and height of the specimen at the start, m; thickness, m.
    pub width: f64,
    pub height: f64,
    pub thickness: f64,
}

/// What the observer sees at each recorded row.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub row: &'a CurveRow,
    pub peak_stress: f64,
    pub max_axial_strain: f64,
}

/// The observer's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    Continue,
    Stop,
}

fn mean_x(model: &Model, gauge: &[u32]) -> f64 {
    let sum: f64 = gauge
        .iter()
        .map(|&i| model.particles.body[i as usize].pos.x)
        .sum();
    sum / gauge.len().max(1) as f64
}

/// Runs a uniaxial compression test on the specimen.
pub fn run_ucs(
    specimen: &mut Specimen,
    solver: &mut Solver,
    loading: &Loading,
    observer: &mut dyn FnMut(Progress) -> Control,
) -> TestRecord {
    let model = &mut specimen.model;
    let thickness = model.particles.thickness;
    let area = specimen.width * thickness;
    let slot = |m: &Model, role| {
        m.walls
            .iter()
            .position(|w| w.role == role)
            .expect("a UCS specimen has both platens")
    };
    let top = slot(model, WallRole::TopPlaten);
    let bottom = slot(model, WallRole::BottomPlaten);
    let h0 = model.walls[top].point.y - model.walls[bottom].point.y;
    let w0 = mean_x(model, &specimen.right_gauge) - mean_x(model, &specimen.left_gauge);

    let mut curve = Vec::new();
    let mut cracks: Vec<Crack> = Vec::new();
    let (mut tensile, mut shear) = (0usize, 0usize);
    let mut peak = 0.0f64;
    let mut stop = StopReason::MaxStrain;
    let start_step = model.step;
    loop {
        let k = model.step - start_step;
        let v = ramped_speed(loading.platen_velocity_m_s, k, loading.ramp_steps);
        model.walls[top].vel = DVec2::new(0.0, -v);
        model.walls[bottom].vel = DVec2::ZERO;
        solver.step(model);
        let normal_top = model.walls[top].normal;
        let normal_bottom = model.walls[bottom].normal;
        let s_top = solver.wall_load(top).stress(normal_top, area);
        let s_bottom = solver.wall_load(bottom).stress(normal_bottom, area);
        let stress = 0.5 * (s_top + s_bottom);
        for b in solver.breaks() {
            match b.kind {
                crate::bonds::CrackKind::Tensile => tensile += 1,
                crate::bonds::CrackKind::Shear => shear += 1,
            }
            cracks.push(Crack::from_break(b, model.step, stress));
        }
        let h = model.walls[top].point.y - model.walls[bottom].point.y;
        let strain_axial = (h0 - h) / h0;
        if (model.step - start_step).is_multiple_of(loading.record_every_steps) {
            let w = mean_x(model, &specimen.right_gauge) - mean_x(model, &specimen.left_gauge);
            let row = CurveRow {
                step: model.step - start_step,
                time_s: model.time,
                strain_axial,
                strain_lateral: (w0 - w) / w0,
                stress,
                stress_top: s_top,
                stress_bottom: s_bottom,
                cracks_tensile: tensile,
                cracks_shear: shear,
                kinetic_energy: model.particles.kinetic_energy(),
                strain_energy: model.strain_energy(),
            };
            curve.push(row);
            peak = peak.max(stress);
            let answer = observer(Progress {
                row: &row,
                peak_stress: peak,
                max_axial_strain: loading.max_axial_strain,
            });
            if answer == Control::Stop {
                stop = StopReason::Interrupted;
                break;
            }
            if peak > 0.0 && stress < loading.stop_fraction * peak {
                stop = StopReason::PostPeak;
                break;
            }
        }
        if strain_axial >= loading.max_axial_strain {
            break;
        }
    }
    TestRecord {
        curve,
        cracks,
        stop,
        steps: model.step - start_step,
        width: specimen.width,
        height: h0,
        thickness,
    }
}

//! What a test's AE catalogue says, as a seismologist reads it: events by source type, the
//! Gutenberg–Richter b-value of the whole catalogue and of its stages, the b-value against stress,
//! and the stress of the AE-rate peak counted in events (not bond breaks).
//!
//! Stages, by the axial stress an event began at: before the crack-damage stress (stable crack
//! growth), from it to the peak (unstable growth), and after the peak. Every stage's b-value is
//! taken above the whole catalogue's completeness magnitude, so stages compare; a stage with fewer
//! than `b_value::MIN_EVENTS` events above it has none.

use crate::lab_test::ae::{busiest_stress, rate_per_window, rate_window};
use crate::lab_test::ae_events::{source_type_counts, AeEvent};
use crate::lab_test::b_value::{b_value, catalogue, BValue, BWindow, WindowEvent};
use crate::lab_test::loading::TestRecord;
use crate::lab_test::measurement::{stress_at_step, CompressionResults};
use crate::lab_test::moment_tensor::SourceType;
use crate::scene::{AeEvents, MagnitudeScale};
use serde::{Deserialize, Serialize};

/// The magnitude of `e` on `scale`.
pub fn magnitude(e: &AeEvent, scale: MagnitudeScale) -> f64 {
    match scale {
        MagnitudeScale::Moment => e.mw(),
        MagnitudeScale::Energy => e.me(),
    }
}

/// A test's AE catalogue, read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Seismicity {
    pub scale: MagnitudeScale,
    pub events: usize,
    /// Events by source type, in `SourceType::ALL` order.
    pub by_source_type: [usize; 3],
    /// Smallest and largest magnitude on `scale` (None for no event with a finite one).
    pub magnitude_range: Option<(f64, f64)>,
    /// The whole catalogue's b-value, above its completeness magnitude.
    pub catalogue: Option<BValue>,
    pub before_cds: Option<BValue>,
    pub cds_to_peak: Option<BValue>,
    pub post_peak: Option<BValue>,
    /// The b-value in windows of `window_events` events (`loading.ae.b_window_events`).
    pub windows: Vec<BWindow>,
    pub window_events: usize,
    /// Stress at the busiest window of events (the crack rate's windows), before the peak and
    /// over the whole test, Pa.
    pub rate_peak_stress_pre_peak: Option<f64>,
    pub rate_peak_stress_overall: Option<f64>,
}

impl Seismicity {
    /// The share of events of `kind` (None for no events).
    pub fn fraction(&self, kind: SourceType) -> Option<f64> {
        (self.events > 0).then(|| self.by_source_type[kind.index()] as f64 / self.events as f64)
    }
}

/// Reads the events of `record` under the rule `ae`, with the stresses of `results`.
pub fn analyse(record: &TestRecord, results: &CompressionResults, ae: &AeEvents) -> Seismicity {
    let events = &record.events;
    let scale = ae.magnitude;
    let mags: Vec<f64> = events.iter().map(|e| magnitude(e, scale)).collect();
    let finite = mags.iter().copied().filter(|m| m.is_finite());
    let magnitude_range = finite.fold(None, |r: Option<(f64, f64)>, m| match r {
        Some((lo, hi)) => Some((lo.min(m), hi.max(m))),
        None => Some((m, m)),
    });
    let peak_step = results.peak_step;
    let items: Vec<WindowEvent> = events
        .iter()
        .zip(&mags)
        .map(|(e, &magnitude)| WindowEvent {
            id: e.id,
            step: e.step,
            stress: e.stress,
            magnitude,
        })
        .collect();
    let whole = catalogue(&items, ae.b_window_events, peak_step);
    let mc = whole.mc;
    let stage = |keep: &dyn Fn(&AeEvent) -> bool| -> Option<BValue> {
        let part: Vec<f64> = events
            .iter()
            .zip(&mags)
            .filter(|(e, _)| keep(e))
            .map(|(_, m)| *m)
            .collect();
        b_value(&part, mc?)
    };
    let pre = |e: &AeEvent| e.step <= peak_step;
    let (before_cds, cds_to_peak) = match results.cds {
        Some(cds) => (
            stage(&|e| pre(e) && e.stress < cds),
            stage(&|e| pre(e) && e.stress >= cds),
        ),
        None => (None, None),
    };
    let rate = rate_per_window(
        events.iter().map(|e| e.step),
        record.steps,
        rate_window(peak_step),
        peak_step,
        |s| stress_at_step(&record.curve, s),
    );
    Seismicity {
        scale,
        events: events.len(),
        by_source_type: source_type_counts(events),
        magnitude_range,
        catalogue: whole.b,
        before_cds,
        cds_to_peak,
        post_peak: stage(&|e| !pre(e)),
        windows: whole.windows,
        window_events: ae.b_window_events,
        rate_peak_stress_pre_peak: busiest_stress(&rate, true),
        rate_peak_stress_overall: busiest_stress(&rate, false),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab_test::loading::{CurveRow, StopReason};
    use crate::lab_test::measurement::analyse;
    use crate::lab_test::moment_tensor::MomentTensor;
    use glam::DVec2;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// An event of moment magnitude `mw` (an isotropic tensor of eigenvalues M0), at `step` and
    /// `stress`.
    fn event(id: u32, step: u64, stress: f64, mw: f64) -> AeEvent {
        let m0 = 10f64.powf(1.5 * (mw + 6.0));
        AeEvent {
            id,
            step,
            time_s: step as f64,
            pos: DVec2::ZERO,
            kinds: [1, 0, 0, 0],
            tensor: MomentTensor {
                xx: m0,
                yy: m0,
                ..Default::default()
            },
            peak_step: step,
            energy: 1.0,
            stress,
            duration_steps: 1,
            source_particles: 2,
        }
    }

    /// A test whose stress rises 1 MPa a row to 100 MPa at step 100 and falls after; 300
    /// events of b = 2 below a CDS of 80 MPa, then 300 of b = 1 to the peak and 300 of b = 1
    /// after it, all above magnitude −5: each stage reads its own b within 4 of its errors, and
    /// every event is tensile (an isotropic tensor).
    #[test]
    fn each_stage_reads_its_own_b_value() {
        let row = |step: u64, stress: f64| CurveRow {
            step,
            time_s: step as f64,
            strain_axial: step as f64 * 1e-5,
            strain_energy: 1.0,
            platen_speed: 0.1,
            ..CurveRow::at_stress(stress)
        };
        let curve: Vec<CurveRow> = (1..=130)
            .map(|s| {
                let mpa = if s <= 100 { s as f64 } else { 200.0 - s as f64 };
                row(s, mpa * 1e6)
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut gr =
            |b: f64| -5.0 - (1.0 - rng.random::<f64>()).ln() / (b * std::f64::consts::LN_10);
        let mut events = Vec::new();
        for k in 0..900u32 {
            let (step, stress, b) = match k / 300 {
                0 => (1 + (k % 300) as u64 * 79 / 300, 50e6, 2.0),
                1 => (81 + (k % 300) as u64 * 19 / 300, 90e6, 1.0),
                _ => (101 + (k % 300) as u64 * 29 / 300, 85e6, 1.0),
            };
            events.push(event(k, step, stress, gr(b)));
        }
        let record = TestRecord {
            curve,
            cracks: Vec::new(),
            events,
            stop: StopReason::PostPeak,
            steps: 130,
            width: 0.05,
            height: 0.1,
            thickness: 1.0,
            platen_balance_tolerance: 0.05,
        };
        let mut results = analyse(&record);
        assert_eq!(results.peak_step, 100);
        results.cds = Some(80e6);
        let s = analyse_seismicity(&record, &results);
        assert_eq!(s.events, 900);
        assert_eq!(s.by_source_type, [900, 0, 0]);
        for (stage, b) in [
            (s.before_cds, 2.0),
            (s.cds_to_peak, 1.0),
            (s.post_peak, 1.0),
        ] {
            let v = stage.expect("300 events a stage");
            assert!((v.b - b).abs() < 4.0 * v.err, "{v:?} against b = {b}");
        }
        assert_eq!(s.windows.len(), 900 / 50 - 1);
        assert!(s.windows.iter().take(4).all(|w| w.pre_peak));
    }

    fn analyse_seismicity(record: &TestRecord, results: &CompressionResults) -> Seismicity {
        super::analyse(record, results, &AeEvents::default())
    }
}

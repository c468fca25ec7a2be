//! The loading machine's speed: how fast the top platen closes at each step of a test.
//!
//! `Fixed` is the classic bonded-particle test (Potyondy & Cundall 2004): a linear start-up ramp
//! to `loading.platen_velocity_m_s`, then that speed to the end. Its step count is set by that
//! speed, which must be low enough for the cracking that leads to the peak; the elastic part of
//! the curve, most of the steps, would stand a much faster platen.
//!
//! `Adaptive` sets the speed from what the test measures, as a laboratory machine runs fast in
//! load control while the rock is elastic and changes to a slow displacement (or
//! circumferential-strain) rate as it cracks, and as the AE-rate-feedback tests of Lockner et al.
//! (1991, Nature 350, 39–42) slowed the loading as the AE rate rose. After the same start-up ramp,
//! at every recorded row:
//!
//! 1. **Quasi-static reading** `q`: the larger of the platen imbalance |σtop − σbottom|/σ over
//!    `margin` × `loading.platen_balance_tolerance` and √(kinetic / strain energy over `margin` ×
//!    `loading.energy_ratio_tolerance`) (a dynamic imbalance grows with the speed, the kinetic
//!    energy of the specimen's motion with its square, so both readings grow about in proportion
//!    to the speed).
//! 2. **Ceiling and floor**, from the AE: the ceiling is `max_factor` × the scene's speed while
//!    the rock is intact and falls geometrically with the share of `cracking_fraction` of the
//!    bonds that has broken (`max_factor`^(1 − share)), to the scene's speed once that share is
//!    reached — the cracking that leads to the peak runs no faster than the fixed-speed test
//!    would run it, and the platen slows as the AE begins rather than all at once, which would
//!    itself send a step through the specimen. The floor is the scene's speed until then (at low
//!    stress the platens read the start-up ringing, which no check counts below a fifth of the
//!    peak) and `min_factor` × it from then on.
//! 3. **Target**: the speed at which the checks would read `margin` of their tolerance, taking
//!    `q` to grow in proportion to the speed (the envelope is kept of `q` per unit speed, so a
//!    reading taken at a higher speed counts for what it would read at the new one), between
//!    the ceiling and the floor. The envelope is the largest of the last rows, fading over
//!    three elastic-wave transits of the specimen: longer than the delay between a change of
//!    speed and what the platens read of it, so the rule does not chase its own echo.
//! 4. **Rate of change**: towards the target the speed may grow by at most a quarter, or fall to
//!    half, per wave transit, so a change of speed sends no step into the specimen that the
//!    checks would then read as imbalance (PFC-style local damping hardly damps that ringing
//!    while the specimen is driven: the particles' velocities keep their sign). The transit is
//!    H·√(ρ/E) with ρ the specimen's bulk density and E the secant modulus of the row (the
//!    stiffness the specimen has, cracks and joints included).
//! 5. **Past the peak** (below 0.95 of the peak so far) no check reads: the speed is held.
//!
//! Everything here is plain data, updated only at recorded rows from the row itself, so a test
//! resumed from a checkpoint goes on at the same speeds, and the speed does not depend on the
//! thread count.

use crate::dem::walls::ramped_speed;
use crate::scene::{Loading, SpeedControl};
use serde::{Deserialize, Serialize};

/// How many times the speed may grow, or shrink, per elastic-wave transit of the specimen.
const MAX_GROWTH_PER_TRANSIT: f64 = 1.25;
const MAX_SHRINK_PER_TRANSIT: f64 = 2.0;
/// The envelope of the readings fades over this many transits: longer than the delay between a
/// change of speed and what the platens read of it, so the rule does not chase its own echo.
const MEMORY_TRANSITS: f64 = 3.0;

/// What the adaptive rule remembers between rows, and the specimen's constants it reads. The
/// law itself — speed, ramp, control, tolerances — is read from the test's `Loading` at every
/// call, so a speed changed mid-run (the GUI's) takes effect as it always did.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PlatenSpeed {
    /// The adaptive speed after the ramp, m/s (a fixed speed does not use it).
    speed: f64,
    /// The quasi-static reading per unit speed, s/m, held as an envelope over `MEMORY_TRANSITS`:
    /// a reading that grows with the speed (q ∝ v) makes 1/sensitivity the speed at which the
    /// checks read `margin` of their tolerance.
    sensitivity: f64,
    /// Bonds present at the start of the test (the denominator of `cracking_fraction`).
    bonds: usize,
    /// The specimen's mass per unit volume, kg/m³, and its height, m.
    bulk_density: f64,
    height: f64,
}

/// Below this fraction of the peak so far the test is past its peak (or in a dip before it),
/// where no quasi-static check reads: the speed is held as it was.
const POST_PEAK_HOLD: f64 = 0.95;

/// The numbers of one recorded curve row the rule reads (`loading::CurveRow` has them all).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowReading {
    /// Axial stress, Pa.
    pub stress: f64,
    /// |σtop − σbottom| / σ.
    pub imbalance: f64,
    /// Axial strain.
    pub strain_axial: f64,
    /// Kinetic and strain energy, J.
    pub kinetic_energy: f64,
    pub strain_energy: f64,
    /// The platen speed the row was taken at, m/s.
    pub platen_speed: f64,
}

/// What one recorded row tells the speed rule.
pub struct Reading<'a> {
    pub row: &'a RowReading,
    /// The peak stress so far, Pa.
    pub peak_stress: f64,
    /// Bonds broken so far (every kind).
    pub broken: usize,
    /// The time step, s.
    pub dt: f64,
    /// Steps between recorded rows.
    pub steps_per_row: u64,
}

/// The fastest speed `loading` may drive the platen at, m/s (for the up-front per-step check).
pub fn fastest(loading: &Loading) -> f64 {
    match loading.control {
        SpeedControl::Fixed => loading.platen_velocity_m_s,
        SpeedControl::Adaptive(a) => loading.platen_velocity_m_s * a.max_factor,
    }
}

impl PlatenSpeed {
    /// The rule's state at the start of a test on a specimen of `height` m, `bulk_density` kg/m³
    /// (mass over the specimen's box) and `bonds` bonds.
    pub fn new(loading: &Loading, height: f64, bulk_density: f64, bonds: usize) -> Self {
        Self {
            speed: loading.platen_velocity_m_s,
            sensitivity: 0.0,
            bonds,
            bulk_density,
            height,
        }
    }

    /// The speed `loading` asks for at test step `step` (counted from 0), m/s.
    pub fn at(&self, loading: &Loading, step: u64) -> f64 {
        let ramped = ramped_speed(loading.platen_velocity_m_s, step, loading.ramp_steps);
        match loading.control {
            SpeedControl::Fixed => ramped,
            SpeedControl::Adaptive(_) if step < loading.ramp_steps => ramped.min(self.speed),
            SpeedControl::Adaptive(_) => self.speed,
        }
    }

    /// Updates the adaptive speed from the row recorded at test step `step`, taken at the row's
    /// `platen_speed` (nothing for a fixed speed).
    pub fn observe(&mut self, loading: &Loading, reading: &Reading, step: u64) {
        let SpeedControl::Adaptive(rule) = loading.control else {
            return;
        };
        let base = loading.platen_velocity_m_s;
        let ramping = step < loading.ramp_steps;
        let row = reading.row;
        let mut q: f64 = 0.0;
        if row.stress > 0.0 {
            q = q.max(row.imbalance / (rule.margin * loading.platen_balance_tolerance));
        }
        if row.strain_energy > 0.0 {
            let ratio = row.kinetic_energy / row.strain_energy;
            q = q.max((ratio / (rule.margin * loading.energy_ratio_tolerance)).sqrt());
        }
        let rows_per_transit = self.transit_s(row) / (reading.dt * reading.steps_per_row as f64);
        let rows = rows_per_transit.max(1.0);
        if row.platen_speed > 0.0 {
            self.sensitivity = (q / row.platen_speed)
                .max(self.sensitivity * (-1.0 / (MEMORY_TRANSITS * rows)).exp());
        }
        if row.stress < POST_PEAK_HOLD * reading.peak_stress {
            return;
        }
        // How far the rock has gone towards the cracking phase: 0 intact, 1 once
        // `cracking_fraction` of its bonds have broken.
        let cracking = if rule.cracking_fraction > 0.0 && self.bonds > 0 {
            reading.broken as f64 / (rule.cracking_fraction * self.bonds as f64)
        } else {
            f64::INFINITY
        };
        let ceiling = if ramping {
            base
        } else {
            base * rule.max_factor.powf((1.0 - cracking).max(0.0))
        };
        let target = if self.sensitivity > 0.0 {
            1.0 / self.sensitivity
        } else {
            ceiling
        };
        let floor = if cracking < 1.0 {
            base
        } else {
            base * rule.min_factor
        };
        let target = target.min(ceiling).max(floor);
        let grow = MAX_GROWTH_PER_TRANSIT.powf(1.0 / rows);
        let shrink = MAX_SHRINK_PER_TRANSIT.powf(1.0 / rows);
        self.speed = target.clamp(self.speed / shrink, self.speed * grow);
    }

    /// The time an elastic wave takes to cross the specimen's height, s, at the secant modulus
    /// the row reads (0 before the specimen carries load: the rule then reacts at once).
    fn transit_s(&self, row: &RowReading) -> f64 {
        if row.stress <= 0.0 || row.strain_axial <= 0.0 {
            return 0.0;
        }
        let modulus = row.stress / row.strain_axial;
        self.height * (self.bulk_density / modulus).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::AdaptiveSpeed;

    /// A speed law and its state, as a test holds them.
    struct Rig {
        loading: Loading,
        state: PlatenSpeed,
    }

    impl Rig {
        fn new(loading: &Loading, height: f64, bulk_density: f64, bonds: usize) -> Rig {
            Rig {
                loading: loading.clone(),
                state: PlatenSpeed::new(loading, height, bulk_density, bonds),
            }
        }
        fn at(&self, step: u64) -> f64 {
            self.state.at(&self.loading, step)
        }
        fn observe(&mut self, reading: &Reading, step: u64) {
            self.state.observe(&self.loading, reading, step);
        }
    }

    fn row(stress: f64, top: f64, bottom: f64, ke: f64, se: f64) -> RowReading {
        RowReading {
            stress,
            imbalance: (top - bottom).abs() / stress,
            strain_axial: stress / 1e10,
            kinetic_energy: ke,
            strain_energy: se,
            platen_speed: 0.0,
        }
    }

    fn adaptive() -> Loading {
        Loading {
            control: SpeedControl::Adaptive(AdaptiveSpeed {
                min_factor: 0.02,
                ..AdaptiveSpeed::default()
            }),
            ramp_steps: 100,
            ..Loading::default()
        }
    }

    fn reading(row: &RowReading, broken: usize) -> Reading<'_> {
        Reading {
            row,
            peak_stress: 0.0,
            broken,
            dt: 1e-7,
            steps_per_row: 50,
        }
    }

    #[test]
    fn a_fixed_speed_is_the_ramp_then_the_scene_speed() {
        let loading = Loading::default();
        let mut s = Rig::new(&loading, 0.1, 2500.0, 1000);
        assert_eq!(s.at(0), 0.0);
        assert_eq!(s.at(1000), 0.05);
        let quiet = row(1e7, 1e7, 1e7, 0.0, 1.0);
        s.observe(&reading(&quiet, 0), 5000);
        assert_eq!(s.at(5000), 0.1);
        assert_eq!(fastest(&loading), 0.1);
        assert_eq!(fastest(&adaptive()), 0.8);
    }

    #[test]
    fn a_speed_changed_mid_test_takes_effect_at_once_when_fixed() {
        let mut s = Rig::new(&Loading::default(), 0.1, 2500.0, 1000);
        s.loading.platen_velocity_m_s = 0.3;
        assert_eq!(s.at(5000), 0.3);
    }

    #[test]
    fn quiet_elastic_rows_speed_the_platen_up_to_its_ceiling_and_no_faster_than_a_quarter_more_per_transit(
    ) {
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, 1000);
        // E = 1e10 Pa, ρ = 2500: c = 2000 m/s, transit 5e-5 s = 500 steps = 10 rows.
        let quiet = row(1e7, 1e7, 1e7, 0.0, 1.0);
        s.observe(&reading(&quiet, 0), 200);
        let after_one = s.at(250);
        assert!((after_one / 0.1 - 1.25f64.powf(0.1)).abs() < 1e-12);
        for k in 0..200 {
            s.observe(&reading(&quiet, 0), 250 + 50 * k);
        }
        assert!((s.at(20_000) - 0.8).abs() < 1e-12, "{}", s.at(20_000));
    }

    #[test]
    fn cracking_caps_the_speed_at_the_scene_speed() {
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, 1000);
        let quiet = row(1e7, 1e7, 1e7, 0.0, 1.0);
        for k in 0..200 {
            s.observe(&reading(&quiet, 0), 200 + 50 * k);
        }
        assert!(s.at(20_000) > 0.79);
        // 5e-4 of 1000 bonds: the first broken bond caps it.
        for k in 0..200 {
            s.observe(&reading(&quiet, 1), 20_000 + 50 * k);
        }
        assert!((s.at(40_000) - 0.1).abs() < 1e-12, "{}", s.at(40_000));
    }

    /// A row whose platen imbalance is `imbalance_per_speed` × the speed, and whose kinetic over
    /// strain energy is `energy_per_speed2` × its square: the dynamic readings of a test.
    fn dynamic(speed: f64, imbalance_per_speed: f64, energy_per_speed2: f64) -> RowReading {
        let i = imbalance_per_speed * speed;
        let mut r = row(
            1e7,
            1e7 * (1.0 + 0.5 * i),
            1e7 * (1.0 - 0.5 * i),
            energy_per_speed2 * speed * speed,
            1.0,
        );
        r.platen_speed = speed;
        r
    }

    fn settle(s: &mut Rig, imbalance_per_speed: f64, energy_per_speed2: f64) -> f64 {
        let mut step = 200;
        for _ in 0..400 {
            let r = dynamic(s.at(step), imbalance_per_speed, energy_per_speed2);
            s.observe(&reading(&r, 1), step);
            step += 50;
        }
        s.at(step)
    }

    /// Bonds few enough that one broken bond is the cracking phase (5e-4 of them is 0.5).
    const FEW: usize = 1000;

    #[test]
    fn an_imbalance_over_the_margin_slows_the_platen_to_where_the_check_reads_the_margin() {
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, FEW);
        // 10 % imbalance at 0.1 m/s against an aim of 2.5 % (half of 5 %): 0.025 m/s.
        let v = settle(&mut s, 1.0, 0.0);
        assert!((v - 0.025).abs() < 1e-9, "{v}");
        // Where no speed is quiet enough, the floor.
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, FEW);
        let v = settle(&mut s, 1e4, 0.0);
        assert!((v - 0.1 * 0.02).abs() < 1e-12, "{v}");
    }

    #[test]
    fn kinetic_energy_counts_by_its_square_root() {
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, FEW);
        // KE/SE = 0.02 at 0.1 m/s against an aim of 0.005: the speed that reads 0.005 is 0.05.
        let v = settle(&mut s, 0.0, 2.0);
        assert!((v - 0.05).abs() < 1e-9, "{v}");
    }

    #[test]
    fn the_speed_falls_by_at_most_half_per_transit() {
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, FEW);
        // Transit 10 rows; a reading asking for a hundredth of the speed.
        let r = dynamic(0.1, 4.0, 0.0);
        s.observe(&reading(&r, 1), 200);
        let v = s.at(250);
        assert!((v - 0.1 / 2f64.powf(0.1)).abs() < 1e-12, "{v}");
    }

    #[test]
    fn before_the_cracking_phase_the_platen_is_never_slower_than_the_scene_speed() {
        // Before the rock cracks the platens read the start-up ringing at stresses below a
        // fifth of any peak: a 40 % imbalance then does not slow the platen below its speed.
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, FEW);
        let r = dynamic(0.1, 4.0, 0.0);
        for k in 0..50 {
            s.observe(&reading(&r, 0), 200 + 50 * k);
        }
        assert_eq!(s.at(3000), 0.1);
        s.observe(&reading(&r, 1), 3000);
        assert!(s.at(3050) < 0.1, "{}", s.at(3050));
    }

    #[test]
    fn by_default_the_checks_never_slow_the_platen_below_the_scene_speed() {
        let loading = Loading {
            control: SpeedControl::Adaptive(AdaptiveSpeed::default()),
            ..Loading::default()
        };
        let mut s = Rig::new(&loading, 0.1, 2500.0, FEW);
        let v = settle(&mut s, 1e4, 0.0);
        assert_eq!(v, 0.1);
    }

    #[test]
    fn the_ceiling_falls_with_the_share_of_the_cracking_threshold_broken() {
        // 5e-4 of 10,000 bonds: the cracking phase at 5 broken; at 2 the ceiling is 8^0.6 × 0.1.
        let quiet = row(1e7, 1e7, 1e7, 0.0, 1.0);
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, 10_000);
        for k in 0..400 {
            s.observe(&reading(&quiet, 2), 200 + 50 * k);
        }
        let v = s.at(30_000);
        assert!((v - 0.1 * 8f64.powf(0.6)).abs() < 1e-12, "{v}");
    }

    #[test]
    fn past_the_peak_the_speed_is_held() {
        let mut s = Rig::new(&adaptive(), 0.1, 2500.0, FEW);
        let r = dynamic(0.1, 4.0, 0.0);
        let mut past = reading(&r, 1);
        past.peak_stress = 2.0 * r.stress;
        for k in 0..50 {
            s.observe(&past, 200 + 50 * k);
        }
        assert_eq!(s.at(5000), 0.1);
    }

    #[test]
    fn an_adaptive_ramp_is_cut_short_where_the_checks_ask() {
        let loading = Loading {
            ramp_steps: 10_000,
            ..adaptive()
        };
        let mut s = Rig::new(&loading, 0.1, 2500.0, FEW);
        assert_eq!(s.at(5000), 0.05);
        for k in 0..20 {
            let r = dynamic(s.at(50 * k), 4.0, 0.0);
            s.observe(&reading(&r, 1), 50 * k);
        }
        assert!(s.at(5000) < 0.05, "{}", s.at(5000));
    }
}

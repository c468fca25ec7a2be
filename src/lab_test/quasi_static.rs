//! Whether a platen test was quasi-static: slow enough that its loading rate does not show in
//! what it measures.
//!
//! Two checks, over the rows before the peak whose stress is at least a fifth of it (below that
//! the platens read the start-up ringing):
//! - **Platen balance**: |σtop − σbottom| / σmean. A driven platen sends a stress wave through
//!   the specimen; the faster it moves, the more the two platens disagree.
//! - **Kinetic over strain energy**: the motion the loading leaves in the specimen.
//!
//! A brittle specimen also makes its own waves. When bonds break or a joint slips at once, load
//! is released: one platen's stress falls (the release reaches it first), the other's not yet,
//! and the two disagree for a few wave transits however slowly the platen moves (at 6 m, four
//! times slower loading took one such burst from 10.2 % to 6.4 %, README). Each AE event is such
//! a release. The balance check is what speed control answers to, so it reads the rows where
//! the disagreement is the loading's; rows where it is a release's are reported beside it.
//!
//! A row's disagreement is a **release's** when one platen's stress stands below the highest it
//! has carried so far by at least `RELEASE_SHARE` of the disagreement: under loading alone
//! neither platen's stress falls, so the fall is the specimen giving load back. The rest of a
//! release's disagreement is the other platen's share of the same wave (a wave reflected at a
//! platen doubles there) and what the platens disagreed by before it. A test run too fast is not
//! excused by this: its disagreement builds up while both platens' stresses rise.

use crate::lab_test::loading::{peak_row, CurveRow};
use crate::scene::{Loading, SpeedControl};

/// The share of a row's platen disagreement that one platen's fall from its highest stress must
/// make up for the row to count as a release (see the module doc).
pub const RELEASE_SHARE: f64 = 0.5;

/// Rows below this fraction of the peak stress are not checked.
const CHECKED_FROM: f64 = 0.2;

/// The worst readings of the quasi-static checks before a test's peak.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Checks {
    /// Largest platen imbalance over every checked row.
    pub platen_imbalance: f64,
    /// Largest platen imbalance over the checked rows outside load releases: the balance check.
    pub platen_imbalance_loading: f64,
    /// Largest kinetic over strain energy.
    pub energy_ratio: f64,
}

/// The checks over `pre`, the rows up to and including the peak row, `peak` its stress.
pub fn before_peak(pre: &[CurveRow], peak: f64) -> Checks {
    let mut c = Checks::default();
    let (mut top_high, mut bottom_high) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for r in pre {
        top_high = top_high.max(r.stress_top);
        bottom_high = bottom_high.max(r.stress_bottom);
        if r.stress < CHECKED_FROM * peak {
            continue;
        }
        let imbalance = r.platen_imbalance();
        c.platen_imbalance = c.platen_imbalance.max(imbalance);
        let fall = (top_high - r.stress_top).max(bottom_high - r.stress_bottom) / r.stress;
        if fall < RELEASE_SHARE * imbalance {
            c.platen_imbalance_loading = c.platen_imbalance_loading.max(imbalance);
        }
        if r.strain_energy > 0.0 {
            c.energy_ratio = c.energy_ratio.max(r.kinetic_energy / r.strain_energy);
        }
    }
    c
}

/// The checks over a whole curve, before its peak (the first row of the largest stress, as
/// `measurement::analyse` reads it: `loading::peak_row`); the GUI's lights read them here.
pub fn of_curve(curve: &[CurveRow]) -> Checks {
    if curve.is_empty() {
        return Checks::default();
    }
    let (peak_idx, peak) = peak_row(curve);
    before_peak(&curve[..=peak_idx], peak.max(0.0))
}

impl Checks {
    /// Warnings a user must see: failed checks against `loading`'s tolerances, each with the
    /// remedy its speed control offers; a disagreement at load releases only is not a failure
    /// (`releases` says how far it went).
    pub fn warnings(&self, loading: &Loading) -> Vec<String> {
        let (balance_tolerance, energy_tolerance) = (
            loading.platen_balance_tolerance,
            loading.energy_ratio_tolerance,
        );
        let remedy = remedy(&loading.control);
        let mut w = Vec::new();
        if self.platen_imbalance_loading > balance_tolerance {
            w.push(format!(
                "quasi-static check failed: top and bottom platen stresses differ by up to {:.1} % before the peak while loading (tolerance {:.1} %); {remedy}",
                100.0 * self.platen_imbalance_loading,
                100.0 * balance_tolerance
            ));
        }
        if self.energy_ratio > energy_tolerance {
            w.push(format!(
                "quasi-static check failed: kinetic/strain energy reached {:.3} before the peak (tolerance {:.3}); {remedy}",
                self.energy_ratio, energy_tolerance
            ));
        }
        w
    }

    /// A note on the platens' disagreement at load releases, when it went past the tolerance
    /// while the loading itself stayed within it (None otherwise).
    pub fn releases(&self, loading: &Loading) -> Option<String> {
        let tolerance = loading.platen_balance_tolerance;
        (self.platen_imbalance > tolerance && self.platen_imbalance > self.platen_imbalance_loading)
            .then(|| {
                format!(
                    "the platen stresses differed by up to {:.1} % at load releases (bursts of cracking or joint slip: the specimen's own waves, which slower loading does not remove); {:.1} % while loading",
                    100.0 * self.platen_imbalance,
                    100.0 * self.platen_imbalance_loading
                )
            })
    }
}

/// What to change when a test is not quasi-static, for the speed control it ran under.
fn remedy(control: &SpeedControl) -> &'static str {
    match control {
        SpeedControl::Fixed => {
            "lower loading.platen_velocity_m_s, or let the speed adapt (loading.control: Adaptive((min_factor: 0.02)))"
        }
        SpeedControl::Adaptive(a) if a.min_factor >= 1.0 => {
            "let the adaptive speed slow the platen below its set speed (loading.control: Adaptive((min_factor: 0.02))), or lower loading.platen_velocity_m_s"
        }
        SpeedControl::Adaptive(_) => {
            "lower loading.platen_velocity_m_s or loading.control's margin"
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row at `stress` with the platens at `top` and `bottom`, Pa.
    fn row(stress: f64, top: f64, bottom: f64) -> CurveRow {
        CurveRow {
            step: 0,
            time_s: 0.0,
            strain_axial: stress / 1e10,
            strain_lateral: 0.0,
            stress,
            stress_top: top,
            stress_bottom: bottom,
            stress_lateral: 0.0,
            cracks_tensile: 0,
            cracks_shear: 0,
            cracks_joint_tensile: 0,
            cracks_joint_shear: 0,
            kinetic_energy: 0.0,
            strain_energy: 1.0,
            platen_speed: 0.0,
        }
    }

    /// A row whose platens disagree by `imbalance` of its stress, the top one ahead.
    fn split(stress: f64, imbalance: f64) -> CurveRow {
        row(
            stress,
            stress * (1.0 + imbalance / 2.0),
            stress * (1.0 - imbalance / 2.0),
        )
    }

    #[test]
    fn a_disagreement_that_builds_while_both_platens_rise_is_the_loadings() {
        // A test run too fast: the top platen leads by 8 % and more, and both stresses rise.
        let curve: Vec<CurveRow> = (1..=10)
            .map(|k| split(1e6 * k as f64, 0.08 + 0.001 * k as f64))
            .collect();
        let c = of_curve(&curve);
        assert!((c.platen_imbalance - 0.09).abs() < 1e-12);
        assert_eq!(c.platen_imbalance_loading, c.platen_imbalance);
        let loading = Loading::default();
        assert_eq!(c.warnings(&loading).len(), 1);
        assert!(c.warnings(&loading)[0].contains("9.0 %"));
        assert_eq!(c.releases(&loading), None);
    }

    #[test]
    fn a_release_that_drops_one_platen_is_not_the_loadings() {
        // Loading balanced within 1 %, then a burst: the bottom platen loses 5 % of the stress
        // while the top one holds, and the two disagree by 6 % — 5/6 of it the bottom's fall.
        let mut curve: Vec<CurveRow> = (1..=9).map(|k| split(1e7 * k as f64, 0.01)).collect();
        let before = curve[8];
        let (top, bottom) = (before.stress_top, before.stress_bottom - 0.05 * 9e7);
        curve.push(row((top + bottom) / 2.0, top, bottom));
        curve.push(split(9.5e7, 0.01));
        let c = of_curve(&curve);
        let burst = curve[9].platen_imbalance();
        assert!(burst > 0.05, "{burst}");
        assert!((c.platen_imbalance - burst).abs() < 1e-12);
        assert!((c.platen_imbalance_loading - 0.01).abs() < 1e-12);
        let loading = Loading::default();
        assert!(c.warnings(&loading).is_empty());
        assert!(c.releases(&loading).unwrap().contains("while loading"));
    }

    #[test]
    fn a_small_fall_does_not_excuse_a_large_disagreement() {
        // A platen 1 % below its high cannot account for a 6 % disagreement (less than half of
        // it): the row is the loading's.
        let mut curve: Vec<CurveRow> = (1..=9).map(|k| split(1e7 * k as f64, 0.01)).collect();
        let before = curve[8];
        let bottom = before.stress_bottom - 0.01 * 9e7;
        let top = bottom * 1.06 / 0.94;
        curve.push(row((top + bottom) / 2.0, top, bottom));
        let c = of_curve(&curve);
        assert!(c.platen_imbalance_loading > 0.05);
        assert_eq!(c.platen_imbalance_loading, c.platen_imbalance);
        assert_eq!(c.warnings(&Loading::default()).len(), 1);
    }

    #[test]
    fn rows_below_a_fifth_of_the_peak_are_not_checked() {
        let mut curve = vec![split(1e6, 0.5)];
        curve.extend((1..=10).map(|k| split(1e7 * k as f64, 0.01)));
        let c = of_curve(&curve);
        assert!((c.platen_imbalance - 0.01).abs() < 1e-12);
        assert_eq!(of_curve(&[]), Checks::default());
    }

    #[test]
    fn a_failed_check_names_the_remedy_its_speed_control_offers() {
        use crate::scene::AdaptiveSpeed;
        assert!(remedy(&SpeedControl::Fixed).contains("loading.platen_velocity_m_s"));
        let default = SpeedControl::Adaptive(AdaptiveSpeed::default());
        assert!(remedy(&default).contains("min_factor"));
        let slowing = SpeedControl::Adaptive(AdaptiveSpeed {
            min_factor: 0.02,
            ..AdaptiveSpeed::default()
        });
        assert!(remedy(&slowing).contains("margin"));
    }
}

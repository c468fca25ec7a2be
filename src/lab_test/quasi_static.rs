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
//! a release. The balance check is about the loading rate, so it reads the loading's share of the
//! disagreement, and the whole disagreement is reported beside it. (The adaptive speed control,
//! `speed_control`, reads the whole disagreement: it slows at a release too, the cautious side.)
//!
//! **The loading's share** of a row's disagreement |σtop − σbottom| is what is left once the
//! load a platen has given back is added back to it: the disagreement less the larger of the two
//! platens' falls below the highest stress each carried since the platens last agreed within
//! the tolerance on a rising curve. Under loading alone neither platen's stress falls, so the
//! share is the whole disagreement; a test run too fast is not excused, its disagreement builds
//! while both stresses rise. The highs are taken only since the platens last agreed, so a
//! release does not excuse the loading that follows it once its ringing has died down and the
//! curve rises again; and not from a row of a release itself (the stress falling), whose
//! platens may still agree while one of them is already giving load back.

use crate::lab_test::loading::{peak_row, CurveRow};
use crate::scene::{Loading, SpeedControl};

/// Rows below this fraction of the peak stress are not checked.
const CHECKED_FROM: f64 = 0.2;

/// The worst readings of the quasi-static checks before a test's peak.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Checks {
    /// Largest platen imbalance over every checked row.
    pub platen_imbalance: f64,
    /// Largest loading's share of the imbalance (see the module doc): the balance check.
    pub platen_imbalance_loading: f64,
    /// Largest kinetic over strain energy.
    pub energy_ratio: f64,
}

/// The checks over `pre`, the rows up to and including the peak row, `peak` its stress, with the
/// platen-balance `tolerance` (`loading.platen_balance_tolerance`; since when the platens' highs
/// are read).
pub fn before_peak(pre: &[CurveRow], peak: f64, tolerance: f64) -> Checks {
    let mut c = Checks::default();
    let (mut top_high, mut bottom_high) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut last_stress = f64::NEG_INFINITY;
    for r in pre {
        let disagreement = (r.stress_top - r.stress_bottom).abs();
        let rising = r.stress >= last_stress;
        last_stress = r.stress;
        if rising && r.stress > 0.0 && disagreement <= tolerance * r.stress {
            (top_high, bottom_high) = (r.stress_top, r.stress_bottom);
        } else {
            top_high = top_high.max(r.stress_top);
            bottom_high = bottom_high.max(r.stress_bottom);
        }
        if r.stress < CHECKED_FROM * peak {
            continue;
        }
        c.platen_imbalance = c.platen_imbalance.max(disagreement / r.stress);
        let given_back = (top_high - r.stress_top).max(bottom_high - r.stress_bottom);
        let loading = (disagreement - given_back).max(0.0) / r.stress;
        c.platen_imbalance_loading = c.platen_imbalance_loading.max(loading);
        if r.strain_energy > 0.0 {
            c.energy_ratio = c.energy_ratio.max(r.kinetic_energy / r.strain_energy);
        }
    }
    c
}

/// The checks over a whole curve, before its peak (the first row of the largest stress, as
/// `measurement::analyse` reads it: `loading::peak_row`); the GUI's lights read them here.
pub fn of_curve(curve: &[CurveRow], tolerance: f64) -> Checks {
    if curve.is_empty() {
        return Checks::default();
    }
    let (peak_idx, peak) = peak_row(curve);
    before_peak(&curve[..=peak_idx], peak.max(0.0), tolerance)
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

    /// A note on the platens' disagreement at load releases, when the whole disagreement went
    /// past the tolerance and past the loading's share (None otherwise).
    pub fn releases(&self, loading: &Loading) -> Option<String> {
        let tolerance = loading.platen_balance_tolerance;
        (self.platen_imbalance > tolerance && self.platen_imbalance > self.platen_imbalance_loading)
            .then(|| {
                format!(
                    "the platen stresses differed by up to {:.1} % at load releases (bursts of cracking or joint slip: the specimen's own waves, not the loading rate's); {:.1} % while loading",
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
            "lower loading.platen_velocity_m_s, or loading.control's margin or max_factor (1.0: no speed-up while the rock is intact)"
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row at `stress` with the platens at `top` and `bottom`, Pa.
    fn row(stress: f64, top: f64, bottom: f64) -> CurveRow {
        CurveRow {
            strain_axial: stress / 1e10,
            stress_top: top,
            stress_bottom: bottom,
            strain_energy: 1.0,
            ..CurveRow::at_stress(stress)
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

    const TOLERANCE: f64 = 0.05;

    #[test]
    fn a_disagreement_that_builds_while_both_platens_rise_is_the_loadings() {
        // A test run too fast: the top platen leads by 8 % and more, and both stresses rise.
        let curve: Vec<CurveRow> = (1..=10)
            .map(|k| split(1e6 * k as f64, 0.08 + 0.001 * k as f64))
            .collect();
        let c = of_curve(&curve, TOLERANCE);
        assert!((c.platen_imbalance - 0.09).abs() < 1e-12);
        assert_eq!(c.platen_imbalance_loading, c.platen_imbalance);
        let loading = Loading::default();
        assert_eq!(c.warnings(&loading).len(), 1);
        assert!(c.warnings(&loading)[0].contains("9.0 %"));
        assert_eq!(c.releases(&loading), None);
    }

    /// Nine rows loading to 90 MPa with the platens 1 % apart, then `next`, then the peak at
    /// 100 MPa (the checks read the rows before it).
    fn loaded_then(next: impl Fn(&CurveRow) -> CurveRow) -> Vec<CurveRow> {
        let mut curve: Vec<CurveRow> = (1..=9).map(|k| split(1e7 * k as f64, 0.01)).collect();
        let next = next(&curve[8]);
        curve.push(next);
        curve.push(split(1e8, 0.01));
        curve
    }

    #[test]
    fn the_load_a_platen_gives_back_is_not_the_loadings() {
        // A burst: the bottom platen gives back 5 % of the stress while the top one holds. The
        // platens disagree by 6 % of the new stress; the loading's share is the 1 % they
        // disagreed by before, over the new stress.
        let curve = loaded_then(|before| {
            let bottom = before.stress_bottom - 0.05 * 9e7;
            row(
                (before.stress_top + bottom) / 2.0,
                before.stress_top,
                bottom,
            )
        });
        let burst = curve[9];
        assert!(
            burst.platen_imbalance() > 0.06,
            "{}",
            burst.platen_imbalance()
        );
        let c = of_curve(&curve, TOLERANCE);
        assert!((c.platen_imbalance - burst.platen_imbalance()).abs() < 1e-12);
        let before = 0.01 * 9e7;
        assert!((c.platen_imbalance_loading - before / burst.stress).abs() < 1e-12);
        let loading = Loading::default();
        assert!(c.warnings(&loading).is_empty());
        assert!(c.releases(&loading).unwrap().contains("while loading"));
    }

    #[test]
    fn a_small_fall_excuses_only_itself() {
        // The bottom platen gives back 1 % of 90 MPa while the top one leads by 8 % more: the
        // loading's share is the disagreement less the 0.9 MPa given back, and fails.
        let curve = loaded_then(|before| {
            let bottom = before.stress_bottom - 0.01 * 9e7;
            let top = before.stress_top + 0.08 * 9e7;
            row((top + bottom) / 2.0, top, bottom)
        });
        let last = curve[9];
        let c = of_curve(&curve, TOLERANCE);
        let share = ((last.stress_top - last.stress_bottom) - 0.01 * 9e7) / last.stress;
        assert!((c.platen_imbalance_loading - share).abs() < 1e-12);
        assert!(share > TOLERANCE);
        assert_eq!(c.warnings(&Loading::default()).len(), 1);
    }

    #[test]
    fn a_release_does_not_excuse_the_loading_after_its_ringing() {
        // A release takes both platens 20 % down; they agree again (within the tolerance) as
        // the curve rises, then reload too fast, the top 8 % ahead while both stay below their
        // old highs.
        let mut curve: Vec<CurveRow> = (1..=9).map(|k| split(1e7 * k as f64, 0.01)).collect();
        curve.push(split(7.2e7, 0.01));
        curve.push(split(7.6e7, 0.01));
        curve.push(split(8.0e7, 0.08));
        curve.push(split(1e8, 0.01));
        let c = of_curve(&curve, TOLERANCE);
        assert!((c.platen_imbalance_loading - 0.08).abs() < 1e-12);
    }

    #[test]
    fn a_release_that_begins_while_the_platens_agree_is_counted_from_before_it() {
        // The top platen gives load back over four rows, 2 % of the stress a row, the bottom
        // one holding: the first rows still agree within the tolerance, but the stress falls,
        // so the highs stay those of the row before the release: the top's fall covers the
        // whole disagreement, and the loading's share is the 1 % of the rows before it.
        // (Highs reset at the agreeing rows of the release would leave 3.1 % at its last row.)
        let mut curve: Vec<CurveRow> = (1..=9).map(|k| split(1e7 * k as f64, 0.01)).collect();
        let before = curve[8];
        for k in 1..=4 {
            let top = before.stress_top - 0.02 * 9e7 * k as f64;
            curve.push(row(
                (top + before.stress_bottom) / 2.0,
                top,
                before.stress_bottom,
            ));
        }
        curve.push(split(1e8, 0.01));
        let c = of_curve(&curve, TOLERANCE);
        assert!(c.platen_imbalance > 0.07, "{}", c.platen_imbalance);
        assert!((c.platen_imbalance_loading - 0.01).abs() < 1e-12, "{c:?}");
    }

    #[test]
    fn rows_below_a_fifth_of_the_peak_are_not_checked() {
        let mut curve = vec![split(1e6, 0.5)];
        curve.extend((1..=10).map(|k| split(1e7 * k as f64, 0.01)));
        let c = of_curve(&curve, TOLERANCE);
        assert!((c.platen_imbalance - 0.01).abs() < 1e-12);
        assert_eq!(of_curve(&[], TOLERANCE), Checks::default());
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

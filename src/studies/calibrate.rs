//! Calibration of the micro-parameters to a laboratory UCS and Young's modulus.
//!
//! The scheme uses what the model's mechanics say, not a blind search: at a fixed packing, E is
//! proportional to the contact stiffness (scaling kn and ks together, kn/ks kept), and the peak
//! strength of a contact-bonded assembly is proportional to the bond strengths (scaling means and
//! standard deviations together keeps the coefficients of variation and the ratio of normal to
//! shear strength). Each iteration runs the full test and rescales:
//! stiffness ×= E_target / E, strength ×= (UCS_target / UCS)^(1/s), where s is the measured
//! log-slope of UCS against the strength factor (1 at the start; from the last two iterations
//! after, kept within [0.5, 2]), kept inside the bracket of strength factors already known to
//! give too low and too high a UCS. Every iteration tests the same packing (the genesis stiffness
//! is fixed to the base scene's), so UCS and E are smooth functions of the two factors. It stops
//! when both are within the tolerance.

use crate::scene::Scene;
use serde::Serialize;

/// What to match, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Targets {
    pub ucs: f64,
    pub young: f64,
}

/// One calibration iteration, for the log.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Iteration {
    pub iteration: usize,
    pub stiffness_factor: f64,
    pub strength_factor: f64,
    pub particle_kn_n_per_m: f64,
    pub bond_normal_mean_mpa: f64,
    pub bond_shear_mean_mpa: f64,
    pub ucs_mpa: f64,
    pub young_gpa: f64,
    pub ucs_error: f64,
    pub young_error: f64,
}

/// The scene with its stiffnesses scaled by `a` and bond strengths (contact bonds' or flat
/// joints') by `b`.
pub fn scaled(base: &Scene, a: f64, b: f64) -> Scene {
    let mut s = base.clone();
    // The same packing for every iteration: genesis keeps the base stiffness.
    s.specimen.genesis_kn_n_per_m = Some(
        base.specimen
            .genesis_kn_n_per_m
            .unwrap_or(base.material.particle_kn_n_per_m),
    );
    let m = &mut s.material;
    m.particle_kn_n_per_m *= a;
    m.wall_kn_n_per_m = m.wall_kn_n_per_m.map(|k| k * a);
    m.scale_strengths(b);
    s
}

/// Runs a scene and returns (UCS, E) in Pa.
pub type Measure<'a, E> = dyn FnMut(&Scene) -> Result<(f64, f64), E> + 'a;

/// Runs the calibration; `measure` runs a scene and returns (UCS, E) in Pa, `log` sees each
/// iteration as it ends. Returns the calibrated scene, whether it converged, and the iterations.
pub fn calibrate<E>(
    base: &Scene,
    targets: Targets,
    tolerance: f64,
    max_iterations: usize,
    measure: &mut Measure<'_, E>,
    log: &mut dyn FnMut(&Iteration),
) -> Result<(Scene, bool, Vec<Iteration>), E> {
    let (mut a, mut b) = (1.0f64, 1.0f64);
    let mut history: Vec<Iteration> = Vec::new();
    for iteration in 1..=max_iterations {
        let scene = scaled(base, a, b);
        let (ucs, young) = measure(&scene)?;
        let it = Iteration {
            iteration,
            stiffness_factor: a,
            strength_factor: b,
            particle_kn_n_per_m: scene.material.particle_kn_n_per_m,
            bond_normal_mean_mpa: scene.material.strength_means_mpa().0,
            bond_shear_mean_mpa: scene.material.strength_means_mpa().1,
            ucs_mpa: ucs / 1e6,
            young_gpa: young / 1e9,
            ucs_error: ucs / targets.ucs - 1.0,
            young_error: young / targets.young - 1.0,
        };
        log(&it);
        history.push(it);
        if it.ucs_error.abs() <= tolerance && it.young_error.abs() <= tolerance {
            return Ok((scene, true, history));
        }
        let mut slope = 1.0;
        if let [.., p, q] = history.as_slice() {
            let ds = (q.strength_factor / p.strength_factor).ln();
            let du = (q.ucs_mpa / p.ucs_mpa).ln();
            if ds.abs() > 1e-6 && du.is_finite() {
                slope = (du / ds).clamp(0.5, 2.0);
            }
        }
        a *= targets.young / young;
        b *= (targets.ucs / ucs).powf(1.0 / slope);
        // Keep the strength inside the bracket the iterations have found (a factor that gave too
        // low a UCS below, one that gave too high above); bisect it in log space otherwise.
        let target_mpa = targets.ucs / 1e6;
        let below = history
            .iter()
            .filter(|i| i.ucs_mpa < target_mpa)
            .map(|i| i.strength_factor)
            .fold(f64::NEG_INFINITY, f64::max);
        let above = history
            .iter()
            .filter(|i| i.ucs_mpa > target_mpa)
            .map(|i| i.strength_factor)
            .fold(f64::INFINITY, f64::min);
        if below.is_finite() && above.is_finite() && below < above && !(b > below && b < above) {
            b = (below * above).sqrt();
        }
    }
    let best = history
        .iter()
        .min_by(|p, q| {
            let e = |i: &Iteration| i.ucs_error.abs().max(i.young_error.abs());
            e(p).total_cmp(&e(q))
        })
        .copied()
        .expect("at least one iteration");
    Ok((
        scaled(base, best.stiffness_factor, best.strength_factor),
        false,
        history,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Calibration turns the strengths of the bonds in use: a flat-jointed scene's σc and c,
    /// not the unused contact-bond fields.
    #[test]
    fn a_flat_jointed_scene_is_scaled_on_its_interfaces() {
        let base = Scene::from_ron_str(
            "Scene(version: 1, material: (flat_joint: Some((tensile_mean_mpa: 40.0, cohesion_mean_mpa: 160.0))))",
            "t.ron",
        )
        .unwrap();
        let s = scaled(&base, 2.0, 1.5);
        let fj = s.material.flat_joint.as_ref().unwrap();
        assert_eq!((fj.tensile_mean_mpa, fj.cohesion_mean_mpa), (60.0, 240.0));
        assert_eq!(
            s.material.bond_normal_mean_mpa,
            base.material.bond_normal_mean_mpa
        );
        assert_eq!(
            s.material.particle_kn_n_per_m,
            2.0 * base.material.particle_kn_n_per_m
        );
    }

    #[test]
    fn converges_on_a_model_that_follows_the_assumed_scaling() {
        let base = Scene::from_ron_str("Scene(version: 1)", "t.ron").unwrap();
        // A made-up response: E ∝ a, UCS ∝ b^0.8 · a^0.1 (weakly coupled).
        let mut measure = |s: &Scene| -> Result<(f64, f64), ()> {
            let a = s.material.particle_kn_n_per_m / 28e9;
            let b = s.material.bond_normal_mean_mpa / 100.0;
            Ok((120e6 * b.powf(0.8) * a.powf(0.1), 10e9 * a))
        };
        let targets = Targets {
            ucs: 132.3e6,
            young: 12.0e9,
        };
        let (scene, ok, log) =
            calibrate(&base, targets, 0.02, 8, &mut measure, &mut |_| {}).unwrap();
        assert!(ok, "{log:?}");
        assert!(log.len() <= 4);
        let (u, e) = measure(&scene).unwrap();
        assert!((u / targets.ucs - 1.0).abs() <= 0.02 && (e / targets.young - 1.0).abs() <= 0.02);
    }
}

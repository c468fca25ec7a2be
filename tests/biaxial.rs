//! Biaxial compression: the servo holds the confinement, and confinement strengthens the rock.

use rockdem::lab_test::job::{self, Silent};
use rockdem::scene::Scene;

fn biaxial(confining_mpa: f64) -> Scene {
    Scene::from_ron_str(
        &format!(
            "Scene(version: 1, seed: 7, specimen: (width_m: 0.015, height_m: 0.03), \
             loading: (test: Biaxial, confining_stress_mpa: {confining_mpa:.1}, platen_velocity_m_s: 0.05))"
        ),
        "biaxial-test",
    )
    .unwrap()
}

/// Before the peak the side walls carry σ3: their mean stress over the loading stays within 2 %
/// of it and no row strays more than 15 % (the servo corrects what the bulging specimen adds
/// each step, against ~30 wall contacts).
#[test]
fn the_servo_holds_the_confining_stress() {
    let out = job::run(&biaxial(10.0), &mut Silent).unwrap();
    let curve = &out.record.curve;
    let peak = out.results.peak_step;
    let rows: Vec<f64> = curve
        .iter()
        .filter(|r| r.step > 2000 && r.step <= peak)
        .map(|r| r.stress_lateral / 1e6)
        .collect();
    assert!(rows.len() > 100);
    let mean = rows.iter().sum::<f64>() / rows.len() as f64;
    assert!(
        (mean / 10.0 - 1.0).abs() < 0.02,
        "mean lateral stress {mean} MPa"
    );
    for s in &rows {
        assert!((s / 10.0 - 1.0).abs() < 0.15, "lateral stress {s} MPa");
    }
}

/// The peak axial stress grows with the confinement (Mohr–Coulomb: σ1 = σc + q·σ3 with q > 1
/// for any positive friction angle).
#[test]
fn confinement_raises_the_peak_stress() {
    let peak = |c| {
        job::run(&biaxial(c), &mut Silent)
            .unwrap()
            .results
            .peak_stress
            / 1e6
    };
    let (low, high) = (peak(10.0), peak(20.0));
    assert!(
        high > low + 10.0,
        "σ1 at σ3 = 10 MPa: {low}, at 20 MPa: {high}"
    );
}

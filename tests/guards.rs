//! Run-time guards as a user meets them: a test that records nothing says so (exit 4, the
//! diagnosis kept in the partial folder, no results folder), a blown-up state is caught where
//! it starts, and the analysis copes with a curve of any length.

use rockdem::dem::guard;
use rockdem::lab_test::loading::TestRecord;
use rockdem::lab_test::measurement::analyse;
use rockdem::lab_test::specimen::build;
use rockdem::scene::Scene;
use std::path::Path;
use std::process::Command;

fn small() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/small_ucs.ron");
    Scene::from_ron_str(&std::fs::read_to_string(&path).unwrap(), "small_ucs.ron").unwrap()
}

/// A test that stops before its first recorded row (a row every 10⁹ steps) ends with exit
/// status 4 and "no test data", the diagnosis in DIR.partial/diagnosis.txt and no DIR.
#[test]
fn a_test_without_data_exits_4_with_its_diagnosis_in_the_partial_folder() {
    let work = std::env::temp_dir().join(format!("rockdem-guards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let mut scene = small();
    scene.loading.record_every_steps = 1_000_000_000;
    scene.loading.max_axial_strain = 0.002;
    let file = work.join("no_rows.ron");
    std::fs::write(&file, scene.to_ron_string()).unwrap();
    let out = work.join("out");
    let result = Command::new(env!("CARGO_BIN_EXE_rockdem"))
        .args(["--quiet", "run"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--no-render")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("no test data"), "{stderr}");
    assert!(!out.exists());
    let note = std::fs::read_to_string(work.join("out.partial/diagnosis.txt")).unwrap();
    assert!(note.contains("loading.record_every_steps"), "{note}");
    std::fs::remove_dir_all(&work).unwrap();
}

/// The guard names the first particle whose state is not finite, or that moves more than its
/// radius in a step, and passes a sound specimen.
#[test]
fn the_guard_finds_the_particle_that_blew_up() {
    let (specimen, _) = build(&small(), &mut |_| {});
    let mut model = specimen.model;
    assert_eq!(guard::check(&model), None);
    let n = model.particles.len();
    let r = model.particles.radius[n / 2];
    // Just below a radius per step passes; just above does not.
    model.particles.body[n / 2].vel.x = 0.99 * r / model.dt;
    assert_eq!(guard::check(&model), None);
    model.particles.body[n / 2].vel.x = 1.01 * r / model.dt;
    assert_eq!(guard::check(&model).map(|d| d.particle), Some(n / 2));
    model.particles.body[n / 3].pos.y = f64::NAN;
    let d = guard::check(&model).unwrap();
    assert_eq!(d.particle, n / 3);
    assert!(d.what.contains("not a finite number"), "{}", d.what);
}

/// `analyse` reads a curve of any length: none, one row, two rows — no panic, and no peak
/// where there is no data.
#[test]
fn the_analysis_copes_with_a_curve_of_any_length() {
    let full = rockdem::lab_test::job::run(&small(), &mut rockdem::lab_test::job::Silent).unwrap();
    for n in [0, 1, 2, 3] {
        let record = TestRecord {
            curve: full.record.curve[..n].to_vec(),
            ..full.record.clone()
        };
        let r = analyse(&record);
        if n == 0 {
            assert_eq!(r.peak_stress, 0.0);
        }
    }
}

//! The adaptive platen speed (`loading.control: Adaptive`) on a real, small test: it is
//! deterministic (one and two threads, a test saved and resumed half-way), it does what its rule
//! says (faster than the scene's speed while elastic, never faster once the rock cracks), and a
//! scene's `Fixed` control is the test it always was.

use rockdem::io::checkpoint;
use rockdem::lab_test::job::{new_test, Checkpoint};
use rockdem::lab_test::loading::{LabTest, TestRecord};
use rockdem::lab_test::specimen::solver_for;
use rockdem::scene::{AdaptiveSpeed, Scene, SpeedControl};

fn scene(control: SpeedControl) -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/small_ucs.ron");
    let mut scene = Scene::from_ron_str(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    scene.loading.control = control;
    scene
}

fn adaptive() -> SpeedControl {
    SpeedControl::Adaptive(AdaptiveSpeed::default())
}

fn run(scene: &Scene, threads: usize) -> TestRecord {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (mut test, mut solver) = new_test(scene, &mut |_| {}, None);
        test.run(&mut solver, &mut |_| {
            rockdem::lab_test::loading::Control::Continue
        });
        test.record()
    })
}

fn same(a: &TestRecord, b: &TestRecord) -> bool {
    a.curve == b.curve && a.cracks == b.cracks && a.steps == b.steps
}

#[test]
fn an_adaptive_test_is_the_same_on_one_and_two_threads() {
    let s = scene(adaptive());
    assert!(same(&run(&s, 1), &run(&s, 2)));
}

#[test]
fn an_adaptive_test_saved_half_way_and_resumed_goes_on_as_if_never_stopped() {
    let s = scene(adaptive());
    let whole = run(&s, 2);
    let (mut test, mut solver) = new_test(&s, &mut |_| {}, None);
    while test.steps < whole.steps / 2 {
        test.step(&mut solver);
    }
    let dir = std::env::temp_dir().join(format!("rockdem-speed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("checkpoint.bin");
    let saved = Checkpoint {
        scene: s.clone(),
        test,
        genesis_s: 0.0,
        test_s: 0.0,
    };
    checkpoint::save(&path, &saved).unwrap();
    drop(saved);
    let mut resumed: LabTest = checkpoint::load(&path, &s).unwrap().test;
    let mut fresh = solver_for(&s);
    fresh.prepare(&mut resumed.specimen.model);
    resumed.run(&mut fresh, &mut |_| {
        rockdem::lab_test::loading::Control::Continue
    });
    assert!(same(&resumed.record(), &whole));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_adaptive_speed_runs_fast_while_elastic_and_at_most_the_scene_speed_once_cracking() {
    let s = scene(adaptive());
    let base = s.loading.platen_velocity_m_s;
    let record = run(&s, 2);
    let rows = &record.curve;
    let fastest = rows.iter().map(|r| r.platen_speed).fold(0.0, f64::max);
    assert!(fastest > 1.5 * base, "never faster than {fastest} m/s");
    assert!(fastest <= 8.0 * base * (1.0 + 1e-12));
    // Once 2e-4 of the bonds have broken (here the first break), the speed may only fall to the
    // scene's speed, at most halving per wave transit, and never rise above it again.
    let first_crack = rows
        .iter()
        .position(|r| r.cracks_tensile + r.cracks_shear > 0)
        .expect("the specimen cracks");
    let settled = rows[first_crack..]
        .iter()
        .position(|r| r.platen_speed <= base * (1.0 + 1e-12))
        .map(|k| first_crack + k)
        .expect("the speed comes down to the scene's");
    assert!(rows[settled..]
        .iter()
        .all(|r| r.platen_speed <= base * (1.0 + 1e-12)));
    // The fixed test reaches the same peak strain in more steps.
    let fixed = run(&scene(SpeedControl::Fixed), 2);
    assert!(
        record.steps < fixed.steps,
        "{} vs {}",
        record.steps,
        fixed.steps
    );
    assert!(fixed
        .curve
        .iter()
        .skip_while(|r| r.step <= s.loading.ramp_steps)
        .all(|r| r.platen_speed == base));
}

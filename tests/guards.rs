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

/// A checkpoint file is refused by its header when it is foreign, truncated or corrupted, and
/// when it was saved for another scene; a sound one loads back equal.
#[test]
fn a_checkpoint_is_checked_before_it_is_used() {
    use rockdem::io::checkpoint::{load, save, CheckpointError};
    use rockdem::lab_test::job::{new_test, Checkpoint};
    let scene = small();
    let (test, _) = new_test(&scene, &mut |_| {});
    let cp = Checkpoint {
        scene: scene.clone(),
        test,
        genesis_s: 1.0,
        test_s: 0.0,
    };
    let dir = std::env::temp_dir().join(format!("rockdem-ckpt-{}", std::process::id()));
    let path = dir.join("checkpoint.bin");
    save(&path, &cp).unwrap();
    let back = load(&path, &scene).unwrap();
    assert_eq!(back.test.steps, cp.test.steps);
    let good = std::fs::read(&path).unwrap();
    let refused = |bytes: &[u8], scene: &Scene| {
        std::fs::write(&path, bytes).unwrap();
        match load(&path, scene) {
            Err(e @ (CheckpointError::Foreign { .. } | CheckpointError::OtherScene { .. })) => {
                e.to_string()
            }
            other => panic!("not refused: {:?}", other.map(|c| c.test.steps)),
        }
    };
    assert!(refused(b"not a checkpoint", &scene).contains("no checkpoint header"));
    assert!(refused(&good[..good.len() - 10], &scene).contains("truncated"));
    let mut flipped = good.clone();
    let k = good.len() / 2;
    flipped[k] ^= 0x10;
    assert!(refused(&flipped, &scene).contains("checksum"));
    let mut other = scene.clone();
    other.seed += 1;
    assert!(refused(&good, &other).contains("different scene or seed"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Killed with SIGKILL at several moments and resumed each time, a run ends with curve.csv,
/// cracks.csv and summary.json (timings aside) identical to an uninterrupted run's.
#[test]
fn a_run_killed_anywhere_resumes_to_the_same_result() {
    let work = std::env::temp_dir().join(format!("rockdem-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/small_ucs.ron");
    let run = |out: &Path, resume: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_rockdem"));
        c.args(["--quiet", "run"])
            .arg(&scene)
            .arg("--out")
            .arg(out)
            .args(["--no-render", "--checkpoint-every-s", "0.05"]);
        if resume {
            c.arg("--resume");
        }
        c.stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    let whole = work.join("whole");
    assert!(run(&whole, false).status().unwrap().success());
    let killed = work.join("killed");
    // Kills early (in genesis, before any checkpoint), mid-test and late, each run resumed.
    for (k, after_ms) in [150u64, 900, 1300, 1700].into_iter().enumerate() {
        let mut child = run(&killed, k > 0).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(after_ms));
        let _ = child.kill();
        let _ = child.wait();
        if killed.exists() {
            break;
        }
    }
    if !killed.exists() {
        assert!(run(&killed, true).status().unwrap().success());
    }
    for file in ["curve.csv", "cracks.csv"] {
        assert_eq!(
            std::fs::read(whole.join(file)).unwrap(),
            std::fs::read(killed.join(file)).unwrap(),
            "{file}"
        );
    }
    let summary = |dir: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        for k in [
            "wall_s",
            "genesis_s",
            "test_s",
            "particle_steps_per_s",
            "threads",
        ] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert_eq!(summary(&whole), summary(&killed));
    std::fs::remove_dir_all(&work).unwrap();
}

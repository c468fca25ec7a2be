//! A bounded mutation fuzz of the scene parser and validator (CI runs it on every build): every
//! number of every shipped scene replaced, one at a time, by hostile values — NaN, infinities,
//! zero, negatives, huge and tiny magnitudes, integers where floats go and back — and a sample
//! of random byte edits. Each mutant must be answered, never panic: accepted, or refused with a
//! located error (a parse error names line and column, an invalid value names its field). The
//! sweep's field paths are fuzzed the same way through `sweep::with_field`.

mod common;

use common::{answer_scene, byte_edits, numbers, HOSTILE};
use rand::SeedableRng;
use rockdem::scene::{Scene, SceneError};
use std::path::Path;

fn shipped() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn every_number_of_every_shipped_scene_mutated_is_answered_not_panicked() {
    let mut failures = Vec::new();
    let mut cases = 0;
    for (name, text) in shipped() {
        for (s, e) in numbers(&text) {
            for h in HOSTILE {
                let mutant = format!("{}{}{}", &text[..s], h, &text[e..]);
                cases += 1;
                if let Err(f) = answer_scene(&mutant, &format!("{name}: {} → {h}", &text[s..e])) {
                    failures.push(f);
                }
            }
        }
    }
    assert!(cases > 1000, "{cases} cases");
    assert!(
        failures.is_empty(),
        "{} of {cases}:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn random_byte_edits_of_the_shipped_scenes_are_answered_not_panicked() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(24);
    let mut failures = Vec::new();
    let scenes = shipped();
    for k in 0..3000 {
        let (name, text) = &scenes[k % scenes.len()];
        // Random edits may cut a UTF-8 character: such a file is refused before parsing.
        if let Some(mutant) = byte_edits(text, &mut rng) {
            if let Err(f) = answer_scene(&mutant, &format!("{name} edit {k}")) {
                failures.push(f);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn hostile_sweep_values_and_paths_are_answered_not_panicked() {
    let base = Scene::from_ron_str("Scene(version: 1)", "base").unwrap();
    let paths = [
        "material.friction",
        "joints.strength_ratio",
        "joints.layered.angle_deg",
        "loading.platen_velocity_m_s",
        "specimen.r_min_m",
        "solver.max_steps",
        "nonexistent.field",
        "material",
        "",
        "material.friction.deeper",
    ];
    let values = [
        f64::NAN,
        f64::INFINITY,
        -1.0,
        0.0,
        1e308,
        1e-300,
        0.5,
        4.0e9,
    ];
    for path in paths {
        for v in values {
            let r = std::panic::catch_unwind(|| {
                rockdem::studies::sweep::with_field(&base, path, v, "sweep.ron")
            });
            match r {
                Err(_) => panic!("{path} = {v}: panicked"),
                Ok(Ok(_)) => {}
                Ok(Err(SceneError::Invalid { field, .. })) => assert!(!field.is_empty()),
                Ok(Err(e)) => panic!("{path} = {v}: unlocated {e}"),
            }
        }
    }
}

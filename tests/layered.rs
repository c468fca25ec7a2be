//! Layered specimens against the intact rock, and the failure-pattern similarity score.

use rockdem::io::output::failure_pattern;
use rockdem::lab_test::job::{self, Silent};
use rockdem::lab_test::pattern::similarity;
use rockdem::scene::Scene;

fn scene(seed: u64, k: Option<f64>) -> Scene {
    let joints = match k {
        Some(k) => format!(
            "joints: (layered: Some((angle_deg: 45.0, spacing_m: 0.005)), strength_ratio: Some({k})),"
        ),
        None => String::new(),
    };
    let text = format!(
        "Scene(version: 1, seed: {seed}, specimen: (width_m: 0.015, height_m: 0.03), {joints} \
         loading: (platen_velocity_m_s: 0.05, record_every_steps: 20))"
    );
    Scene::from_ron_str(&text, "layered-test").unwrap()
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    (m, var.sqrt())
}

/// With K = S = 100 % the joints are as strong as the rock (and about as stiff), so a layered
/// specimen must fall within the seed-to-seed spread of intact ones: the means differ by less
/// than twice the larger standard deviation over three seeds. K = 0 on the same 45° joints
/// (friction 0.5, below tan 45°) slides at almost no load, which shows the comparison can fail.
#[test]
fn layered_rock_at_k_100_percent_is_within_the_spread_of_intact_rock() {
    let seeds = [7, 8, 9];
    let run = |k: Option<f64>| -> (Vec<f64>, Vec<f64>) {
        seeds
            .iter()
            .map(|&s| {
                let out = job::run(&scene(s, k), &mut Silent).unwrap();
                (
                    out.results.peak_stress / 1e6,
                    out.results.young_tangent / 1e9,
                )
            })
            .unzip()
    };
    let (ucs_i, e_i) = run(None);
    let (ucs_k, e_k) = run(Some(1.0));
    let ((mu_i, sd_ui), (mu_k, sd_uk)) = (mean_sd(&ucs_i), mean_sd(&ucs_k));
    let ((me_i, sd_ei), (me_k, sd_ek)) = (mean_sd(&e_i), mean_sd(&e_k));
    assert!(
        (mu_i - mu_k).abs() < 2.0 * sd_ui.max(sd_uk),
        "UCS intact {ucs_i:?} vs K=100% {ucs_k:?}"
    );
    assert!(
        (me_i - me_k).abs() < 2.0 * sd_ei.max(sd_ek),
        "E intact {e_i:?} vs K=100% {e_k:?}"
    );
    let weak = job::run(&scene(7, Some(0.0)), &mut Silent).unwrap();
    assert!(
        weak.results.peak_stress / 1e6 < 0.2 * mu_i,
        "K = 0: UCS {}",
        weak.results.peak_stress / 1e6
    );
}

/// The similarity score ranks a pattern nearer to the same failure mode under another seed than
/// to another failure mode: intact rock (cracks spread, mostly steep) against rock failing along
/// weak 45° joints (K = S = 2 %).
#[test]
fn similarity_prefers_the_same_failure_mode_under_another_seed() {
    let pattern = |seed, k| failure_pattern(&job::run(&scene(seed, k), &mut Silent).unwrap());
    let (intact_a, intact_b) = (pattern(7, None), pattern(8, None));
    let (joint_a, joint_b) = (pattern(7, Some(0.02)), pattern(8, Some(0.02)));
    assert!(joint_a.joint_fraction() > 0.5 && intact_a.joint_fraction() == 0.0);
    let same_intact = similarity(&intact_a, &intact_b);
    let same_joint = similarity(&joint_a, &joint_b);
    let across = similarity(&intact_a, &joint_a).max(similarity(&intact_b, &joint_b));
    assert!(
        same_intact > across,
        "intact/intact {same_intact:.3} vs intact/joint {across:.3}"
    );
    assert!(
        same_joint > across,
        "joint/joint {same_joint:.3} vs intact/joint {across:.3}"
    );
}

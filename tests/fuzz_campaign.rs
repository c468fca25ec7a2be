//! The fuzz campaign: mutated scenes and lab records through their parsers, and accepted mutated
//! scenes through whole runs on tiny specimens. Every input must be answered — accepted, or
//! refused with a located error — and every accepted run must end (results or a `JobError`)
//! without a panic and within `HANG_S`.
//!
//! CI runs a bounded number of cases; the long campaign is
//!   FUZZ_PARSER_CASES=1000000 FUZZ_RUN_CASES=10000 cargo test --release --test fuzz_campaign \
//!     -- --ignored --nocapture
//! and its figures are in the README. Each case draws from its own seed (campaign seed, case
//! number), so a failure names the case that reproduces it on any thread count.

mod common;

use common::{answer, answer_scene, byte_edits, numbers, Answer, HOSTILE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rockdem::io::lab::LabRecord;
use rockdem::lab_test::job::{self, JobError};
use rockdem::scene::Scene;
use rockdem::scene::RANGES;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// A run that takes longer than this is reported as a hang.
const HANG_S: f64 = 120.0;
/// The harness's own budget: mutants that would build more particles are not run (a size, not
/// a failure), and every run is capped at this many test steps through `solver.max_steps`.
const MAX_PARTICLES: f64 = 600.0;
const MAX_STEPS: u64 = 200_000;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn ron_files(dir: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| {
            (
                format!("{dir}/{}", p.file_name().unwrap().to_string_lossy()),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// A lab record with every field written, so that each can be mutated.
const FULL_LAB: &str = "LabRecord(version: 1, name: \"full\", source: \"fuzz\", specimens: 3,
    ucs_mpa: Some((value: 150.0, sd: Some(7.0))), young_gpa: Some((value: 40.0, sd: Some(3.0))),
    poisson: Some((value: 0.25, sd: Some(0.03))), tensile_mpa: Some((value: 10.0, sd: Some(1.0))),
    ci_mpa: Some((value: 70.0, sd: Some(7.0))), cd_mpa: Some((value: 120.0, sd: Some(12.0))),
    ae_peak_stress_mpa: Some((value: 130.0, sd: Some(9.0))),
    confined: [(sigma3_mpa: 10.0, peak_mpa: (value: 250.0, sd: Some(15.0)), poisson: Some((value: 0.2)))],
    curve: None, curves: [], crack_map: None, calibrate_on: [\"ucs_mpa\", \"young_gpa\"])";

/// The tiny specimens the runs start from, written out with every field (defaults included)
/// so that every field can be mutated: a UCS test, a Brazilian disc, and a biaxial test of a
/// layered specimen.
fn run_bases() -> Vec<(String, String)> {
    [
        ("ucs", "Scene(version: 1, name: \"fuzz_ucs\", seed: 1, specimen: (width_m: 0.004, height_m: 0.008), loading: (platen_velocity_m_s: 0.05, record_every_steps: 20))"),
        ("brazilian", "Scene(version: 1, name: \"fuzz_brazilian\", seed: 2, specimen: (width_m: 0.006, height_m: 0.006), loading: (test: Brazilian, platen_velocity_m_s: 0.05, record_every_steps: 20))"),
        ("biaxial", "Scene(version: 1, name: \"fuzz_biaxial\", seed: 3, specimen: (width_m: 0.004, height_m: 0.008), joints: (layered: Some((angle_deg: 30.0, spacing_m: 0.002)), strength_ratio: Some(0.1)), loading: (test: Biaxial, confining_stress_mpa: 5.0, platen_velocity_m_s: 0.05, record_every_steps: 20))"),
    ]
    .into_iter()
    .map(|(n, t)| (n.to_string(), Scene::from_ron_str(t, n).unwrap().to_ron_string()))
    .collect()
}

/// A replacement for the number `original`: a hostile value, the original scaled by up to 10²
/// either way, a bound of a plausible range, or its negative.
fn value(rng: &mut ChaCha8Rng, original: &str) -> String {
    let x: f64 = original.replace('_', "").parse().unwrap_or(1.0);
    match rng.random_range(0..10) {
        0..=2 => HOSTILE[rng.random_range(0..HOSTILE.len())].to_string(),
        3..=6 => {
            let v = x * 10f64.powf(rng.random_range(-2.0..2.0));
            if original.contains(['.', 'e', 'E']) {
                format!("{v:e}")
            } else {
                format!("{}", v.round().max(0.0) as u64)
            }
        }
        7 | 8 => {
            let (_, lo, hi, _) = RANGES[rng.random_range(0..RANGES.len())];
            let b = if rng.random_bool(0.5) { lo } else { hi };
            format!("{b:e}")
        }
        _ => format!("-{original}"),
    }
}

/// Replaces 1–3 numbers of `text`.
fn mutate_numbers(text: &str, rng: &mut ChaCha8Rng) -> String {
    let spans = numbers(text);
    let mut picks: Vec<(usize, usize)> = (0..rng.random_range(1..=3))
        .map(|_| spans[rng.random_range(0..spans.len())])
        .collect();
    picks.sort();
    picks.dedup();
    let mut out = text.to_string();
    for &(s, e) in picks.iter().rev() {
        let v = value(rng, &text[s..e]);
        out.replace_range(s..e, &v);
    }
    out
}

/// One to three byte edits, a line deleted or a line doubled (None if the edit cut a UTF-8
/// character: such a file is refused before parsing).
fn mutate_text(text: &str, rng: &mut ChaCha8Rng) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    match rng.random_range(0..4) {
        0 => {
            let k = rng.random_range(0..lines.len());
            let mut l = lines.clone();
            l.remove(k);
            Some(l.join("\n"))
        }
        1 => {
            let k = rng.random_range(0..lines.len());
            let mut l = lines.clone();
            l.insert(k, lines[k]);
            Some(l.join("\n"))
        }
        _ => byte_edits(text, rng),
    }
}

fn case_rng(seed: u64, k: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

#[derive(Default)]
struct ParserTally {
    cases: u64,
    accepted: u64,
    refused: u64,
    failures: Vec<String>,
}

/// `n` mutants of the shipped scenes, the test scenes, the lab records and the full record,
/// through their parsers and validators.
fn parser_campaign(n: u64, seed: u64) -> ParserTally {
    let scenes: Vec<_> = ron_files("scenes")
        .into_iter()
        .chain(ron_files("tests/scenes"))
        .chain(run_bases())
        .collect();
    let mut labs = ron_files("assets/lab");
    labs.push(("full lab record".into(), FULL_LAB.to_string()));
    let results: Vec<Result<bool, String>> = (0..n)
        .into_par_iter()
        .filter_map(|k| {
            let mut rng = case_rng(seed, k);
            let lab = rng.random_bool(0.25);
            let (name, text) = if lab {
                &labs[rng.random_range(0..labs.len())]
            } else {
                &scenes[rng.random_range(0..scenes.len())]
            };
            let mutant = if rng.random_bool(0.6) {
                mutate_numbers(text, &mut rng)
            } else {
                mutate_text(text, &mut rng)?
            };
            let what = format!("case {k} ({name})");
            let answered = if lab {
                answer(|t| LabRecord::from_ron_str(t, "mutant.ron"), &mutant, &what)
                    .map(|a| matches!(a, Answer::Accepted(_)))
            } else {
                answer_scene(&mutant, &what).map(|a| matches!(a, Answer::Accepted(_)))
            };
            Some(answered)
        })
        .collect();
    let mut t = ParserTally::default();
    for r in results {
        t.cases += 1;
        match r {
            Ok(true) => t.accepted += 1,
            Ok(false) => t.refused += 1,
            Err(f) => t.failures.push(f),
        }
    }
    t
}

/// Case `k`'s accepted mutant (and the refusals on the way): the base's numbers mutated until
/// the parser accepts them.
fn run_mutant(
    bases: &[(String, String)],
    seed: u64,
    k: u64,
) -> Result<(Scene, u64), (String, u64)> {
    let mut rng = case_rng(seed, k);
    let (name, text) = &bases[rng.random_range(0..bases.len())];
    let what = format!("run case {k} ({name})");
    let mut refusals = 0;
    loop {
        let mutant = mutate_numbers(text, &mut rng);
        match answer_scene(&mutant, &what) {
            Err(f) => return Err((f, refusals)),
            Ok(Answer::Refused) => refusals += 1,
            Ok(Answer::Accepted(s)) => return Ok((s, refusals)),
        }
    }
}

/// Writes run case FUZZ_CASE's mutant (campaign seed FUZZ_SEED) as a scene file to
/// `fuzz-case-K.ron` in the scratch folder, to be run with `rockdem run`.
#[test]
#[ignore = "a tool: reproduces one case of the campaign"]
fn reproduce() {
    let env = |k: &str, d: u64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (seed, k) = (env("FUZZ_SEED", 20261218), env("FUZZ_CASE", 0));
    let (scene, _) = run_mutant(&run_bases(), seed, k).unwrap();
    let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-case-{k}.ron"));
    std::fs::write(&file, scene.to_ron_string()).unwrap();
    println!("{}", file.display());
}

#[derive(Default)]
struct RunTally {
    cases: u64,
    refused_by_parser: u64,
    too_large_for_harness: u64,
    outcomes: BTreeMap<String, u64>,
    slowest_s: f64,
    failures: Vec<String>,
}

/// Case `k`: its accepted mutant run to its end on `pool`; (outcome, wall seconds, parser
/// refusals on the way).
fn run_case(
    bases: &[(String, String)],
    seed: u64,
    k: u64,
    pool: &rayon::ThreadPool,
) -> (String, f64, u64) {
    let what = format!("run case {k}");
    if std::env::var_os("FUZZ_TRACE").is_some() {
        eprintln!("start {what}");
    }
    let (mut scene, refusals) = match run_mutant(bases, seed, k) {
        Ok(found) => found,
        Err((f, refusals)) => return (format!("FAIL {f}"), 0.0, refusals),
    };
    let s = &scene.specimen;
    if s.particles_in(s.width_m * s.height_m) > MAX_PARTICLES {
        return ("too large for the harness".into(), 0.0, refusals);
    }
    scene.solver.max_steps = scene.solver.max_steps.min(MAX_STEPS);
    let t = Instant::now();
    let r = pool.install(|| std::panic::catch_unwind(|| job::run(&scene, &mut job::Silent)));
    let wall = t.elapsed().as_secs_f64();
    let outcome = match r {
        Err(_) => format!("FAIL {what}: panicked"),
        Ok(_) if wall > HANG_S => format!("FAIL {what}: took {wall:.0} s (a hang)"),
        Ok(Ok(out)) if out.warnings.is_empty() => "results".into(),
        Ok(Ok(_)) => "results with warnings".into(),
        Ok(Err(e)) => format!("refused or stopped: {}", kind(&e)),
    };
    (outcome, wall, refusals)
}

/// `n` runs of accepted mutants of the tiny bases, each run to its end. A case mutates its base
/// until the parser accepts the mutant (the refusals on the way are counted, and checked located).
fn run_campaign(first: u64, n: u64, seed: u64) -> RunTally {
    let bases = run_bases();
    // Plain threads, each with a one-thread pool of its own for its runs: a run on a shared
    // pool steals other runs while it waits for its parallel loops (its clock would count them),
    // and `install` from another pool's worker nests such waits until the stack overflows.
    let next = std::sync::atomic::AtomicU64::new(first);
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut results: Vec<(u64, String, f64, u64)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(1)
                        .build()
                        .expect("a one-thread pool");
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= first + n {
                            break;
                        }
                        let (outcome, wall, refusals) = run_case(&bases, seed, k, &pool);
                        mine.push((k, outcome, wall, refusals));
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a campaign worker"))
            .collect()
    });
    results.sort_by_key(|r| r.0);
    let results = results.into_iter().map(|(_, o, w, r)| (o, w, r));
    let mut t = RunTally::default();
    for (outcome, wall, refusals) in results {
        t.cases += 1;
        t.slowest_s = t.slowest_s.max(wall);
        t.refused_by_parser += refusals;
        match outcome.as_str() {
            "too large for the harness" => t.too_large_for_harness += 1,
            o if o.starts_with("FAIL ") => t.failures.push(o[5..].to_string()),
            o => *t.outcomes.entry(o.to_string()).or_default() += 1,
        }
    }
    t
}

fn kind(e: &JobError) -> &'static str {
    match e {
        JobError::TimestepAboveCritical { .. } => "time step above critical",
        JobError::Interrupted { .. } => "interrupted",
        JobError::OverBudget { .. } => "over the step budget",
        JobError::PlatenTooFast { .. } => "platen too fast",
        JobError::Diverged { .. } => "diverged (guard)",
        JobError::NoTestData { .. } => "no test data",
    }
}

fn report(p: &ParserTally, r: &RunTally, wall_s: f64) -> String {
    let mut s = format!(
        "parser: {} inputs, {} accepted, {} refused with a located error, {} failures\n\
         runs: {} accepted mutants ({} refused by the parser on the way), {} over the harness's {} particles, slowest run {:.1} s\n",
        p.cases,
        p.accepted,
        p.refused,
        p.failures.len(),
        r.cases,
        r.refused_by_parser,
        r.too_large_for_harness,
        MAX_PARTICLES,
        r.slowest_s
    );
    for (o, c) in &r.outcomes {
        s += &format!("  {c:>7}  {o}\n");
    }
    s += &format!(
        "  {:>7}  failures (panics, hangs, unlocated errors)\nwall {wall_s:.0} s\n",
        r.failures.len()
    );
    s
}

fn check(p: &ParserTally, r: &RunTally) {
    let failures: Vec<&String> = p.failures.iter().chain(&r.failures).collect();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures
            .iter()
            .take(20)
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// The bounded campaign CI runs on every build.
#[test]
fn mutated_inputs_are_answered_and_accepted_runs_end() {
    let t = Instant::now();
    let p = parser_campaign(20_000, 2412);
    let r = run_campaign(0, 24, 2412);
    eprintln!("{}", report(&p, &r, t.elapsed().as_secs_f64()));
    check(&p, &r);
    assert!(
        p.accepted > 0 && p.refused > 0,
        "the mutants reach both answers"
    );
    assert!(
        r.outcomes.keys().any(|o| o.starts_with("results")),
        "some mutants run to results: {:?}",
        r.outcomes
    );
}

/// The long campaign (README figures): sizes and seed from FUZZ_PARSER_CASES, FUZZ_RUN_CASES,
/// FUZZ_SEED, and FUZZ_FIRST_RUN (the first run case, to continue a campaign in parts); the
/// report also goes to `fuzz-campaign.txt` in the test's scratch folder.
#[test]
#[ignore = "the long campaign: an hour or more on two cores"]
fn campaign() {
    let env = |k: &str, d: u64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let seed = env("FUZZ_SEED", 20261218);
    let t = Instant::now();
    let p = parser_campaign(env("FUZZ_PARSER_CASES", 1_000_000), seed);
    let r = run_campaign(
        env("FUZZ_FIRST_RUN", 0),
        env("FUZZ_RUN_CASES", 10_000),
        seed,
    );
    let text = format!("seed {seed}\n{}", report(&p, &r, t.elapsed().as_secs_f64()));
    let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-campaign.txt");
    std::fs::write(&file, &text).unwrap();
    println!("{text}report in {}", file.display());
    check(&p, &r);
}

//! A complete test job from a scene: genesis, the loading test, and the analysis of its record.
//! The CLI's `run`, `calibrate` and `bench` all go through here, so they measure the same thing.
//!
//! A job can be checkpointed while the test runs (the observer decides when) and resumed from
//! the checkpoint; the resumed job ends bit for bit where the uninterrupted one would.

use crate::dem::solver::Solver;
use crate::lab_test::loading::{Control, LabTest, Progress, TestRecord};
use crate::lab_test::measurement::{analyse, CompressionResults};
use crate::lab_test::snapshot::Snapshot;
use crate::lab_test::specimen::{build, solver_for, GenesisStage, Specimen};
use crate::scene::{Scene, TestKind};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What a job produced.
pub struct JobOutcome {
    pub specimen: Specimen,
    pub record: TestRecord,
    /// The state at the end of the test, for pictures.
    pub snapshot: Snapshot,
    pub results: CompressionResults,
    pub warnings: Vec<String>,
    /// Wall-clock seconds of genesis and of the test (summed over resumed parts).
    pub genesis_s: f64,
    pub test_s: f64,
    /// Particle-steps per second during the test (of the last part, if resumed).
    pub particle_steps_per_s: f64,
    /// The time step of the test and the smallest critical step met during it, s.
    pub dt: f64,
    pub critical_dt: f64,
}

/// A test in progress, as saved to disk.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    pub scene: Scene,
    pub test: LabTest,
    pub genesis_s: f64,
    pub test_s: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error("field `solver.fixed_timestep_s` = {dt:e}: above the critical time step {critical:.3e} s of the generated specimen")]
    TimestepAboveCritical { dt: f64, critical: f64 },
    #[error("interrupted at test step {step}")]
    Interrupted { step: u64 },
}

/// Observer hooks for a job: genesis stages, test progress (which can stop the test), and
/// checkpoints.
pub trait JobObserver {
    fn genesis(&mut self, _stage: GenesisStage) {}
    fn test(&mut self, _progress: Progress) -> Control {
        Control::Continue
    }
    /// Asked at every recorded row; true to have `save` called now.
    fn checkpoint_due(&mut self) -> bool {
        false
    }
    fn save(&mut self, _checkpoint: &Checkpoint) {}
    /// Test steps between snapshots (`None`: none are taken). A snapshot is taken whenever the
    /// test step is a multiple of it, so a resumed job takes the same ones.
    fn snapshot_interval(&self) -> Option<u64> {
        None
    }
    /// Receives each snapshot; must not hold the solver up for long (hand it to another thread).
    fn snapshot(&mut self, _snapshot: Snapshot) {}
}

/// An observer that watches nothing.
pub struct Silent;
impl JobObserver for Silent {}

pub fn run(scene: &Scene, observer: &mut dyn JobObserver) -> Result<JobOutcome, JobError> {
    run_from(scene, None, observer)
}

/// Genesis and the set-up of the scene's test (a biaxial test is consolidated first): the test at
/// step 0 and a solver prepared for it. Batch jobs and the GUI's live run start from here, so
/// they run the same test.
pub fn new_test(scene: &Scene, genesis: &mut dyn FnMut(GenesisStage)) -> (LabTest, Solver) {
    let (mut specimen, mut solver) = build(scene, genesis);
    if scene.loading.test == TestKind::Biaxial {
        solver.invalidate();
        crate::lab_test::loading::consolidate(
            &mut specimen,
            &mut solver,
            scene.loading.confining_stress_mpa * crate::scene::MPA,
            5.0 * scene.loading.platen_velocity_m_s,
            50_000,
        );
    }
    // UCS, Brazilian and biaxial tests all squeeze the specimen between the platens; they differ
    // in the specimen's shape (genesis) and in what is read off the record.
    let mut test = LabTest::new(specimen, &scene.loading);
    solver.invalidate();
    solver.prepare(&mut test.specimen.model);
    (test, solver)
}

/// Runs a job, from the start or from a checkpoint of the same scene.
pub fn run_from(
    scene: &Scene,
    resume: Option<Checkpoint>,
    observer: &mut dyn JobObserver,
) -> Result<JobOutcome, JobError> {
    let t0 = Instant::now();
    let (mut test, mut solver, genesis_s, test_s_before) = match resume {
        Some(cp) => {
            let mut solver = solver_for(scene);
            let mut test = cp.test;
            solver.prepare(&mut test.specimen.model);
            (test, solver, cp.genesis_s, cp.test_s)
        }
        None => {
            let (test, solver) = new_test(scene, &mut |s| observer.genesis(s));
            (test, solver, t0.elapsed().as_secs_f64(), 0.0)
        }
    };
    let critical = solver.critical_timestep();
    if let Some(fixed) = scene.solver.fixed_timestep_s {
        if fixed > critical {
            return Err(JobError::TimestepAboveCritical {
                dt: fixed,
                critical,
            });
        }
    }
    let t1 = Instant::now();
    let steps_before = test.steps;
    let snapshot_every = observer.snapshot_interval().filter(|&n| n > 0);
    if snapshot_every.is_some() && test.steps == 0 {
        observer.snapshot(test.snapshot());
    }
    while test.stop.is_none() {
        let row = test.step(&mut solver);
        if let Some(n) = snapshot_every {
            if test.steps % n == 0 {
                observer.snapshot(test.snapshot());
            }
        }
        let Some(row) = row else {
            continue;
        };
        let answer = observer.test(Progress {
            row: &row,
            peak_stress: test.peak_stress(),
            max_axial_strain: scene.loading.max_axial_strain,
        });
        let interrupted = answer == Control::Stop;
        if interrupted || observer.checkpoint_due() {
            observer.save(&Checkpoint {
                scene: scene.clone(),
                test: test.clone(),
                genesis_s,
                test_s: test_s_before + t1.elapsed().as_secs_f64(),
            });
        }
        if interrupted {
            return Err(JobError::Interrupted { step: test.steps });
        }
    }
    let part_s = t1.elapsed().as_secs_f64();
    let record = test.record();
    let snapshot = test.snapshot();
    let results = analyse(&record);
    let mut warnings = results.warnings(
        scene.loading.platen_balance_tolerance,
        scene.loading.energy_ratio_tolerance,
    );
    let dt = test.specimen.model.dt;
    let critical_dt = solver.min_critical_timestep();
    if dt > critical_dt {
        warnings.push(format!(
            "the time step {dt:.3e} s rose above the critical step {critical_dt:.3e} s during the test (more contacts formed); lower solver.timestep_safety"
        ));
    }
    let particle_steps_per_s = test.specimen.model.particles.len() as f64
        * (test.steps - steps_before) as f64
        / part_s.max(1e-9);
    Ok(JobOutcome {
        specimen: test.specimen,
        record,
        snapshot,
        results,
        warnings,
        genesis_s,
        test_s: test_s_before + part_s,
        particle_steps_per_s,
        dt,
        critical_dt,
    })
}

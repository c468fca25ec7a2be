//! A complete test job from a scene: genesis, the loading test, and the analysis of its record.
//! The CLI's `run`, `calibrate` and `bench` all go through here, so they measure the same thing.

use crate::loading::{run_ucs, Control, Progress, TestRecord};
use crate::measurement::{analyse, CompressionResults};
use crate::scene::{Scene, TestKind};
use crate::specimen::{build, GenesisStage, Specimen};
use std::time::Instant;

/// What a job produced.
pub struct JobOutcome {
    pub specimen: Specimen,
    pub record: TestRecord,
    pub results: CompressionResults,
    pub warnings: Vec<String>,
    /// Wall-clock seconds of genesis and of the test.
    pub genesis_s: f64,
    pub test_s: f64,
    /// Particle-steps per second during the test.
    pub particle_steps_per_s: f64,
    /// The time step used at the start of the test and its critical value, s.
    pub dt: f64,
    pub critical_dt: f64,
}

/// A job that cannot run with this scene once the specimen exists.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error("field `solver.fixed_timestep_s` = {dt:e}: above the critical time step {critical:.3e} s of the generated specimen")]
    TimestepAboveCritical { dt: f64, critical: f64 },
}

/// Observer hooks for a job: genesis stages, and test progress (which can stop the test).
pub trait JobObserver {
    fn genesis(&mut self, _stage: GenesisStage) {}
    fn test(&mut self, _progress: Progress) -> Control {
        Control::Continue
    }
}

/// An observer that watches nothing.
pub struct Silent;
impl JobObserver for Silent {}

pub fn run(scene: &Scene, observer: &mut dyn JobObserver) -> Result<JobOutcome, JobError> {
    let t0 = Instant::now();
    let (mut specimen, mut solver) = build(scene, &mut |s| observer.genesis(s));
    solver.invalidate();
    solver.prepare(&mut specimen.model);
    let critical_dt = solver.critical_timestep();
    let dt = specimen.model.dt;
    if let Some(fixed) = scene.solver.fixed_timestep_s {
        if fixed > critical_dt {
            return Err(JobError::TimestepAboveCritical {
                dt: fixed,
                critical: critical_dt,
            });
        }
    }
    let genesis_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let record = match scene.loading.test {
        TestKind::Ucs => run_ucs(&mut specimen, &mut solver, &scene.loading, &mut |p| {
            observer.test(p)
        }),
    };
    let test_s = t1.elapsed().as_secs_f64();
    let results = analyse(&record);
    let warnings = results.warnings(
        scene.loading.platen_balance_tolerance,
        scene.loading.energy_ratio_tolerance,
    );
    let particle_steps_per_s =
        specimen.model.particles.len() as f64 * record.steps as f64 / test_s.max(1e-9);
    Ok(JobOutcome {
        specimen,
        record,
        results,
        warnings,
        genesis_s,
        test_s,
        particle_steps_per_s,
        dt,
        critical_dt,
    })
}

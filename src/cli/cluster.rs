//! Where a study's runs go (`--executor local|slurm` and the Slurm options), `rockdem unit`
//! (one unit of a study, the cluster task's command) and `rockdem collect` (a study carried on
//! from the command that started it, recorded in `DIR/study.json`).

use super::*;
use anyhow::{Context, Result};
use rockdem::studies::cluster::{Slurm, Units, Work};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Duration;

/// Where a study's runs go.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Executor {
    /// On this machine's threads (the study's `parallel` at a time).
    #[default]
    Local,
    /// As Slurm job arrays (sbatch), one task per run; the binary and --out must be on a file
    /// system every node shares.
    Slurm,
}

/// The executor and, for Slurm, how the arrays are submitted.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ExecutorArgs {
    /// local: this machine's threads. slurm: one job-array task per run (`rockdem unit`),
    /// resumable and byte-identical to a local run.
    #[arg(long, value_enum, default_value_t)]
    pub executor: Executor,
    /// With --executor slurm: submit and return at once; a chained job (`rockdem collect
    /// DIR`) carries the study on when the arrays finish. Without it the command waits, with
    /// a progress bar.
    #[arg(long)]
    pub no_wait: bool,
    /// CPUs per task (default 1); results do not depend on it.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub cpus_per_task: u64,
    /// Tasks of one array running at once (`--array=…%M`); default: as many as the cluster gives.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_running: Option<u64>,
    /// Minutes per task; default: 3 × the longest unit finished so far (+ 5), or an estimate
    /// from the specimen's size before any has finished.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub time_limit_min: Option<u64>,
    /// Slurm partition of the arrays (sbatch --partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm account charged (sbatch --account).
    #[arg(long)]
    pub account: Option<String>,
    /// Slurm quality of service (sbatch --qos).
    #[arg(long)]
    pub qos: Option<String>,
    /// Any other sbatch option, as written (repeatable): --sbatch-arg=--mem-per-cpu=2G
    #[arg(long, allow_hyphen_values = true)]
    pub sbatch_arg: Vec<String>,
    /// Seconds between looks at the queue while waiting.
    #[arg(long, default_value_t = 10.0)]
    pub poll_s: f64,
}

impl ExecutorArgs {
    /// The Slurm executor, or None for the local one.
    pub fn slurm(&self) -> Result<Option<Slurm>> {
        if self.executor == Executor::Local {
            if self.no_wait {
                return Err(InputError::Executor("--no-wait needs --executor slurm".into()).into());
            }
            return Ok(None);
        }
        if !(self.poll_s > 0.0 && self.poll_s.is_finite()) {
            return Err(InputError::Executor(format!(
                "--poll-s {}: must be positive",
                self.poll_s
            ))
            .into());
        }
        let binary = std::env::current_exe()
            .and_then(|p| p.canonicalize())
            .context("cannot locate this rockdem binary for the cluster's tasks")?;
        let mut sbatch_args = Vec::new();
        for (key, value) in [
            ("partition", &self.partition),
            ("account", &self.account),
            ("qos", &self.qos),
        ] {
            if let Some(v) = value {
                sbatch_args.push(format!("--{key}={v}"));
            }
        }
        sbatch_args.extend(self.sbatch_arg.iter().cloned());
        Ok(Some(Slurm {
            binary,
            cpus_per_task: self.cpus_per_task as usize,
            max_running: self.max_running.map(|m| m as usize),
            time_limit_min: self.time_limit_min,
            sbatch_args,
            wait: !self.no_wait,
            poll: Duration::from_secs_f64(self.poll_s),
        }))
    }
}

/// The file that records how a study on the cluster was started.
pub const STUDY_FILE: &str = "study.json";

/// The command that started a study, and where: what `rockdem collect` runs again.
#[derive(Debug, Serialize, Deserialize)]
pub struct StudyRecord {
    /// The arguments after the program's name.
    pub args: Vec<String>,
    pub cwd: PathBuf,
}

/// Set by `rockdem collect`: the command it runs is the recorded one, not to be recorded again.
pub static CARRIED_ON: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Records this command in `DIR/study.json` (a cluster study), so `rockdem collect DIR` and
/// the chained collect jobs can carry it on.
pub fn record_study(dir: &Path) -> Result<()> {
    if CARRIED_ON.load(std::sync::atomic::Ordering::Relaxed) {
        return Ok(());
    }
    let record = StudyRecord {
        args: std::env::args().skip(1).collect(),
        cwd: std::env::current_dir().context("cannot read the current folder")?,
    };
    let path = dir.join(STUDY_FILE);
    let tmp = dir.join(format!("{STUDY_FILE}.partial"));
    std::fs::write(&tmp, serde_json::to_string_pretty(&record)?)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Reads `DIR/study.json`.
pub fn read_study(dir: &Path) -> Result<StudyRecord> {
    let path = dir.join(STUDY_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        InputError::Executor(format!(
            "cannot read {}: {e} (collect carries on a study started with --executor slurm)",
            path.display()
        ))
    })?;
    Ok(serde_json::from_str(&text)
        .map_err(|e| InputError::Executor(format!("{}: {e}", path.display())))?)
}

/// A gap study's outcome: its report, or None when a stage was left running on the cluster
/// (said on stdout: that is not a failure).
pub fn finished<T>(
    result: Result<T, rockdem::studies::gap::GapError>,
    dir: &Path,
) -> Result<Option<T>> {
    use rockdem::studies::cluster::ClusterError;
    use rockdem::studies::gap::GapError;
    match result {
        Ok(r) => Ok(Some(r)),
        Err(GapError::Cluster(ClusterError::Pending(s))) => {
            println!("{s}; or run `rockdem collect {}`", dir.display());
            Ok(None)
        }
        Err(e) => Err(e.into()),
    }
}

/// `rockdem unit DIR --index I`: one unit of a study.
#[derive(clap::Args)]
pub struct UnitCommand {
    /// The study folder (holds units.json).
    pub dir: PathBuf,
    /// The unit's index in DIR/units.json.
    #[arg(long)]
    pub index: usize,
}

impl UnitCommand {
    pub fn run(&self) -> Result<()> {
        let units = Units::read(&self.dir).map_err(|e| InputError::Executor(e.to_string()))?;
        let Some(unit) = units.get(self.index) else {
            return Err(InputError::Executor(format!(
                "{}: no unit {} (the list holds {})",
                self.dir
                    .join(rockdem::studies::cluster::UNITS_FILE)
                    .display(),
                self.index,
                units.units.len()
            ))
            .into());
        };
        if unit.is_complete(&self.dir) {
            println!("unit {} ({}): already complete", unit.index, unit.name);
            return Ok(());
        }
        let t = Instant::now();
        match &unit.work {
            Work::Test { scene } => {
                let out = run_test_unit(&self.dir, &unit.name, scene)?;
                println!(
                    "unit {} ({}): {}",
                    unit.index,
                    unit.name,
                    results_line(&out, t)
                );
            }
            Work::Programme {
                scene, programme, ..
            } => {
                rockdem::studies::gap::run_cached(&self.dir, &unit.name, scene, programme)?;
                println!(
                    "unit {} ({}): programme done ({:.0} s)",
                    unit.index,
                    unit.name,
                    t.elapsed().as_secs_f64()
                );
            }
        }
        Ok(())
    }
}

/// `rockdem collect DIR`: the study's command again.
#[derive(clap::Args)]
pub struct CollectCommand {
    /// The study folder (holds study.json).
    pub dir: PathBuf,
    /// Submit what is missing and return (what the chained collect jobs do).
    #[arg(long)]
    pub no_wait: bool,
}

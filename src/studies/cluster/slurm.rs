//! The Slurm executor: a stage's incomplete units as a job array, waited for or left to run.
//!
//! For each submission `DIR/slurm/sub-N/` holds the script (`job.sh`: `#SBATCH --array=0-K%M`,
//! `--cpus-per-task`, `--time`, the user's extra options; task k runs unit `units[k]` by
//! `rockdem unit DIR --index I`) and each task's `task-K.out` / `task-K.err`. `DIR/slurm/jobs.json`
//! records every submission (job id, stage, units), so a later command knows which units are
//! still queued or running and never submits one twice.
//!
//! Waiting polls `squeue` for the recorded jobs (one progress report per unit that completes)
//! until none of their tasks is left; a unit whose task has gone and left no complete output is
//! reported by name with the task's state (`scontrol`) and the end of its error file, and is
//! submitted again by the next command. Not waiting (`wait: false`), a job that runs
//! `rockdem collect DIR --no-wait` is chained after the arrays (`--dependency=afterok`), so
//! the study moves on to its next stage, or writes its tables, when they finish.
//!
//! The time limit of an array is, unless given, 3 × the longest unit this study has finished
//! (+ 5 min), or before any has finished `ESTIMATE_SAFETY` × tests × particles ×
//! `SECONDS_PER_PARTICLE_TEST`; never under 10 min.
//!
//! The nodes must see the binary and DIR at the same paths (a shared file system). A task that
//! left the queue without leaving its output file in `DIR/slurm/` ran where DIR is not shared:
//! the wait stops there and says so.

use super::error::{ClusterError, FailedUnit, Submitted};
use super::queue::{queued, task_state, tool};
use super::units::{Unit, Units, Work};
use crate::io::error::FileError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Core-seconds per disk for one test, about: the slowest test per disk measured, the Heishan
/// UCS test (~9,400 disks, 0.1 m/s, 1 % strain to the peak: 125 s on 2 threads, README), is
/// 0.027; a REV specimen or a gap programme's tests cost less per disk.
pub const SECONDS_PER_PARTICLE_TEST: f64 = 0.03;
/// How far over that estimate a task may run before Slurm stops it.
pub const ESTIMATE_SAFETY: f64 = 4.0;
const MIN_TIME_LIMIT_MIN: u64 = 10;
/// Slurm's default `MaxArraySize` is 1001: a larger stage goes in several arrays.
const MAX_ARRAY_TASKS: usize = 1000;

const JOBS_FILE: &str = "jobs.json";

/// How a study uses the cluster (`--executor slurm` and its options).
#[derive(Debug, Clone)]
pub struct Slurm {
    /// The rockdem the nodes run (this one: its absolute path).
    pub binary: PathBuf,
    pub cpus_per_task: usize,
    /// Tasks of one array running at once (`%M`); None: as many as the cluster gives.
    pub max_running: Option<usize>,
    /// Minutes per task; None: estimated (module doc).
    pub time_limit_min: Option<u64>,
    /// More `sbatch` options, as written (`--partition=short`, `--account=rock`, `--qos=low`).
    pub sbatch_args: Vec<String>,
    /// Wait for the stage (true), or submit it with a chained collect job and return.
    pub wait: bool,
    pub poll: Duration,
}

/// What a dispatched stage came to.
#[derive(Debug, Clone, PartialEq)]
pub enum Dispatch {
    /// Every unit is complete.
    Complete,
    /// Units are queued or running; the chained collect job carries the study on.
    Submitted(Submitted),
}

/// What a dispatch tells its caller as it goes.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// The unit of this name is complete (found so, or just finished).
    Complete(&'a str),
    /// A unit that ran before and did not complete (failed, cancelled, its node lost) is
    /// submitted again.
    Again(&'a FailedUnit),
}

/// One `sbatch` of the study.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Submission {
    /// `sub-N`'s N.
    n: usize,
    job: u64,
    stage: String,
    /// Unit index of each array task; empty for a collect job.
    units: Vec<usize>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Jobs {
    submissions: Vec<Submission>,
}

impl Jobs {
    fn read(dir: &Path) -> Result<Jobs, FileError> {
        let path = dir.join("slurm").join(JOBS_FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map_err(FileError::json(&path)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Jobs::default()),
            Err(e) => Err(FileError::io("read", &path)(e)),
        }
    }

    fn write(&self, dir: &Path) -> Result<(), FileError> {
        let path = dir.join("slurm").join(JOBS_FILE);
        let tmp = path.with_extension("json.partial");
        let text = serde_json::to_string_pretty(self).map_err(FileError::json(&tmp))?;
        std::fs::write(&tmp, text).map_err(FileError::io("write", &tmp))?;
        std::fs::rename(&tmp, &path).map_err(FileError::io("write", &path))
    }

    fn next_n(&self) -> usize {
        self.submissions.iter().map(|s| s.n + 1).max().unwrap_or(0)
    }
}

/// Characters a path in a job script may not hold (Slurm's `#SBATCH` lines are not quoted).
fn check_path(path: &Path) -> Result<(), ClusterError> {
    let text = path.to_string_lossy();
    if let Some(c) = text
        .chars()
        .find(|c| c.is_whitespace() || "'\"$`\\%".contains(*c))
    {
        return Err(ClusterError::Path {
            path: path.to_path_buf(),
            why: format!(
                "holds {c:?}, which a job script cannot carry unquoted; choose a folder without it"
            ),
        });
    }
    Ok(())
}

fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .map(str::to_string)
        })
        .unwrap_or_default()
}

/// A time limit in Slurm's `H:MM:SS`.
fn minutes(limit: u64) -> String {
    format!("{}:{:02}:00", limit / 60, limit % 60)
}

/// Each unit's latest task: (job, task, submission).
fn owners(submissions: &[Submission]) -> BTreeMap<usize, (u64, usize, usize)> {
    submissions
        .iter()
        .flat_map(|s| {
            s.units
                .iter()
                .enumerate()
                .map(move |(k, &u)| (u, (s.job, k, s.n)))
        })
        .collect()
}

/// What is known of a unit whose task has gone without completing it.
fn failed_unit(dir: &Path, unit: &Unit, job: u64, task: usize, n: usize) -> FailedUnit {
    let err_file = dir
        .join("slurm")
        .join(format!("sub-{n}"))
        .join(format!("task-{task}.err"));
    FailedUnit {
        name: unit.name.clone(),
        index: unit.index,
        task: format!("{job}_{task}"),
        state: task_state(job, task),
        last_error: last_line(&err_file),
        err_file,
    }
}

impl Slurm {
    /// The minutes a task of these units may run (module doc).
    fn time_limit(&self, dir: &Path, units: &Units, todo: &[&Unit]) -> u64 {
        if let Some(m) = self.time_limit_min {
            return m.max(1);
        }
        let measured = units
            .units
            .iter()
            .filter_map(|u| u.finished_wall_s(dir))
            .fold(None::<f64>, |m, w| Some(m.map_or(w, |m| m.max(w))));
        let minutes = match measured {
            Some(w) => 3.0 * w / 60.0 + 5.0,
            None => {
                let worst = todo
                    .iter()
                    .map(|u| u.tests() as f64 * u.particles())
                    .fold(0.0, f64::max);
                ESTIMATE_SAFETY * worst * SECONDS_PER_PARTICLE_TEST
                    / self.cpus_per_task.max(1) as f64
                    / 60.0
            }
        };
        (minutes.ceil() as u64).max(MIN_TIME_LIMIT_MIN)
    }

    /// The job-array script of one submission.
    fn script(&self, dir: &Path, n: usize, stage: &str, units: &[usize], limit_min: u64) -> String {
        let sub = dir.join("slurm").join(format!("sub-{n}"));
        let mut s = String::from("#!/bin/bash\n");
        s += &format!("#SBATCH --job-name=rockdem-{stage}\n");
        s += &format!(
            "#SBATCH --array=0-{}{}\n",
            units.len() - 1,
            self.max_running
                .map(|m| format!("%{m}"))
                .unwrap_or_default()
        );
        s += &format!("#SBATCH --cpus-per-task={}\n", self.cpus_per_task.max(1));
        s += &format!("#SBATCH --time={}\n", minutes(limit_min));
        s += &format!("#SBATCH --output={}/task-%a.out\n", sub.display());
        s += &format!("#SBATCH --error={}/task-%a.err\n", sub.display());
        for a in &self.sbatch_args {
            s += &format!("#SBATCH {a}\n");
        }
        s += &format!(
            "# rockdem study {}, stage {stage}: array task k runs unit units[k] of units.json\n",
            dir.display()
        );
        s += "set -euo pipefail\n";
        s += &format!("bin={}\n", self.binary.display());
        s += "[ -x \"$bin\" ] || { echo \"$bin is not on node $(hostname): the binary and the study folder must be on a file system every node shares\" >&2; exit 2; }\n";
        let list: Vec<String> = units.iter().map(|u| u.to_string()).collect();
        s += &format!("units=({})\n", list.join(" "));
        s += &format!(
            "exec \"$bin\" --quiet --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" unit {} --index \"${{units[$SLURM_ARRAY_TASK_ID]}}\"\n",
            dir.display()
        );
        s
    }

    fn sbatch(&self, args: Vec<String>) -> Result<u64, ClusterError> {
        let text = tool("sbatch", &args)?;
        // --parsable: "JOBID" or "JOBID;CLUSTER".
        let id = text.trim().split(';').next().unwrap_or("");
        id.parse().map_err(|_| ClusterError::Tool {
            tool: "sbatch",
            what: args.join(" "),
            message: format!("answered {:?}, not a job id", text.trim()),
        })
    }

    /// Runs a stage's units on the cluster: registers them in `DIR/units.json`, submits those
    /// neither complete nor queued, then waits for them (`progress` is told each unit's name
    /// as it completes) or chains a collect job and returns.
    pub fn dispatch(
        &self,
        dir: &Path,
        stage: &str,
        work: Vec<(String, Work)>,
        progress: &dyn Fn(Event),
    ) -> Result<Dispatch, ClusterError> {
        let dir = &std::path::absolute(dir).map_err(|e| FileError::io("resolve", dir)(e))?;
        check_path(dir)?;
        check_path(&self.binary)?;
        let slurm_dir = dir.join("slurm");
        std::fs::create_dir_all(&slurm_dir).map_err(FileError::io("create", &slurm_dir))?;
        let mut units = Units::read(dir)?;
        let indices = units.register(stage, work);
        units.write(dir)?;
        let mut jobs = Jobs::read(dir)?;
        let live = queued(&jobs.submissions.iter().map(|s| s.job).collect::<Vec<_>>())?;
        let in_flight: BTreeSet<usize> = jobs
            .submissions
            .iter()
            .flat_map(|s| {
                s.units
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| live.contains(&(s.job, *k)))
                    .map(|(_, &u)| u)
            })
            .collect();
        let mut done: BTreeSet<usize> = BTreeSet::new();
        for &i in &indices {
            if units.units[i].is_complete(dir) {
                done.insert(i);
                progress(Event::Complete(&units.units[i].name));
            }
        }
        if done.len() == indices.len() {
            return Ok(Dispatch::Complete);
        }
        let todo: Vec<usize> = indices
            .iter()
            .copied()
            .filter(|i| !done.contains(i) && !in_flight.contains(i))
            .collect();
        let last_owner = owners(&jobs.submissions);
        for &i in &todo {
            if let Some(&(job, k, n)) = last_owner.get(&i) {
                progress(Event::Again(&failed_unit(dir, &units.units[i], job, k, n)));
            }
        }
        let todo_units: Vec<&Unit> = todo.iter().map(|&i| &units.units[i]).collect();
        let limit = self.time_limit(dir, &units, &todo_units);
        for chunk in todo.chunks(MAX_ARRAY_TASKS) {
            let n = jobs.next_n();
            let sub = slurm_dir.join(format!("sub-{n}"));
            std::fs::create_dir_all(&sub).map_err(FileError::io("create", &sub))?;
            let script = sub.join("job.sh");
            std::fs::write(&script, self.script(dir, n, stage, chunk, limit))
                .map_err(FileError::io("write", &script))?;
            let job = self.sbatch(vec!["--parsable".into(), script.display().to_string()])?;
            jobs.submissions.push(Submission {
                n,
                job,
                stage: stage.to_string(),
                units: chunk.to_vec(),
            });
            jobs.write(dir)?;
        }
        let mine: Vec<Submission> = jobs
            .submissions
            .iter()
            .filter(|s| {
                s.units
                    .iter()
                    .any(|u| indices.contains(u) && !done.contains(u))
            })
            .cloned()
            .collect();
        if !self.wait {
            let arrays = mine.iter().map(|s| s.job).collect();
            return self.chain_collect(dir, stage, &mut jobs, arrays, indices.len() - done.len());
        }
        let owner = owners(&mine);
        let job_ids: Vec<u64> = mine.iter().map(|s| s.job).collect();
        loop {
            let live = queued(&job_ids)?;
            for &i in &indices {
                if !done.contains(&i) && units.units[i].is_complete(dir) {
                    done.insert(i);
                    progress(Event::Complete(&units.units[i].name));
                }
            }
            // A task gone from the queue without its output file here ran where DIR is not
            // visible.
            for (&u, &(job, k, n)) in &owner {
                if done.contains(&u) || live.contains(&(job, k)) {
                    continue;
                }
                let out_file = slurm_dir
                    .join(format!("sub-{n}"))
                    .join(format!("task-{k}.out"));
                // A task cancelled before it started leaves no file either: that is a failed
                // unit (reported below), not a file system the node cannot see.
                if !out_file.exists() && !task_state(job, k).starts_with("CANCELLED") {
                    return Err(ClusterError::NotShared {
                        task: format!("{job}_{k}"),
                        out_file,
                        dir: dir.clone(),
                        binary: self.binary.clone(),
                    });
                }
            }
            if owner.values().all(|&(job, k, _)| !live.contains(&(job, k))) {
                break;
            }
            std::thread::sleep(self.poll);
        }
        let failed: Vec<FailedUnit> = indices
            .iter()
            .filter(|i| !done.contains(i) && !units.units[**i].is_complete(dir))
            .map(|&i| {
                let (job, k, n) = owner[&i];
                failed_unit(dir, &units.units[i], job, k, n)
            })
            .collect();
        if failed.is_empty() {
            Ok(Dispatch::Complete)
        } else {
            Err(ClusterError::Incomplete { failed })
        }
    }

    /// Not waiting: a job that runs `rockdem collect DIR --no-wait` after this stage's arrays,
    /// unless one already waits.
    fn chain_collect(
        &self,
        dir: &Path,
        stage: &str,
        jobs: &mut Jobs,
        arrays: Vec<u64>,
        pending: usize,
    ) -> Result<Dispatch, ClusterError> {
        let live = queued(&jobs.submissions.iter().map(|s| s.job).collect::<Vec<_>>())?;
        // This command may itself be the collect job: it does not wait for itself.
        let me: Option<u64> = std::env::var("SLURM_JOB_ID")
            .ok()
            .and_then(|v| v.parse().ok());
        let waiting = jobs
            .submissions
            .iter()
            .any(|s| s.units.is_empty() && Some(s.job) != me && live.contains(&(s.job, 0)));
        let collect = if waiting {
            None
        } else {
            let n = jobs.next_n();
            let deps: Vec<String> = arrays.iter().map(|j| j.to_string()).collect();
            let out = dir.join("slurm").join(format!("collect-{n}.out"));
            let job = self.sbatch(
                vec![
                    "--parsable".into(),
                    format!("--job-name=rockdem-collect-{stage}"),
                    format!("--dependency=afterok:{}", deps.join(":")),
                    "--kill-on-invalid-dep=yes".into(),
                    "--cpus-per-task=1".into(),
                    format!("--time={}", minutes(MIN_TIME_LIMIT_MIN)),
                    format!("--output={}", out.display()),
                    format!("--error={}", out.display()),
                    format!(
                        "--wrap={} --quiet collect {} --no-wait",
                        self.binary.display(),
                        dir.display()
                    ),
                ]
                .into_iter()
                .chain(self.sbatch_args.iter().cloned())
                .collect(),
            )?;
            jobs.submissions.push(Submission {
                n,
                job,
                stage: format!("collect-{stage}"),
                units: Vec::new(),
            });
            jobs.write(dir)?;
            Some(job)
        };
        Ok(Dispatch::Submitted(Submitted {
            stage: stage.to_string(),
            units: pending,
            jobs: arrays,
            collect,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_a_script_cannot_carry_is_refused_by_name() {
        let e = check_path(Path::new("/data/my study"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/data/my study") && e.contains("' '"), "{e}");
        assert!(check_path(Path::new("/data/study_1.5")).is_ok());
    }

    #[test]
    fn the_script_runs_each_task_s_unit_with_the_cluster_s_cpus() {
        let s = Slurm {
            binary: "/opt/rockdem".into(),
            cpus_per_task: 4,
            max_running: Some(8),
            time_limit_min: None,
            sbatch_args: vec!["--partition=short".into()],
            wait: true,
            poll: Duration::from_secs(1),
        };
        let text = s.script(Path::new("/data/ks"), 2, "runs", &[3, 5, 9], 75);
        for line in [
            "#SBATCH --array=0-2%8",
            "#SBATCH --cpus-per-task=4",
            "#SBATCH --time=1:15:00",
            "#SBATCH --output=/data/ks/slurm/sub-2/task-%a.out",
            "#SBATCH --partition=short",
            "units=(3 5 9)",
        ] {
            assert!(text.lines().any(|l| l == line), "{line} missing in\n{text}");
        }
        assert!(text.contains("unit /data/ks --index \"${units[$SLURM_ARRAY_TASK_ID]}\""));
    }
}

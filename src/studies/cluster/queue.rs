//! The Slurm client commands a study uses: `sbatch`, `squeue` and `scontrol`, run as
//! programs, their answers read.

use super::error::ClusterError;
use std::collections::BTreeSet;
use std::process::Command;

/// Runs a Slurm client command; its stdout, or an error with what it printed on stderr.
pub(super) fn tool(name: &'static str, args: &[String]) -> Result<String, ClusterError> {
    let out = Command::new(name)
        .args(args)
        .output()
        .map_err(|e| ClusterError::Tool {
            tool: name,
            what: args.join(" "),
            message: if e.kind() == std::io::ErrorKind::NotFound {
                format!("not found: --executor slurm needs the Slurm client tools ({name}) on PATH")
            } else {
                e.to_string()
            },
        })?;
    if !out.status.success() {
        return Err(ClusterError::Tool {
            tool: name,
            what: args.join(" "),
            message: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The tasks of these jobs still in the queue (pending or running), as (job, task).
pub(super) fn queued(jobs: &[u64]) -> Result<BTreeSet<(u64, usize)>, ClusterError> {
    if jobs.is_empty() {
        return Ok(BTreeSet::new());
    }
    let ids: Vec<String> = jobs.iter().map(|j| j.to_string()).collect();
    let args = vec![
        "-h".into(),
        "-r".into(),
        "-j".into(),
        ids.join(","),
        "-o".into(),
        "%i".into(),
    ];
    // squeue refuses a list whose jobs have all left the controller: none is queued then.
    let text = match tool("squeue", &args) {
        Ok(t) => t,
        Err(ClusterError::Tool { message, .. }) if message.contains("Invalid job id") => {
            return Ok(BTreeSet::new())
        }
        Err(e) => return Err(e),
    };
    Ok(text.lines().flat_map(parse_task_ids).collect())
}

/// `12_3` → (12, 3); `12_[4-6,9%2]` → its tasks; a plain `12` (a job without an array) → (12, 0).
fn parse_task_ids(line: &str) -> Vec<(u64, usize)> {
    let line = line.trim();
    let Some((job, tasks)) = line.split_once('_') else {
        return line.parse().map(|j| vec![(j, 0)]).unwrap_or_default();
    };
    let Ok(job) = job.parse::<u64>() else {
        return Vec::new();
    };
    let tasks = tasks.trim_start_matches('[').trim_end_matches(']');
    let tasks = tasks.split('%').next().unwrap_or("");
    let mut out = Vec::new();
    for part in tasks.split(',') {
        match part.split_once('-') {
            Some((a, b)) => {
                if let (Ok(a), Ok(b)) = (a.parse::<usize>(), b.parse::<usize>()) {
                    out.extend((a..=b).map(|t| (job, t)));
                }
            }
            None => {
                if let Ok(t) = part.parse() {
                    out.push((job, t));
                }
            }
        }
    }
    out
}

/// Slurm's record of one finished task, while the controller still holds it.
pub(super) fn task_state(job: u64, task: usize) -> String {
    let args = vec![
        "-o".into(),
        "show".into(),
        "job".into(),
        format!("{job}_{task}"),
    ];
    let Ok(text) = tool("scontrol", &args) else {
        return "state no longer known to the controller".into();
    };
    let field = |key: &str| {
        text.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .map(str::to_string)
    };
    match (field("JobState="), field("ExitCode=")) {
        (Some(s), Some(x)) => format!("{s}, exit {x}"),
        (Some(s), None) => s,
        _ => "state no longer known to the controller".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squeue_task_ids_read_in_every_form() {
        assert_eq!(parse_task_ids("12_3"), vec![(12, 3)]);
        assert_eq!(
            parse_task_ids("12_[4-6,9%2]"),
            vec![(12, 4), (12, 5), (12, 6), (12, 9)]
        );
        assert_eq!(parse_task_ids("7"), vec![(7, 0)]);
        assert!(parse_task_ids("garbage").is_empty());
    }
}

//! The learning curve of a SAC generation: one JSON line per episode a learner plays, in
//! `ROOT/streams/{learner_GG|task_NN}.metrics.jsonl` beside its checkpoint, with CleanRL's
//! metric names (`charts/episodic_return`, `losses/qf1_loss`, ...). Each learner has its own
//! file because learners run in parallel.
//!
//! A resumed learner first cuts its log back to the checkpoint it resumes from (the lines it
//! will play again, and a line a kill left half-written), so a run that was stopped and resumed
//! writes the same file as one that never stopped.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::DataError;
use crate::dataset::write_atomic;
use crate::sac_stream::EpisodeLog;

/// One line of the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogLine {
    /// The learner's environment steps over all its tasks after the episode (the x axis).
    pub global_step: u64,
    /// The task.
    pub task: usize,
    /// The episode's index among the task's episodes.
    pub episode: u64,
    /// Return under the per-step reward the learner learns from.
    #[serde(rename = "charts/episodic_return")]
    pub episodic_return: f64,
    /// Steps of the episode.
    #[serde(rename = "charts/episodic_length")]
    pub episodic_length: u64,
    /// Whether the task's success flag was set.
    #[serde(rename = "charts/success")]
    pub success: bool,
    /// Whether the simulator faulted (the episode is not in the stream).
    #[serde(rename = "charts/faulted")]
    pub faulted: bool,
    /// Gradient updates during the episode (0 in the warm-up; the losses are then absent).
    #[serde(rename = "losses/updates")]
    pub updates: u64,
    /// Mean critic 1 loss.
    #[serde(
        rename = "losses/qf1_loss",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub qf1_loss: Option<f64>,
    /// Mean critic 2 loss.
    #[serde(
        rename = "losses/qf2_loss",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub qf2_loss: Option<f64>,
    /// Mean Q₁(s, a) of the update batches.
    #[serde(
        rename = "losses/qf1_values",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub qf1_values: Option<f64>,
    /// Mean Q₂(s, a) of the update batches.
    #[serde(
        rename = "losses/qf2_values",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub qf2_values: Option<f64>,
    /// Mean actor loss.
    #[serde(
        rename = "losses/actor_loss",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub actor_loss: Option<f64>,
    /// Mean temperature loss.
    #[serde(
        rename = "losses/alpha_loss",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub alpha_loss: Option<f64>,
    /// α after the episode.
    #[serde(
        rename = "losses/alpha",
        skip_serializing_if = "Option::is_none",
        default
    )]
    pub alpha: Option<f64>,
}

impl From<&EpisodeLog> for LogLine {
    fn from(log: &EpisodeLog) -> Self {
        let l = log.losses.map(|l| l.mean);
        Self {
            global_step: log.learner_steps,
            task: log.task,
            episode: log.episode,
            episodic_return: log.episode_return,
            episodic_length: log.length,
            success: log.success,
            faulted: log.faulted,
            updates: log.losses.map_or(0, |l| l.updates),
            qf1_loss: l.map(|l| l.qf1_loss),
            qf2_loss: l.map(|l| l.qf2_loss),
            qf1_values: l.map(|l| l.qf1_values),
            qf2_values: l.map(|l| l.qf2_values),
            actor_loss: l.and_then(|l| l.actor_loss),
            alpha_loss: l.and_then(|l| l.alpha_loss),
            alpha: l.map(|l| l.alpha),
        }
    }
}

/// A learner's open log.
pub struct SacLog {
    path: PathBuf,
    out: BufWriter<File>,
}

impl SacLog {
    /// Opens the log at `path` for a learner that stands at `resumed` environment steps: lines
    /// past that are dropped (a fresh learner, `resumed` = 0, starts an empty log). A line that
    /// does not parse is dropped if it is the last (a write a kill cut short) and an error
    /// naming the file and line otherwise.
    pub fn open(path: &Path, resumed: u64) -> Result<Self, DataError> {
        let mut kept = Vec::new();
        if resumed > 0 && path.exists() {
            let file = File::open(path).map_err(DataError::io(path))?;
            let lines: Vec<String> = BufReader::new(file)
                .lines()
                .collect::<Result<_, _>>()
                .map_err(DataError::io(path))?;
            for (i, text) in lines.iter().enumerate() {
                match serde_json::from_str::<LogLine>(text) {
                    Ok(line) if line.global_step <= resumed => {
                        kept.extend_from_slice(text.as_bytes());
                        kept.push(b'\n');
                    }
                    Ok(_) => {}
                    Err(_) if i + 1 == lines.len() => {}
                    Err(e) => {
                        return Err(DataError::Malformed {
                            path: path.to_path_buf(),
                            message: format!("line {}: {e}", i + 1),
                        });
                    }
                }
            }
        }
        write_atomic(path, &kept)?;
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(DataError::io(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
        })
    }

    /// Appends the line of one episode.
    pub fn append(&mut self, log: &EpisodeLog) -> Result<(), DataError> {
        let line = serde_json::to_string(&LogLine::from(log)).expect("a log line serialises");
        writeln!(self.out, "{line}").map_err(DataError::io(&self.path))
    }

    /// Writes what is buffered to the file (before a checkpoint, so the log is never behind
    /// the checkpoint it resumes from).
    pub fn flush(&mut self) -> Result<(), DataError> {
        self.out.flush().map_err(DataError::io(&self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sac_stream::EpisodeLosses;
    use model::sac::SacMetrics;

    fn episode(step: u64, losses: bool) -> EpisodeLog {
        EpisodeLog {
            task: 3,
            episode: step / 10,
            length: 10,
            episode_return: -1.5,
            success: false,
            faulted: false,
            learner_steps: step,
            losses: losses.then_some(EpisodeLosses {
                updates: 10,
                mean: SacMetrics {
                    qf1_loss: 0.5,
                    qf2_loss: 0.25,
                    qf1_values: -2.0,
                    qf2_values: -2.5,
                    actor_loss: Some(1.0),
                    alpha_loss: None,
                    alpha: 0.2,
                },
            }),
        }
    }

    #[test]
    fn lines_carry_cleanrl_names_and_a_resume_cuts_back_to_its_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("learner_00.metrics.jsonl");
        let mut log = SacLog::open(&path, 0).unwrap();
        for step in [10, 20, 30, 40] {
            log.append(&episode(step, step > 20)).unwrap();
        }
        log.flush().unwrap();
        drop(log);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(
            lines[0].contains(r#""charts/episodic_return":-1.5"#),
            "{}",
            lines[0]
        );
        assert!(!lines[0].contains("losses/qf1_loss"), "warm-up: no losses");
        assert!(
            lines[3].contains(r#""losses/qf1_values":-2.0"#),
            "{}",
            lines[3]
        );
        assert!(!lines[3].contains("alpha_loss"), "{}", lines[3]);

        // a kill after step 40 left half a line; the checkpoint is at 20
        std::fs::write(&path, format!("{text}{{\"global_step\": 5")).unwrap();
        let mut log = SacLog::open(&path, 20).unwrap();
        log.append(&episode(30, true)).unwrap();
        log.flush().unwrap();
        let again = std::fs::read_to_string(&path).unwrap();
        assert_eq!(again, format!("{}\n{}\n{}\n", lines[0], lines[1], lines[2]));

        // a broken line before the end is an error naming the file and line
        std::fs::write(&path, format!("{}\nnot json\n{}\n", lines[0], lines[1])).unwrap();
        let err = SacLog::open(&path, 20).err().unwrap().to_string();
        assert!(
            err.contains("learner_00.metrics.jsonl") && err.contains("line 2"),
            "{err}"
        );
        // a fresh learner starts an empty log
        SacLog::open(&path, 0).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "");
    }
}

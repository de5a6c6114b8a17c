//! The rollout recorder: an animated GIF of each chosen evaluation episode, drawn headless in
//! pure Rust through the problem's cameras ([`Film`]), with a JSON sidecar of how the episode
//! went. It watches the scored episodes themselves
//! ([`rollout_observed`](crate::rollout_observed)), so a GIF shows the very episode whose
//! return the table counts, not a replay.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use physics_envs::{Env, ProblemSpec, Step};
use serde::{Deserialize, Serialize};

use crate::film::Film;
use crate::io::write_atomic;
use crate::{EpisodeOutcome, EvalError, RolloutObserver};

/// At most about this many frames per episode: the recorder keeps every `stride`-th step.
pub const MAX_FRAMES: usize = 100;

/// Display time of a frame, in GIF centiseconds (25 frames per second).
const FRAME_DELAY_CS: u16 = 4;

/// How long the last frame stays, centiseconds.
const LAST_FRAME_DELAY_CS: u16 = 150;

/// NeuQuant's sampling factor when a frame is reduced to 256 colours (1 best, 30 fastest).
const QUANTISE_SPEED: i32 = 10;

/// Which episodes to record.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordChoice {
    /// The first this many episodes of each task.
    pub episodes: usize,
    /// Only these task indices (`None`: every evaluated task).
    pub tasks: Option<Vec<usize>>,
}

impl RecordChoice {
    /// Whether episode `episode` of task `task` is chosen.
    pub fn contains(&self, task: usize, episode: usize) -> bool {
        episode < self.episodes && self.tasks.as_ref().is_none_or(|t| t.contains(&task))
    }
}

/// One written GIF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Task index.
    pub task: usize,
    /// Episode number within the task.
    pub episode: usize,
    /// The GIF.
    pub path: PathBuf,
    /// Frames in it.
    pub frames: usize,
    /// How the episode went (as the evaluation scored it).
    pub outcome: EpisodeOutcome,
}

/// `label` as a file name: characters other than ASCII letters, digits, '-' and '_' become '-'.
pub fn slug(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// An episode being recorded.
struct Take {
    encoder: gif::Encoder<Vec<u8>>,
    frames: usize,
    ret: f64,
    success: bool,
}

/// Records chosen episodes of an evaluation as `DIR/LABEL-taskTT-epE.gif`, each with its
/// [`Recording`] beside it as `.json`.
pub struct Recorder {
    film: Film,
    rgb: Vec<u8>,
    problem: String,
    label: String,
    dir: PathBuf,
    choice: RecordChoice,
    stride: usize,
    open: BTreeMap<(usize, usize), Take>,
    written: Vec<Recording>,
    /// The first error met while recording: reported by the episode's `finish`.
    error: Option<EvalError>,
}

impl Recorder {
    /// A recorder of `problem`'s episodes in `choice`, labelled `label` (a method's name),
    /// writing into `dir`.
    pub fn new(problem: &ProblemSpec, label: &str, dir: &Path, choice: RecordChoice) -> Self {
        let film = Film::new(&problem.cameras);
        let (w, h) = film.size();
        Self {
            film,
            rgb: vec![0; (w * h * 3) as usize],
            problem: problem.id.clone(),
            label: label.to_string(),
            dir: dir.to_path_buf(),
            choice,
            stride: problem.episode_len.div_ceil(MAX_FRAMES).max(1),
            open: BTreeMap::new(),
            written: Vec::new(),
            error: None,
        }
    }

    /// Every step kept: 1 keeps them all.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The (width, height) of the frames, px.
    pub fn frame_size(&self) -> (u32, u32) {
        self.film.size()
    }

    /// The GIFs written so far, in the order their episodes ended.
    pub fn recordings(&self) -> &[Recording] {
        &self.written
    }

    /// The GIF of episode `episode` of task `task`: `DIR/LABEL-taskTT-epE.gif`, the label
    /// made a file name by [`slug`].
    pub fn path(&self, task: usize, episode: usize) -> PathBuf {
        let label = slug(&self.label);
        self.dir
            .join(format!("{label}-task{task:02}-ep{episode}.gif"))
    }

    fn fail(&self, task: usize, episode: usize, message: String) -> EvalError {
        EvalError::Plot {
            path: self.path(task, episode),
            message,
        }
    }

    /// Draws the current frame of a take and appends it.
    fn add_frame(
        &mut self,
        key: (usize, usize),
        t: usize,
        env: &dyn Env,
        last: bool,
    ) -> Result<(), EvalError> {
        let scene = env.scene();
        let take = self.open.get(&key).expect("an open take");
        let status = if take.success { "   success" } else { "" };
        let caption = [
            format!(
                "{} · task {} · {} · episode {}",
                self.problem, key.0, self.label, key.1
            ),
            format!(
                "t = {t}   return {:.1}{status}   {}",
                take.ret, scene.caption
            ),
        ];
        self.film
            .draw(&scene, &caption, &mut self.rgb)
            .map_err(|m| self.fail(key.0, key.1, m))?;
        let (w, h) = self.film.size();
        let mut frame = gif::Frame::from_rgb_speed(w as u16, h as u16, &self.rgb, QUANTISE_SPEED);
        frame.delay = if last {
            LAST_FRAME_DELAY_CS
        } else {
            FRAME_DELAY_CS
        };
        let take = self.open.get_mut(&key).expect("an open take");
        match take.encoder.write_frame(&frame) {
            Ok(()) => {
                take.frames += 1;
                Ok(())
            }
            Err(e) => Err(self.fail(key.0, key.1, e.to_string())),
        }
    }

    /// Opens a take at the episode's reset.
    fn open_take(&mut self, key: (usize, usize)) -> Result<(), EvalError> {
        let (w, h) = self.film.size();
        let too_big = |d: u32| u16::try_from(d).is_err();
        if too_big(w) || too_big(h) {
            return Err(self.fail(key.0, key.1, format!("{w}×{h} px is too large for a GIF")));
        }
        let mut encoder = gif::Encoder::new(Vec::new(), w as u16, h as u16, &[])
            .map_err(|e| self.fail(key.0, key.1, e.to_string()))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| self.fail(key.0, key.1, e.to_string()))?;
        self.open.insert(
            key,
            Take {
                encoder,
                frames: 0,
                ret: 0.0,
                success: false,
            },
        );
        Ok(())
    }
}

impl RolloutObserver for Recorder {
    fn watches(&self, task: usize, episode: usize) -> bool {
        self.choice.contains(task, episode)
    }

    fn observe(
        &mut self,
        task: usize,
        episode: usize,
        t: usize,
        env: &dyn Env,
        step: Option<&Step>,
    ) {
        if self.error.is_some() {
            return;
        }
        let key = (task, episode);
        let result = match step {
            None => self
                .open_take(key)
                .and_then(|()| self.add_frame(key, t, env, false)),
            Some(step) => {
                if let Some(take) = self.open.get_mut(&key) {
                    take.ret += f64::from(step.reward);
                    take.success |= step.success;
                }
                if t.is_multiple_of(self.stride) || step.done() {
                    self.add_frame(key, t, env, step.done())
                } else {
                    Ok(())
                }
            }
        };
        if let Err(e) = result {
            self.error = Some(e);
        }
    }

    fn finish(
        &mut self,
        task: usize,
        episode: usize,
        outcome: &EpisodeOutcome,
    ) -> Result<(), EvalError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let take = self
            .open
            .remove(&(task, episode))
            .ok_or_else(|| self.fail(task, episode, "the episode's reset was not seen".into()))?;
        let frames = take.frames;
        let bytes = take
            .encoder
            .into_inner()
            .map_err(|e| self.fail(task, episode, e.to_string()))?;
        let path = self.path(task, episode);
        std::fs::create_dir_all(&self.dir).map_err(|source| EvalError::Io {
            path: self.dir.clone(),
            source,
        })?;
        write_atomic(&path, &bytes)?;
        let recording = Recording {
            task,
            episode,
            path,
            frames,
            outcome: *outcome,
        };
        crate::io::save_json(&recording.path.with_extension("json"), &recording)?;
        self.written.push(recording);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_choice_takes_the_first_episodes_of_the_listed_tasks() {
        let all = RecordChoice {
            episodes: 2,
            tasks: None,
        };
        assert!(all.contains(7, 1) && !all.contains(7, 2));
        let some = RecordChoice {
            episodes: 1,
            tasks: Some(vec![3]),
        };
        assert!(some.contains(3, 0) && !some.contains(4, 0) && !some.contains(3, 1));
    }

    #[test]
    fn a_label_becomes_a_file_name() {
        assert_eq!(slug("Task-Learned-DT"), "Task-Learned-DT");
        assert_eq!(slug("L = 30"), "L---30");
        assert_eq!(slug("Task-DT (medium)/x"), "Task-DT--medium--x");
    }
}

//! Per-task checkpoints of a SAC generation: one safetensors file holding a [`TaskLearner`]
//! between two episodes, written atomically ([`write_atomic`]), so a killed `mpdt gen`
//! continues each unfinished task from its last checkpoint and ends with the same bytes.
//!
//! Contents: the learner's complete state under `sac.` ([`Sac::save_state`]: networks,
//! targets, Adam states, α, replay buffer, RNG position, step count); the episodes recorded so
//! far as `stream.{observations,actions,rewards,terminals,timeouts}` (D4RL layout, flags as
//! 0/1); metadata `format`, `version`, `task`, `seed`, `stream.env_steps`, `stream.faulted`,
//! `stream.episodes_started`. Episodes' success flags are not kept, as in the finished streams
//! (the locomotion problems define no success test).

use std::path::Path;

use model::sac::{Sac, SacConfig, StateFile};

use crate::dataset::write_atomic;
use crate::npz::{Array, ArrayData};
use crate::sac_stream::{LearnerStream, TaskLearner};
use crate::{DataError, TaskArrays};

/// `format` of a task checkpoint.
const FORMAT: &str = "mpdt-sac-task";
/// `version` of the layout; bumped when it changes.
const VERSION: u32 = 1;

/// Writes `task`'s checkpoint to `path`, atomically.
pub fn save(path: &Path, task: &TaskLearner) -> Result<(), DataError> {
    let mut file = StateFile::new(path);
    task.learner.save_state(&mut file);
    file.put_value("format", FORMAT);
    file.put_value("version", VERSION);
    file.put_value("task", task.task);
    file.put_value("seed", task.seed);
    file.put_value("stream.env_steps", task.stream.env_steps);
    file.put_value("stream.faulted", task.stream.faulted);
    file.put_value("stream.episodes_started", task.episodes_started);
    let (obs_dim, act_dim) = (task.learner.obs_dim(), task.learner.act_dim());
    let arrays = TaskArrays::from_episodes(&task.stream.episodes, obs_dim, act_dim);
    let flags = |v: &[bool]| -> Vec<f32> { v.iter().map(|&b| f32::from(u8::from(b))).collect() };
    file.put_tensor("stream.observations", &arrays.observations);
    file.put_tensor("stream.actions", &arrays.actions);
    file.put_tensor("stream.rewards", &arrays.rewards);
    file.put_tensor("stream.terminals", &flags(&arrays.terminals));
    file.put_tensor("stream.timeouts", &flags(&arrays.timeouts));
    write_atomic(path, &file.to_bytes()?)
}

/// Reads the checkpoint at `path` of task `task`, refusing one whose learner settings are not
/// `sac` or whose dimensions are not (`obs_dim`, `act_dim`).
pub fn load(
    path: &Path,
    task: usize,
    sac: &SacConfig,
    obs_dim: usize,
    act_dim: usize,
) -> Result<TaskLearner, DataError> {
    let bytes = std::fs::read(path).map_err(DataError::io(path))?;
    let file = StateFile::from_bytes(&bytes, path)?;
    let format: String = file.value("format")?;
    let version: u32 = file.value("version")?;
    if format != FORMAT || version != VERSION {
        return Err(DataError::malformed(
            path,
            format!("format {format} version {version}, expected {FORMAT} {VERSION}"),
        ));
    }
    let learner = Sac::load_state(&file)?;
    let found_task: usize = file.value("task")?;
    let dims = (learner.obs_dim(), learner.act_dim());
    if learner.config() != sac || found_task != task || dims != (obs_dim, act_dim) {
        return Err(DataError::malformed(
            path,
            format!(
                "a checkpoint of task {found_task} with other learner settings or dimensions \
                 {dims:?}; expected task {task}, {:?} (remove it to start the task afresh)",
                (obs_dim, act_dim)
            ),
        ));
    }
    let n = file.tensor("stream.rewards", None)?.len() as u64;
    let array = |name: &str, shape: Vec<u64>, flag: bool| -> Result<Array, DataError> {
        let len = shape.iter().product::<u64>() as usize;
        let v = file.tensor(&format!("stream.{name}"), Some(len))?;
        let data = if flag {
            ArrayData::Bool(v.iter().map(|&x| x != 0.0).collect())
        } else {
            ArrayData::F32(v.to_vec())
        };
        Ok(Array {
            name: name.to_string(),
            shape,
            data,
        })
    };
    let arrays = vec![
        array("observations", vec![n, obs_dim as u64], false)?,
        array("actions", vec![n, act_dim as u64], false)?,
        array("rewards", vec![n], false)?,
        array("terminals", vec![n], true)?,
        array("timeouts", vec![n], true)?,
    ];
    let recorded = TaskArrays::from_arrays(arrays, obs_dim, act_dim, path)?;
    Ok(TaskLearner {
        task,
        seed: file.value("seed")?,
        learner,
        stream: LearnerStream {
            episodes: recorded.episodes(),
            env_steps: file.value("stream.env_steps")?,
            faulted: file.value("stream.faulted")?,
        },
        episodes_started: file.value("stream.episodes_started")?,
    })
}

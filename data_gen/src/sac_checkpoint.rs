//! Learner checkpoints of a SAC generation: one safetensors file holding a [`GroupLearner`]
//! between two episodes, written atomically ([`write_atomic`]), so a killed `mpdt gen`
//! continues each unfinished learner from its last checkpoint and ends with the same bytes.
//!
//! Contents: the learner's complete state under `sac.` ([`Sac::save_state`]: networks,
//! targets, Adam states, α, replay buffer, RNG position, step count); metadata `format`,
//! `version`, `seed`, `next` (the next episode's task slot) and `tasks` (their indices, JSON);
//! per task slot `k`, its conditioning `task.k.condition`, the episodes recorded so far as
//! `task.k.{observations,actions,rewards,terminals,timeouts}` (D4RL layout, flags as 0/1) and
//! metadata `task.k.{env_steps,faulted,episodes_started}`. Episodes' success flags are not
//! kept, as in the finished streams (the locomotion problems define no success test).

use std::path::Path;

use model::sac::{Sac, SacConfig, StateFile};

use crate::dataset::write_atomic;
use crate::npz::{Array, ArrayData};
use crate::sac_stream::{GroupLearner, LearnerStream, PlayedTask};
use crate::{DataError, TaskArrays};

/// `format` of a learner checkpoint.
const FORMAT: &str = "mpdt-sac-learner";
/// `version` of the layout; bumped when it changes (3: sealed with a sha256).
const VERSION: u32 = 3;

/// Writes `group`'s checkpoint to `path`, atomically; `obs_dim` is the environment's
/// observation length (the learner's input also holds the conditioning).
pub fn save(path: &Path, group: &GroupLearner, obs_dim: usize) -> Result<(), DataError> {
    let mut file = StateFile::new(path);
    group.learner.save_state(&mut file);
    file.put_value("format", FORMAT);
    file.put_value("version", VERSION);
    file.put_value("seed", group.seed);
    file.put_value("next", group.next);
    let indices: Vec<usize> = group.tasks.iter().map(|t| t.task).collect();
    file.put_value(
        "tasks",
        serde_json::to_string(&indices).expect("indices serialise"),
    );
    let act_dim = group.learner.act_dim();
    let flags = |v: &[bool]| -> Vec<f32> { v.iter().map(|&b| f32::from(u8::from(b))).collect() };
    for (k, t) in group.tasks.iter().enumerate() {
        let key = |name: &str| format!("task.{k}.{name}");
        let arrays = TaskArrays::from_episodes(&t.stream.episodes, obs_dim, act_dim);
        file.put_tensor(&key("condition"), &t.condition);
        file.put_tensor(&key("observations"), &arrays.observations);
        file.put_tensor(&key("actions"), &arrays.actions);
        file.put_tensor(&key("rewards"), &arrays.rewards);
        file.put_tensor(&key("terminals"), &flags(&arrays.terminals));
        file.put_tensor(&key("timeouts"), &flags(&arrays.timeouts));
        file.put_value(&key("env_steps"), t.stream.env_steps);
        file.put_value(&key("faulted"), t.stream.faulted);
        file.put_value(&key("episodes_started"), t.episodes_started);
    }
    write_atomic(path, &file.to_bytes()?)
}

/// Reads the checkpoint at `path` of a learner over `tasks`, refusing one whose tasks, learner
/// settings (`sac`) or dimensions (`obs_dim` observations, `act_dim` actions) differ.
pub fn load(
    path: &Path,
    tasks: &[usize],
    sac: &SacConfig,
    obs_dim: usize,
    act_dim: usize,
) -> Result<GroupLearner, DataError> {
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
    let found: String = file.value("tasks")?;
    let found: Vec<usize> =
        serde_json::from_str(&found).map_err(|e| DataError::malformed(path, e.to_string()))?;
    if learner.config() != sac || found != tasks || learner.act_dim() != act_dim {
        return Err(DataError::malformed(
            path,
            format!(
                "a checkpoint of tasks {found:?} with other learner settings or dimensions; \
                 expected tasks {tasks:?} (remove it to start the learner afresh)"
            ),
        ));
    }
    let played = (0..tasks.len())
        .map(|k| read_task(&file, path, k, tasks[k], obs_dim, act_dim))
        .collect::<Result<Vec<_>, _>>()?;
    let cond = played.first().map_or(0, |t| t.condition.len());
    if learner.obs_dim() != obs_dim + cond {
        return Err(DataError::malformed(
            path,
            format!(
                "learner input {} is not {obs_dim} observations + {cond} conditioning",
                learner.obs_dim()
            ),
        ));
    }
    Ok(GroupLearner {
        seed: file.value("seed")?,
        learner,
        tasks: played,
        next: file.value("next")?,
    })
}

/// Task slot `k` (task index `task`) of a checkpoint.
fn read_task(
    file: &StateFile,
    path: &Path,
    k: usize,
    task: usize,
    obs_dim: usize,
    act_dim: usize,
) -> Result<PlayedTask, DataError> {
    let key = |name: &str| format!("task.{k}.{name}");
    let n = file.tensor(&key("rewards"), None)?.len() as u64;
    let array = |name: &str, shape: Vec<u64>, flag: bool| -> Result<Array, DataError> {
        let len = shape.iter().product::<u64>() as usize;
        let v = file.tensor(&key(name), Some(len))?;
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
    Ok(PlayedTask {
        task,
        condition: file.tensor(&key("condition"), None)?.to_vec(),
        stream: LearnerStream {
            episodes: recorded.episodes(),
            env_steps: file.value(&key("env_steps"))?,
            faulted: file.value(&key("faulted"))?,
        },
        episodes_started: file.value(&key("episodes_started"))?,
    })
}

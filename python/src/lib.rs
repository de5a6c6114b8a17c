//! `mpdt._mpdt`: the Rust side of the Python package. It exposes one task's environment
//! (`RawEnv`), many environments stepped in parallel on the Rust `VecEnv` (`RawVecEnv`) and a
//! problem's spec; `python/mpdt/__init__.py` wraps them as Gymnasium envs.

use eval::film::Film;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use physics_envs::{Env, EnvOptions, Problem, Step, VecEnv};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A Rust error as a Python `ValueError` with its message.
fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The problem `id`, or a `ValueError` naming the known ones.
fn load(id: &str) -> PyResult<Box<dyn Problem>> {
    physics_envs::problem(id).map_err(value_error)
}

/// The registered problem ids.
#[pyfunction]
fn problem_ids() -> Vec<&'static str> {
    physics_envs::problem_ids()
}

/// A problem's spec as a dict: id, name, obs_dim, obs_low and obs_high (the declared bounds,
/// ±inf where there are none), act_dim, task_dim, episode_len, and per task its index, param,
/// split and episode_len.
#[pyfunction]
fn spec<'py>(py: Python<'py>, problem: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = load(problem)?;
    let s = p.spec();
    let d = PyDict::new(py);
    d.set_item("id", &s.id)?;
    d.set_item("name", &s.name)?;
    d.set_item("obs_dim", s.obs_dim)?;
    d.set_item("obs_low", s.obs_bounds.low.clone())?;
    d.set_item("obs_high", s.obs_bounds.high.clone())?;
    d.set_item("act_dim", s.act_dim)?;
    d.set_item("task_dim", s.task_dim)?;
    d.set_item("episode_len", s.episode_len)?;
    d.set_item("has_success", s.has_success)?;
    let tasks = s
        .tasks
        .iter()
        .map(|t| {
            let task = PyDict::new(py);
            task.set_item("index", t.index)?;
            task.set_item("param", t.param.clone())?;
            task.set_item("split", t.split.to_string())?;
            task.set_item("episode_len", t.episode_len)?;
            Ok(task)
        })
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("tasks", tasks)?;
    Ok(d)
}

/// The dict of a step's flags (`success`, and `fault` with its message when the physics broke
/// down).
fn info<'py>(py: Python<'py>, step: &Step) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("success", step.success)?;
    d.set_item("fault", step.fault.map(|f| f.to_string()))?;
    Ok(d)
}

/// One task's environment, with the problem's default episode end and time limit.
#[pyclass(unsendable)]
struct RawEnv {
    env: Box<dyn Env>,
    film: Film,
}

#[pymethods]
impl RawEnv {
    #[new]
    fn new(problem: &str, task: usize) -> PyResult<Self> {
        let p = load(problem)?;
        let env = p
            .make_env(task, EnvOptions::default())
            .map_err(value_error)?;
        Ok(Self {
            env,
            film: Film::new(&p.spec().cameras),
        })
    }

    /// Starts an episode whose initial state `seed` alone decides; the first observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f32>> {
        self.env.reset(seed).into_pyarray(py)
    }

    /// One step: (observation, reward, terminated, truncated, info). A physics fault ends the
    /// episode (truncated) with `info["fault"]` set.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f32,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        // A contiguous action is read in place; a strided view is copied first.
        let step = match action.as_slice() {
            Ok(contiguous) => self.env.step(contiguous),
            Err(_) => self.env.step(&action.as_array().to_vec()),
        }
        .map_err(value_error)?;
        let truncated = step.truncated || step.fault.is_some();
        let info = info(py, &step)?;
        Ok((
            step.obs.into_pyarray(py),
            step.reward,
            step.terminated,
            truncated,
            info,
        ))
    }

    /// The current frame as an RGB array [height, width, 3], drawn through the problem's
    /// cameras (`eval::film`).
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let (w, h) = self.film.size();
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        let scene = self.env.scene();
        self.film
            .draw(&scene, std::slice::from_ref(&scene.caption), &mut rgb)
            .map_err(PyRuntimeError::new_err)?;
        let flat = rgb.into_pyarray(py);
        flat.reshape([h as usize, w as usize, 3])
    }
}

/// Environments of one problem stepped in parallel on all cores (the Rust `VecEnv`).
#[pyclass(unsendable)]
struct RawVecEnv {
    venv: VecEnv,
    act_dim: usize,
}

#[pymethods]
impl RawVecEnv {
    #[new]
    fn new(problem: &str, tasks: Vec<usize>) -> PyResult<Self> {
        let p = load(problem)?;
        let envs = tasks
            .iter()
            .map(|&t| p.make_env(t, EnvOptions::default()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(value_error)?;
        Ok(Self {
            venv: VecEnv::new(envs),
            act_dim: p.spec().act_dim,
        })
    }

    /// Resets every environment, env i with `seeds[i]`; observations [n, obs_dim].
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        if seeds.len() != self.venv.len() {
            return Err(value_error(format!(
                "{} seeds for {} environments",
                seeds.len(),
                self.venv.len()
            )));
        }
        let rows = self.venv.reset(&seeds);
        PyArray2::from_vec2(py, &rows).map_err(value_error)
    }

    /// Resets environment `i` alone; its observation.
    fn reset_one<'py>(
        &mut self,
        py: Python<'py>,
        i: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        if i >= self.venv.len() {
            return Err(value_error(format!(
                "environment {i} of {}",
                self.venv.len()
            )));
        }
        Ok(self.venv.reset_one(i, seed).into_pyarray(py))
    }

    /// Steps every environment with its row of `actions` [n, act_dim], in parallel:
    /// (observations [n, obs_dim], rewards [n], terminated [n], truncated [n], success [n]);
    /// a fault counts as truncated.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = self.venv.len();
        let shape = actions.shape();
        if shape != [n, self.act_dim] {
            return Err(value_error(format!(
                "actions of shape {shape:?}, expected [{n}, {}]",
                self.act_dim
            )));
        }
        let steps = self.venv.step(actions.as_slice()?, &vec![true; n]);
        let mut obs = Vec::with_capacity(n);
        let (mut reward, mut term, mut trunc, mut success) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, s) in steps.into_iter().enumerate() {
            let s = s
                .expect("every environment is stepped")
                .map_err(|e| value_error(format!("environment {i}: {e}")))?;
            reward.push(s.reward);
            term.push(s.terminated);
            trunc.push(s.truncated || s.fault.is_some());
            success.push(s.success);
            obs.push(s.obs);
        }
        Ok((
            PyArray2::from_vec2(py, &obs).map_err(value_error)?,
            reward.into_pyarray(py),
            term.into_pyarray(py),
            trunc.into_pyarray(py),
            success.into_pyarray(py),
        ))
    }
}

/// Steps per second of `steps` uniform-random steps on task `task` of `problem`, one
/// environment in Rust (resetting when an episode ends): the baseline `python/bench_random.py`
/// compares the Gymnasium wrapper with.
#[pyfunction]
fn rust_random_steps_per_second(
    problem: &str,
    task: usize,
    steps: usize,
    seed: u64,
) -> PyResult<f64> {
    let p = load(problem)?;
    let mut env = p
        .make_env(task, EnvOptions::default())
        .map_err(value_error)?;
    let act_dim = p.spec().act_dim;
    // a fixed-seed linear congruential stream: the same cost as the Python side's draws
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    let start = std::time::Instant::now();
    env.reset(seed);
    let mut action = vec![0.0f32; act_dim];
    for i in 0..steps {
        action.iter_mut().for_each(|a| *a = uniform());
        let step = env.step(&action).map_err(value_error)?;
        if step.done() {
            env.reset(seed + i as u64);
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// The extension module.
#[pymodule]
fn _mpdt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(problem_ids, m)?)?;
    m.add_function(wrap_pyfunction!(spec, m)?)?;
    m.add_function(wrap_pyfunction!(rust_random_steps_per_second, m)?)?;
    m.add_class::<RawEnv>()?;
    m.add_class::<RawVecEnv>()?;
    Ok(())
}

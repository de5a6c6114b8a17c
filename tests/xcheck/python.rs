//! The Python side of the cross-check: a virtual environment the harness makes itself, and
//! jobs handed to `mujoco_side.py` (MuJoCo), `metaworld_side.py` (Meta-World) and
//! `torch_dt.py` (PyTorch) as JSON files.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;

/// This folder: the scripts and the pinned requirements.
fn here() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/xcheck")
}

/// Where the harness keeps its state: the venv and the report (`target/xcheck/`).
pub fn cache_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("CARGO_TARGET_TMPDIR is target/tmp")
        .join("xcheck")
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("xcheck: cannot run {what} ({e}); it needs python3 with venv"));
    assert!(
        out.status.success(),
        "xcheck: {what} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The venv's interpreter, creating the venv and installing `requirements.txt` on first use.
/// A venv whose `.installed` stamp matches the requirements is reused.
pub fn python() -> &'static Path {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(|| {
        let venv = cache_dir().join("venv");
        let python = venv.join("bin/python");
        let requirements = here().join("requirements.txt");
        let wanted = std::fs::read_to_string(&requirements).expect("requirements.txt");
        let stamp = venv.join(".installed");
        if std::fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) {
            return python;
        }
        run(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
        );
        run(
            Command::new(&python)
                .args(["-m", "pip", "install", "--quiet", "-r"])
                .arg(&requirements),
            "pip install -r tests/xcheck/requirements.txt (needs network access to PyPI)",
        );
        std::fs::write(&stamp, wanted).expect("write the venv stamp");
        python
    })
}

/// Runs one `mujoco_side.py` job and returns its answer.
pub fn job(name: &str, job: &Value) -> Value {
    script_job("mujoco_side.py", name, job)
}

/// Runs one `metaworld_side.py` job (Meta-World's envs and scripted policies) and returns its
/// answer.
pub fn metaworld_job(name: &str, job: &Value) -> Value {
    script_job("metaworld_side.py", name, job)
}

/// Runs one `torch_dt.py` job (the DT parity check) and returns its answer.
pub fn torch_job(name: &str, job: &Value) -> Value {
    script_job("torch_dt.py", name, job)
}

/// Writes `job` to `target/xcheck/jobs/{name}.json`, runs `script JOB OUT` in the venv and
/// parses the JSON it wrote to `OUT`.
fn script_job(script: &str, name: &str, job: &Value) -> Value {
    let dir = cache_dir().join("jobs");
    std::fs::create_dir_all(&dir).expect("create target/xcheck/jobs");
    let (input, output) = (
        dir.join(format!("{name}.json")),
        dir.join(format!("{name}.out.json")),
    );
    std::fs::write(&input, job.to_string()).expect("write the job file");
    run(
        // MuJoCo writes its warning log (MUJOCO_LOG.TXT) to the working directory.
        Command::new(python())
            .current_dir(&dir)
            .arg(here().join(script))
            .arg(&input)
            .arg(&output),
        &format!("{script} job '{name}'"),
    );
    let text = std::fs::read_to_string(&output).expect("read the job's answer");
    serde_json::from_str(&text).expect("the job's answer is JSON")
}

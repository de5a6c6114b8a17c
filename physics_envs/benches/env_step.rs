//! `cargo bench -p physics_envs`: env steps per second under uniform random actions for every
//! problem, one thread and a 2-thread VecEnv, one JSON line per result (the same
//! loops as `mpdt bench env`). Set `MPDT_BENCH_STEPS` to change the steps timed (default 100 000).

use physics_envs::{PROBLEM_IDS, bench, problem};

fn main() {
    let steps = std::env::var("MPDT_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    for id in PROBLEM_IDS {
        let p = problem(id).unwrap_or_else(|e| panic!("{id}: {e}"));
        for threads in [1, 2] {
            let measured = bench::run(p.as_ref(), steps, threads, None, None, 0)
                .unwrap_or_else(|e| panic!("{id}: {e}"));
            println!(
                "{}",
                serde_json::to_string(&measured).expect("a record serialises")
            );
        }
    }
}

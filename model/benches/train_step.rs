//! `cargo bench -p model`: the `torch_dt_bench.py` configurations, one JSON line per result.
//! Set `MPDT_BENCH_THREADS` to choose the pool size (default: all cores); both precisions run,
//! each on the kernel it resolves to on this CPU.

fn main() {
    let threads = std::env::var("MPDT_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    for r in model::bench_suite(threads, &[model::Precision::F32, model::Precision::Bf16]) {
        println!(
            "{}",
            serde_json::to_string(&r).expect("serialisable record")
        );
    }
}

//! `cargo bench -p model`: the `torch_dt_bench.py` configurations, one JSON line per result.
//! Set `MPDT_BENCH_THREADS` to choose the pool size (default: all cores).

fn main() {
    let threads = std::env::var("MPDT_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    for r in model::bench_suite(threads) {
        println!(
            "{}",
            serde_json::to_string(&r).expect("serialisable record")
        );
    }
}

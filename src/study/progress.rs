//! Progress bars on a terminal, nothing otherwise (the callers print summary lines).

use data_gen::SacProgress;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// A bar of `len` units labelled `what`; hidden when stderr is not a terminal.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} (eta {eta})",
        )
        .expect("valid progress template"),
    );
    bar.set_prefix(what.to_string());
    bar
}

/// A SAC generation's two bars, tasks above environment steps, drawn together; hidden when
/// stderr is not a terminal.
pub fn sac_bars() -> SacProgress {
    let multi = MultiProgress::new();
    SacProgress {
        tasks: multi.add(bar(0, "tasks")),
        steps: multi.add(bar(0, "env steps (all tasks)")),
    }
}

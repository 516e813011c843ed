//! What the benchmarks share.

/// The 1-minute load average against the cores: timings on a busy machine run slower.
pub fn load() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .map_or_else(
            || format!("{cores} cores"),
            |l| format!("load average {l} on {cores} cores"),
        )
}

//! The subcommands: each a module with its clap `Args` and a `run`.

pub mod actor;
pub mod bench;
pub mod bridge;
pub mod config;
pub mod demo;
pub mod experiment;
pub mod graph;
pub mod launch;
pub mod log_info;
pub mod monitor;
pub mod record;
pub mod replay;
pub mod ros1;
pub mod router;
pub mod sim;
pub mod train_contingency;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};

/// A flag raised by the first SIGINT or SIGTERM; a second one ends the process.
pub fn stop_on_signals() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(signal, 1, stop.clone())
            .and_then(|_| signal_hook::flag::register(signal, stop.clone()))
            .context("installing the signal handler")?;
    }
    Ok(stop)
}

/// A duration option given in seconds: finite and not negative.
pub fn seconds(option: &str, secs: f64) -> anyhow::Result<Duration> {
    if !(secs.is_finite() && secs >= 0.0) {
        bail!("{option} must be a non-negative number of seconds, not {secs}");
    }
    Ok(Duration::from_secs_f64(secs.min(1e9)))
}

/// When a `--duration SECS` option ends the run (`None`: when stopped).
pub fn deadline(duration: Option<f64>) -> anyhow::Result<Option<Instant>> {
    duration
        .map(|secs| Ok(Instant::now() + seconds("--duration", secs)?))
        .transpose()
}

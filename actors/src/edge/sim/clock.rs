//! How the simulator's time relates to the wall clock. This is a clock source: the only
//! place the simulator reads the wall clock.

use std::time::{Duration, Instant};

/// The simulator's clock modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockMode {
    /// Sim time runs `speed` times as fast as the wall clock (1.0: real time).
    Scaled { speed: f64 },
    /// Publish tick t, then wait for the command answering tick t (at most `timeout`),
    /// so a closed loop is reproducible and runs as fast as the CPU allows.
    LockStep { timeout: Duration },
}

impl ClockMode {
    /// Real time.
    pub const REAL_TIME: Self = Self::Scaled { speed: 1.0 };
}

/// Sleeps until sim time `t` is due on the wall clock (scaled modes); does nothing in
/// lock-step.
#[derive(Debug)]
pub struct Pacer {
    mode: ClockMode,
    start: Option<Instant>,
}

impl Pacer {
    pub fn new(mode: ClockMode) -> Self {
        Self { mode, start: None }
    }

    /// Waits until sim time `t` seconds (from the run's start) is due.
    pub fn wait_until(&mut self, t: f64) {
        let ClockMode::Scaled { speed } = self.mode else {
            return;
        };
        let start = *self.start.get_or_insert_with(Instant::now);
        let Ok(offset) = Duration::try_from_secs_f64(t / speed) else {
            return;
        };
        if let Some(due) = start.checked_add(offset) {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }
}

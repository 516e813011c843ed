//! Arrivals over the last seconds: a channel's message rate and bandwidth as the monitor
//! sees them.

use std::collections::VecDeque;
use std::time::Duration;

/// The shortest time a rate is taken over, so that the first arrival after the monitor
/// starts does not read as thousands per second.
const MIN_SPAN: Duration = Duration::from_millis(250);

/// Messages and bytes per second.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rates {
    pub messages: f64,
    pub bytes: f64,
}

/// The arrivals (time, bytes) of the last `span`, times since the monitor started.
#[derive(Debug, Clone)]
pub struct Window {
    span: Duration,
    arrivals: VecDeque<(Duration, usize)>,
}

impl Window {
    pub fn new(span: Duration) -> Self {
        Self {
            span: span.max(MIN_SPAN),
            arrivals: VecDeque::new(),
        }
    }

    /// One arrival of `bytes` at `at` (and those older than the window forgotten).
    pub fn push(&mut self, at: Duration, bytes: usize) {
        self.arrivals.push_back((at, bytes));
        self.expire(at);
    }

    fn expire(&mut self, now: Duration) {
        while let Some(&(t, _)) = self.arrivals.front() {
            if now.saturating_sub(t) <= self.span {
                break;
            }
            self.arrivals.pop_front();
        }
    }

    /// The rates over the window ending at `now`: what arrived in the last `span` over `span`
    /// (over the time since the monitor started while that is shorter).
    pub fn rates(&self, now: Duration) -> Rates {
        let (mut messages, mut bytes) = (0usize, 0usize);
        for &(t, b) in self.arrivals.iter().rev() {
            if now.saturating_sub(t) > self.span {
                break;
            }
            messages += 1;
            bytes += b;
        }
        let secs = now.min(self.span).max(MIN_SPAN).as_secs_f64();
        Rates {
            messages: messages as f64 / secs,
            bytes: bytes as f64 / secs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn thirty_a_second_of_a_kilobyte_reads_as_such() {
        let mut w = Window::new(Duration::from_secs(2));
        for i in 0..300 {
            w.push(ms(i * 1000 / 30), 1000);
        }
        let r = w.rates(ms(10_000));
        assert!((r.messages - 30.0).abs() < 1.0, "{r:?}");
        assert!((r.bytes - 30_000.0).abs() < 1_000.0, "{r:?}");
    }

    #[test]
    fn silence_empties_it_and_a_young_monitor_divides_by_its_age() {
        let mut w = Window::new(Duration::from_secs(2));
        w.push(ms(400), 10);
        w.push(ms(900), 10);
        // One second after the start, two arrivals: 2/s, not 1/s.
        assert_eq!(w.rates(ms(1000)).messages, 2.0);
        assert_eq!(w.rates(ms(3000)), Rates::default());
        // The first arrival is not read over less than MIN_SPAN.
        let mut w = Window::new(Duration::from_secs(2));
        w.push(ms(1), 5);
        assert_eq!(w.rates(ms(1)).messages, 4.0);
    }
}

//! `selfother monitor --bus URL`: a live view of a running system from any machine on its bus
//! (see `crate::monitor`): each actor's heartbeat, rates and counters, every channel's rate and
//! bandwidth, the phase, p_self and the verdict, and what happened. On a terminal it redraws
//! four times a second (`q`, Esc or Ctrl-C quits); with `--headless`, or when stdout is no
//! terminal, it prints the screen as text every `--every` seconds (and once at the end), for
//! logs, scripts and tests.
//!
//! The arrival times it reads are this process's clock: the monitor is an observer, and none
//! of what it shows goes back onto the bus.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use ratatui::Terminal;

use crate::monitor::{view, Monitor, Settings};

/// How often the terminal view is redrawn.
const REDRAW: Duration = Duration::from_millis(250);

#[derive(clap::Args)]
pub struct Args {
    /// The bus to watch (`udpm://…`, `zenoh://…`, `file:///LOG?mode=r`, …).
    #[arg(long, value_name = "URL")]
    bus: String,
    /// Watch only channels matching this regular expression (whole name).
    #[arg(long, value_name = "REGEX", default_value = ".*")]
    channel: String,
    /// An actor whose heartbeat is later than this is shown stale.
    #[arg(long, value_name = "SECS", default_value_t = 3.0)]
    stale: f64,
    /// Print the screen as text instead of drawing on the terminal.
    #[arg(long)]
    headless: bool,
    /// Headless: print the screen every this many seconds.
    #[arg(long, value_name = "SECS", default_value_t = 1.0)]
    every: f64,
    /// Headless: the screen's size, COLUMNSxROWS.
    #[arg(long, value_name = "COLSxROWS", default_value = "120x40")]
    size: String,
    /// Stop after this many seconds.
    #[arg(long, value_name = "SECS")]
    duration: Option<f64>,
}

/// `COLSxROWS`, each at least 20 columns and 10 rows.
fn screen_size(s: &str) -> anyhow::Result<(u16, u16)> {
    let parsed = s
        .split_once('x')
        .and_then(|(c, r)| Some((c.parse::<u16>().ok()?, r.parse::<u16>().ok()?)));
    match parsed {
        Some((c, r)) if c >= 20 && r >= 10 => Ok((c, r)),
        _ => bail!("--size must be COLUMNSxROWS, at least 20x10 (e.g. 120x40), not {s:?}"),
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let deadline = super::deadline(a.duration)?;
    let settings = Settings {
        stale_after: super::seconds("--stale", a.stale)?,
        ..Settings::default()
    };
    let every = super::seconds("--every", a.every)?.max(Duration::from_millis(50));
    let size = screen_size(&a.size)?;
    let headless = a.headless || !std::io::stdout().is_terminal();
    if headless && !a.headless {
        eprintln!("[monitor] stdout is not a terminal: printing the screen every {every:?}");
    }
    let stop = super::stop_on_signals()?;
    let bus = bus::open(&a.bus).with_context(|| format!("opening bus {}", a.bus))?;
    let start = Instant::now();
    let monitor = Arc::new(Mutex::new(Monitor::new(settings)));
    let _subscription = {
        let monitor = Arc::clone(&monitor);
        bus.subscribe_bytes(
            &a.channel,
            Box::new(move |channel, data| {
                let at = start.elapsed();
                lock(&monitor).ingest(at, channel, data);
            }),
        )
        .with_context(|| format!("subscribing to {:?} on {}", a.channel, a.bus))?
    };
    let watch = Watch {
        monitor: &monitor,
        start,
        deadline,
        stop: &stop,
        source: bus.url(),
    };
    if headless {
        watch.headless(size, every)
    } else {
        watch.interactive()
    }
}

fn lock(m: &Mutex<Monitor>) -> std::sync::MutexGuard<'_, Monitor> {
    // A panic elsewhere while holding it leaves a picture that is still worth drawing.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// What the drawing loops share.
struct Watch<'a> {
    monitor: &'a Mutex<Monitor>,
    start: Instant,
    deadline: Option<Instant>,
    stop: &'a AtomicBool,
    source: &'a str,
}

impl Watch<'_> {
    fn over(&self) -> bool {
        self.stop.load(Ordering::Relaxed) || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Draws `m` (brought up to now) into `terminal`.
    fn draw<B: ratatui::backend::Backend>(&self, terminal: &mut Terminal<B>) -> anyhow::Result<()>
    where
        B::Error: Send + Sync + 'static,
    {
        let mut m = lock(self.monitor);
        m.tick(self.start.elapsed());
        terminal
            .draw(|frame| view::draw(frame, &m, self.source))
            .context("drawing the monitor")?;
        Ok(())
    }

    fn headless(&self, (cols, rows): (u16, u16), every: Duration) -> anyhow::Result<()> {
        let mut terminal = Terminal::new(TestBackend::new(cols, rows))?;
        let mut next = Instant::now() + every;
        loop {
            let over = self.over();
            if over || Instant::now() >= next {
                self.draw(&mut terminal)?;
                let screen = view::text(terminal.backend().buffer());
                println!("{}\n", screen.trim_end());
                next += every;
            }
            if over {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn interactive(&self) -> anyhow::Result<()> {
        let mut terminal = ratatui::try_init().context("opening the terminal")?;
        let result = self.interact(&mut terminal);
        ratatui::try_restore().context("restoring the terminal")?;
        result
    }

    fn interact(&self, terminal: &mut ratatui::DefaultTerminal) -> anyhow::Result<()> {
        while !self.over() {
            self.draw(terminal)?;
            if event::poll(REDRAW)? {
                if let Event::Key(k) = event::read()? {
                    let ctrl_c =
                        k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
                    let quit = matches!(k.code, KeyCode::Char('q') | KeyCode::Esc) || ctrl_c;
                    if k.kind == KeyEventKind::Press && quit {
                        return Ok(());
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screen_sizes() {
        assert_eq!(screen_size("120x40").unwrap(), (120, 40));
        for bad in ["120", "x40", "10x40", "120x5", "120x40x2", "-1x40"] {
            let e = screen_size(bad).unwrap_err().to_string();
            assert!(e.contains("COLUMNSxROWS"), "{bad}: {e}");
        }
    }
}

//! The monitor's screen: a title line, the evidence (phase, p_self as a gauge and its recent
//! course, the verdict and why), the actors' heartbeats, the channels' rates, and the events.
//! Drawn into any ratatui buffer: the terminal's, or a headless one printed as text.

use std::time::Duration;

use actors::evidence::{Phase, Verdict};
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Cell, Gauge, Paragraph, Row, Sparkline, Table};
use ratatui::Frame;

use super::actors::Health;
use super::model::Monitor;

/// Draws `m` over the whole frame; `source` names what is watched (the bus URL).
pub fn draw(frame: &mut Frame, m: &Monitor, source: &str) {
    let rows = |n: usize| Constraint::Length(n as u16 + 3);
    let [title, evidence, actors, channels, events] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Length(5),
        rows(m.actors.len().max(1)),
        rows(m.channels.len().max(1)),
        Constraint::Min(3),
    ])
    .areas(frame.area());
    frame.render_widget(title_line(m, source), title);
    draw_evidence(frame, m, evidence);
    frame.render_widget(actor_table(m), actors);
    frame.render_widget(channel_table(m), channels);
    frame.render_widget(event_list(m, events.height.saturating_sub(2)), events);
}

/// A buffer's text, one line per row, trailing blanks trimmed.
pub fn text(buffer: &Buffer) -> String {
    let area = buffer.area;
    let mut out = String::new();
    for y in area.top()..area.bottom() {
        let mut line = String::new();
        for x in area.left()..area.right() {
            line.push_str(buffer[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn title_line(m: &Monitor, source: &str) -> Paragraph<'static> {
    Paragraph::new(format!(
        "selfother monitor  {:.1} s  {} messages, {}, {} undecodable  {source}",
        m.now.as_secs_f64(),
        m.messages,
        bytes(m.bytes as f64),
        m.undecodable
    ))
    .style(Style::new().add_modifier(Modifier::BOLD))
}

fn boxed(title: &str) -> Block<'_> {
    Block::new().borders(Borders::ALL).title(title)
}

fn draw_evidence(frame: &mut Frame, m: &Monitor, area: Rect) {
    let block = boxed(" evidence (SELF_EVIDENCE) ");
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let Some((source, row)) = m.latest_evidence() else {
        frame.render_widget(Paragraph::new("no SELF_EVIDENCE heard yet"), inner);
        return;
    };
    let [line, gauge, spark] = Layout::vertical([Constraint::Length(1); 3]).areas(inner);
    let e = &row.last;
    let verdict = row.verdict();
    let decided = match e.time_to_decision_s {
        t if t >= 0.0 && verdict.is_some() => format!(" after {t:.1} s"),
        _ => String::new(),
    };
    let others = match m.evidence.len() {
        1 => String::new(),
        n => format!("  (+{} other publishers)", n - 1),
    };
    frame.render_widget(
        Paragraph::new(format!(
            "{source}: phase {}  verdict {}{decided}: {}  L {:.2}  samples {}  blobs {}  frame {}{others}",
            row.phase().map_or("unknown", Phase::name),
            Verdict::name_of(verdict),
            e.reason,
            e.log_evidence,
            e.samples_collected,
            e.num_blobs,
            e.header.seq,
        ))
        .style(Style::new().fg(verdict_color(verdict))),
        line,
    );
    let p = if e.p_self.is_finite() {
        e.p_self.clamp(0.0, 1.0)
    } else {
        0.0
    };
    frame.render_widget(
        Gauge::default()
            .ratio(p)
            .label(format!("p_self {:.3}", e.p_self))
            .gauge_style(Style::new().fg(verdict_color(verdict))),
        gauge,
    );
    // The newest values that fit, one column each, in percent.
    let width = usize::from(spark.width);
    let skip = row.p_history.len().saturating_sub(width);
    let history: Vec<u64> = row
        .p_history
        .iter()
        .skip(skip)
        .map(|p| (p * 100.0).round() as u64)
        .collect();
    frame.render_widget(Sparkline::default().data(&history).max(100), spark);
}

fn verdict_color(v: Option<Verdict>) -> Color {
    match v {
        Some(Verdict::SelfAgent) => Color::Green,
        Some(Verdict::Other) => Color::Magenta,
        None => Color::Reset,
    }
}

fn health_color(h: Health) -> Color {
    match h {
        Health::Running => Color::Green,
        Health::Starting => Color::Cyan,
        Health::Degraded => Color::Yellow,
        Health::Stale | Health::Unknown(_) => Color::Red,
        Health::Stopped => Color::DarkGray,
    }
}

fn header(names: &[&'static str]) -> Row<'static> {
    Row::new(names.to_vec()).style(Style::new().add_modifier(Modifier::BOLD))
}

fn actor_table(m: &Monitor) -> Table<'_> {
    let now = m.now;
    let rows = m.actors.iter().map(|(key, a)| {
        let health = a.health(now, m.settings.stale_after);
        let s = &a.status;
        // A counter, and its rate while the actor is heard.
        let counter = |total: i64, rate: Option<f64>| match rate {
            Some(r) if health != Health::Stale => format!("{total} {}/s", per_second(r)),
            _ => total.to_string(),
        };
        Row::new(vec![
            Cell::from(key.actor.clone()),
            Cell::from(key.host.clone()),
            Cell::from(s.pid.to_string()),
            Cell::from(health.name()).style(Style::new().fg(health_color(health))),
            Cell::from(age(now, a.seen)),
            Cell::from(counter(s.messages_in, a.rates.map(|r| r.0))),
            Cell::from(counter(s.messages_out, a.rates.map(|r| r.1))),
            Cell::from(s.decode_errors.to_string()),
            Cell::from(a.dropped().to_string()),
            Cell::from(a.restarts.to_string()),
            Cell::from(s.detail.clone()),
        ])
    });
    Table::new(
        rows,
        [
            Constraint::Length(14),
            Constraint::Length(10),
            Constraint::Length(7),
            Constraint::Length(8),
            Constraint::Length(5),
            Constraint::Length(14),
            Constraint::Length(14),
            Constraint::Length(5),
            Constraint::Length(5),
            Constraint::Length(3),
            Constraint::Fill(1),
        ],
    )
    .header(header(&[
        "actor", "host", "pid", "state", "beat", "in", "out", "undec", "drop", "rst", "detail",
    ]))
    .block(boxed(" actors (ACTOR_STATUS) "))
}

fn channel_table(m: &Monitor) -> Table<'_> {
    let now = m.now;
    let rows = m.channels.iter().map(|(name, c)| {
        let r = c.rates(now);
        let mut sources: Vec<&str> = c.sources.iter().map(String::as_str).collect();
        let more = (c.more_sources > 0).then(|| format!("+{}", c.more_sources));
        sources.extend(more.as_deref());
        Row::new(vec![
            Cell::from(name.clone()),
            Cell::from(c.type_name.map_or("(not ours)", short_type)),
            Cell::from(per_second(r.messages)),
            Cell::from(format!("{}/s", bytes(r.bytes))),
            Cell::from(c.messages.to_string()),
            Cell::from(bytes(c.bytes as f64)),
            Cell::from(age(now, c.seen)),
            Cell::from(sources.join(",")),
        ])
    });
    Table::new(
        rows,
        [
            Constraint::Length(18),
            Constraint::Length(16),
            Constraint::Length(8),
            Constraint::Length(11),
            Constraint::Length(9),
            Constraint::Length(10),
            Constraint::Length(6),
            Constraint::Fill(1),
        ],
    )
    .header(header(&[
        "channel",
        "type",
        "msg/s",
        "bandwidth",
        "messages",
        "total",
        "last",
        "publishers",
    ]))
    .block(boxed(" channels "))
}

fn event_list(m: &Monitor, fit: u16) -> Paragraph<'_> {
    let skip = m.events.len().saturating_sub(usize::from(fit));
    let lines: Vec<Line> = m
        .events
        .iter()
        .skip(skip)
        .map(|e| Line::from(format!("{:>8.1} s  {}", e.at.as_secs_f64(), e.what)))
        .collect();
    Paragraph::new(lines).block(boxed(" events "))
}

/// `selfother.image_t` -> `image`.
fn short_type(name: &'static str) -> &'static str {
    let name = name.strip_prefix("selfother.").unwrap_or(name);
    name.strip_suffix("_t").unwrap_or(name)
}

fn per_second(x: f64) -> String {
    format!("{x:.1}")
}

/// Seconds since `then`, as a short column.
fn age(now: Duration, then: Duration) -> String {
    format!("{:.1}", now.saturating_sub(then).as_secs_f64())
}

/// A byte count with a binary unit.
fn bytes(n: f64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut v = n;
    let mut unit = 0;
    while v >= 1024.0 && unit < UNITS.len() - 1 {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{v:.0} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::super::model::Settings;
    use super::*;
    use lcmtypes::selfother::{ActorStatus, Image, SelfEvidence};
    use lcmtypes::Message;
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    fn screen(m: &Monitor) -> String {
        let mut t = Terminal::new(TestBackend::new(120, 40)).unwrap();
        t.draw(|f| draw(f, m, "udpm://239.255.76.67:7667")).unwrap();
        text(t.backend().buffer())
    }

    fn line<'a>(screen: &'a str, word: &str) -> &'a str {
        screen
            .lines()
            .find(|l| l.contains(word))
            .unwrap_or_else(|| panic!("no line with {word:?} in\n{screen}"))
    }

    #[test]
    fn a_running_system_on_one_screen() {
        let mut m = Monitor::new(Settings::default());
        let t = Duration::from_secs_f64;
        for (i, at) in [0.5, 1.5].into_iter().enumerate() {
            let status = |actor: &str, pid: i32| {
                ActorStatus {
                    actor: actor.into(),
                    host: "robot".into(),
                    pid,
                    state: ActorStatus::STATE_RUNNING,
                    messages_in: 30 * i as i64,
                    detail: format!("{actor}: ok"),
                    ..Default::default()
                }
                .encode()
                .unwrap()
            };
            m.ingest(t(at), "ACTOR_STATUS", &status("perception", 41));
            m.ingest(t(at), "ACTOR_STATUS", &status("evidence", 42));
        }
        let frame = Image {
            width: 640,
            height: 480,
            row_stride: 640 * 3,
            size: 640 * 480 * 3,
            data: vec![0; 640 * 480 * 3],
            ..Default::default()
        }
        .encode()
        .unwrap();
        for k in 0..60 {
            m.ingest(t(1.0 + k as f64 / 30.0), "CAMERA_RGB", &frame);
        }
        let mut e = SelfEvidence {
            phase: SelfEvidence::PHASE_DECIDED,
            p_self: 0.96,
            verdict: SelfEvidence::VERDICT_SELF,
            reason: "p_self held high".into(),
            time_to_decision_s: 26.0,
            ..Default::default()
        };
        e.header.source = "evidence".into();
        m.ingest(t(2.9), "SELF_EVIDENCE", &e.encode().unwrap());
        m.tick(t(3.0));
        let s = screen(&m);

        let title = "selfother monitor  3.0 s  65 messages, 52.7 MiB, 0 undecodable  udpm://";
        assert!(s.starts_with(title), "{s}");
        let v = line(&s, "verdict");
        assert!(
            v.contains("phase decided  verdict self after 26.0 s: p_self held high"),
            "{s}"
        );
        assert!(line(&s, "p_self 0.960").contains('█'), "{s}");
        // 30 messages in the second between the two heartbeats.
        let p = line(&s, "perception");
        for word in ["robot", "41", "running", "30 30.0/s", "perception: ok"] {
            assert!(p.contains(word), "{word:?} not in {p:?}\n{s}");
        }
        // 60 frames in the last two seconds: 30/s, 27 MiB/s.
        let c = line(&s, "CAMERA_RGB");
        assert!(
            c.contains("image") && c.contains("30.0") && c.contains("26.4 MiB/s"),
            "{s}"
        );
        assert!(line(&s, "evidence: verdict self").contains("2.9 s"), "{s}");

        // Silence: both actors stale after 3 s, their rates no longer shown.
        m.tick(t(10.0));
        let s = screen(&m);
        let p = line(&s, "perception@robot went silent");
        assert!(p.contains("10.0 s"), "{s}");
        let p = line(&s, "perception: ok");
        assert!(p.contains("STALE") && !p.contains("/s"), "{s}");
    }

    #[test]
    fn nothing_heard_yet_and_a_small_terminal_do_not_break_it() {
        let m = Monitor::new(Settings::default());
        let s = screen(&m);
        assert!(s.contains("no SELF_EVIDENCE heard yet"), "{s}");
        let mut t = Terminal::new(TestBackend::new(20, 5)).unwrap();
        t.draw(|f| draw(f, &m, "zenoh")).unwrap();
    }

    #[test]
    fn units() {
        assert_eq!(bytes(512.0), "512 B");
        assert_eq!(bytes(921_600.0 * 30.0), "26.4 MiB");
        assert_eq!(short_type("selfother.joint_state_t"), "joint_state");
    }
}

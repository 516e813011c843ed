//! Time series over a trial: the time axis, runs of finite values, and the time-series panel
//! with the learning phases shaded and the verdict marked.

use super::canvas::{Area, Chart};
use super::draw::{panel, Axes, Mark};
use super::style::{blend, verdict_colour, C_COLLECT, C_TRAIN};
use super::PlotError;
use crate::report::trace::{FrameRow, TracePhase, TrialTrace};
use plotters::prelude::*;

/// A stretch of consecutive frames in one learning phase: [start, end) in sim seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    start: f64,
    end: f64,
    phase: TracePhase,
}

/// The stretches of frames whose phase is a learning one; each ends at the next frame's time
/// (or at its own last frame).
fn learning_spans(frames: &[FrameRow]) -> Vec<Span> {
    let mut spans: Vec<Span> = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        if !f.phase.is_learning() || !f.t.is_finite() {
            continue;
        }
        let end = frames
            .get(i + 1)
            .map(|n| n.t)
            .filter(|t| t.is_finite())
            .unwrap_or(f.t);
        match spans.last_mut() {
            Some(s) if s.phase == f.phase && i > 0 && frames[i - 1].phase == f.phase => s.end = end,
            _ => spans.push(Span {
                start: f.t,
                end,
                phase: f.phase,
            }),
        }
    }
    spans
}

/// Sim time of the verdict: the first `decided` frame, else the first visual input plus
/// the time to decision.
fn verdict_time(trace: &TrialTrace) -> Option<f64> {
    if let Some(f) = trace.frames.iter().find(|f| f.phase == TracePhase::Decided) {
        return Some(f.t).filter(|t| t.is_finite());
    }
    let ttd = trace.time_to_decision_s.filter(|t| t.is_finite())?;
    let first = trace.frames.iter().find(|f| f.s_v.is_some())?.t;
    Some(first + ttd).filter(|t| t.is_finite())
}

/// Splits (t, value) into runs of finite points, breaking where the value is missing.
pub(crate) fn runs(points: impl Iterator<Item = (f64, Option<f64>)>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (t, v) in points {
        match v {
            Some(v) if v.is_finite() && t.is_finite() => {
                if let Some(last) = out.last_mut() {
                    last.push((t, v));
                }
            }
            _ => {
                if out.last().is_some_and(|r| !r.is_empty()) {
                    out.push(Vec::new());
                }
            }
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// The time axis: the frames' first to last time (0..1 s without frames).
pub(crate) fn time_range(frames: &[FrameRow]) -> (f64, f64) {
    let ts = frames.iter().map(|f| f.t).filter(|t| t.is_finite());
    let (lo, hi) = ts.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
        (a.min(t), b.max(t))
    });
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo, lo + 1.0)
    } else {
        (0.0, 1.0)
    }
}

/// A time-series panel: axes, grid, the learning phases shaded, the verdict marked.
pub(crate) fn time_chart<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
    y_desc: &str,
    ctx: &TimeContext,
) -> Result<Chart<'a, 'b>, PlotError> {
    let axes = Axes {
        x,
        y,
        x_desc: "sim time t (s)",
        y_desc,
        labels: (14, 6),
        x_fmt: &|v| format!("{v:.0}"),
        y_fmt: &|v| format!("{v:.2}"),
        y_label_width: 78,
    };
    let mut chart = panel(area, caption, &axes)?;
    chart.draw_series(ctx.spans.iter().map(|s| {
        let c = if s.phase == TracePhase::Training {
            C_TRAIN
        } else {
            C_COLLECT
        };
        Rectangle::new([(s.start, y.0), (s.end, y.1)], c.mix(0.45).filled())
    }))?;
    if let Some(tv) = ctx.verdict_t {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(tv, y.0), (tv, y.1)],
            ctx.verdict_colour.stroke_width(2),
        )))?;
    }
    Ok(chart)
}

/// What every time-series panel shares.
pub(crate) struct TimeContext {
    spans: Vec<Span>,
    verdict_t: Option<f64>,
    verdict_colour: RGBColor,
    verdict_label: String,
}

impl TimeContext {
    pub(crate) fn new(trace: &TrialTrace) -> Self {
        let verdict_t = verdict_time(trace);
        let verdict_label = match verdict_t {
            Some(t) => format!("verdict “{}” at t = {t:.1} s", trace.verdict),
            None => format!("verdict: {}", trace.verdict),
        };
        Self {
            spans: learning_spans(&trace.frames),
            verdict_t,
            verdict_colour: verdict_colour(&trace.verdict),
            verdict_label,
        }
    }

    /// Legend entries for the shading and the verdict line.
    pub(crate) fn entries(&self) -> Vec<(Mark, String)> {
        let mut e = Vec::new();
        if self.spans.iter().any(|s| s.phase == TracePhase::Collecting) {
            e.push((
                Mark::Fill(blend(C_COLLECT, 0.45)),
                "learning: collecting".to_string(),
            ));
        }
        if self.spans.iter().any(|s| s.phase == TracePhase::Training) {
            e.push((
                Mark::Fill(blend(C_TRAIN, 0.45)),
                "learning: training".to_string(),
            ));
        }
        if self.verdict_t.is_some() {
            e.push((
                Mark::Line(self.verdict_colour, 2),
                self.verdict_label.clone(),
            ));
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::synthetic;
    use super::*;

    #[test]
    fn learning_spans_follow_the_phases() {
        let t = synthetic(false);
        let spans = learning_spans(&t.frames);
        assert_eq!(spans.len(), 2);
        assert_eq!(spans[0].phase, TracePhase::Collecting);
        assert!((spans[0].start - 2.0).abs() < 1e-9 && (spans[0].end - 12.0).abs() < 1e-9);
        assert_eq!(spans[1].phase, TracePhase::Training);
        assert!((spans[1].start - 12.0).abs() < 1e-9 && (spans[1].end - 13.0).abs() < 1e-9);
    }

    #[test]
    fn the_verdict_time_is_the_first_decided_frame_or_the_time_to_decision() {
        let mut t = synthetic(false);
        assert!((verdict_time(&t).unwrap() - 25.0).abs() < 1e-9);
        for f in &mut t.frames {
            if f.phase == TracePhase::Decided {
                f.phase = TracePhase::Accumulating;
            }
        }
        // First visual input at 1.0 s, decided 24 s later.
        assert!((verdict_time(&t).unwrap() - 25.0).abs() < 1e-9);
        t.time_to_decision_s = None;
        assert_eq!(verdict_time(&t), None);
    }

    #[test]
    fn runs_break_at_missing_and_non_finite_values() {
        let pts = [
            (0.0, Some(1.0)),
            (1.0, Some(2.0)),
            (2.0, None),
            (3.0, Some(f64::NAN)),
            (4.0, Some(3.0)),
        ];
        assert_eq!(
            runs(pts.into_iter()),
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(4.0, 3.0)]]
        );
    }
}

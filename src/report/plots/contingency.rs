//! `fig5_contingency.png`: p(contingent), the classifier's p and the timing cue's over the
//! trial, with the threshold δ.

use super::canvas::Area;
use super::draw::{dashed_h, legend, note, title, trial_line, with_legend, Mark, TITLE_BAND};
use super::style::{C_PCLASS, C_PCONT, C_PTIMING};
use super::time::{runs, time_chart, time_range, TimeContext};
use super::{PlotError, Thresholds};
use crate::report::trace::{FrameRow, TracePhase, TrialTrace};
use plotters::prelude::*;

/// Size of `fig5_contingency.png`, pixels.
pub const CONTINGENCY_SIZE: (u32, u32) = (1400, 520);

/// p(contingent) over sim time with the threshold delta.
pub(super) fn figure(
    root: &Area<'_>,
    trace: &TrialTrace,
    th: &Thresholds,
) -> Result<(), PlotError> {
    title(
        root,
        "Contingency: is the visual motion caused by my own action?",
        &trial_line(trace),
    )?;
    let (_, body) = root.split_vertically(TITLE_BAND);
    let ctx = TimeContext::new(trace);
    let x = time_range(&trace.frames);
    let fr = &trace.frames;
    let (plot, side) = with_legend(&body);
    let mut chart = time_chart(
        &plot,
        "the classifier's p, the timing cue's p and their product, one value per camera frame",
        x,
        (0.0, 1.02),
        "p(contingent)",
        &ctx,
    )?;
    for run in runs(fr.iter().map(|f| (f.t, Some(f.p_classifier)))) {
        chart.draw_series(LineSeries::new(run, C_PCLASS.mix(0.6).stroke_width(1)))?;
    }
    for run in runs(fr.iter().map(|f| (f.t, f.p_timing))) {
        chart.draw_series(LineSeries::new(run, C_PTIMING.stroke_width(2)))?;
    }
    for run in runs(fr.iter().map(|f| (f.t, Some(f.p_cont)))) {
        chart.draw_series(LineSeries::new(run, C_PCONT.mix(0.7).stroke_width(1)))?;
    }
    chart.draw_series(
        fr.iter()
            .filter(|f| f.t.is_finite() && f.p_cont.is_finite())
            .map(|f| {
                let style = if f.p_cont > th.delta {
                    C_PCONT.filled()
                } else {
                    C_PCONT.stroke_width(1)
                };
                Circle::new((f.t, f.p_cont), 3, style)
            }),
    )?;
    dashed_h(&mut chart, x, th.delta, BLACK)?;
    let share = |rows: &mut dyn Iterator<Item = &FrameRow>| {
        let (n, k) = rows.fold((0usize, 0usize), |(n, k), f| {
            (n + 1, k + usize::from(f.p_cont > th.delta))
        });
        (n > 0).then(|| 100.0 * k as f64 / n as f64)
    };
    let mut e = vec![
        (Mark::Line(C_PCLASS, 1), "the classifier's p".to_string()),
        (
            Mark::Line(C_PTIMING, 2),
            "p_timing: moves with me, within a frame".to_string(),
        ),
        (
            Mark::Dot(C_PCONT),
            "p(contingent), their product (filled: > δ)".to_string(),
        ),
        (
            Mark::Dashed(BLACK),
            format!("δ = {} (sample kept)", th.delta),
        ),
    ];
    if let Some(p) = share(&mut fr.iter()) {
        e.push((Mark::Fill(WHITE), format!("> δ on {p:.0} % of frames")));
    }
    if let Some(p) = share(&mut fr.iter().filter(|f| f.phase == TracePhase::Collecting)) {
        e.push((
            Mark::Fill(WHITE),
            format!("> δ on {p:.0} % while collecting"),
        ));
    }
    e.extend(ctx.entries());
    legend(&side, &e)?;
    if fr.is_empty() {
        note(&plot, "no frames in this trial")?;
    }
    Ok(())
}

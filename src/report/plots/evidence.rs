//! `fig6_evidence.png`: |e_p|, |e_v| and p_self (with p_norm) over the trial (the paper's
//! Fig. 8a).

use super::canvas::Area;
use super::draw::{
    dashed_h, legend, note, title, trial_line, upper, with_legend, Mark, TITLE_BAND,
};
use super::style::{C_EP, C_EV, C_OTHER, C_PNORM, C_PSELF, C_SELF, C_TEXT_SOFT};
use super::time::{runs, time_chart, time_range, TimeContext};
use super::{PlotError, Thresholds};
use crate::report::trace::TrialTrace;
use plotters::prelude::*;

/// Size of `fig6_evidence.png`, pixels.
pub const EVIDENCE_SIZE: (u32, u32) = (1400, 1050);

/// |e_p|, |e_v| and p_self (with p_norm) over sim time.
pub(super) fn figure(
    root: &Area<'_>,
    trace: &TrialTrace,
    th: &Thresholds,
) -> Result<(), PlotError> {
    title(
        root,
        "Prediction errors and the probability of being self",
        &trial_line(trace),
    )?;
    let (_, body) = root.split_vertically(TITLE_BAND);
    let panels = body.split_evenly((3, 1));
    let ctx = TimeContext::new(trace);
    let x = time_range(&trace.frames);
    let fr = &trace.frames;

    // (a) proprioceptive error.
    let (plot, side) = with_legend(&panels[0]);
    let y1 = upper(fr.iter().map(|f| f.e_p), 1e-3);
    let mut chart = time_chart(
        &plot,
        "(a) proprioceptive error",
        x,
        (0.0, y1),
        "|eₚ| (rad)",
        &ctx,
    )?;
    for run in runs(fr.iter().map(|f| (f.t, Some(f.e_p)))) {
        chart.draw_series(LineSeries::new(run, C_EP.stroke_width(2)))?;
    }
    let mut e = vec![(Mark::Line(C_EP, 2), "|eₚ| = |sₚ − μ|".to_string())];
    e.extend(ctx.entries());
    legend(&side, &e)?;
    if fr.is_empty() {
        note(&plot, "no frames in this trial")?;
    }

    // (b) visual error.
    let (plot, side) = with_legend(&panels[1]);
    let y1 = upper(fr.iter().filter_map(|f| f.e_v), th.outlier_bound.max(1e-3));
    let mut chart = time_chart(
        &plot,
        "(b) visual error",
        x,
        (0.0, y1),
        "|eᵥ| (x/640, y/480)",
        &ctx,
    )?;
    for run in runs(fr.iter().map(|f| (f.t, f.e_v))) {
        chart.draw_series(LineSeries::new(run, C_EV.stroke_width(2)))?;
    }
    dashed_h(&mut chart, x, th.outlier_bound, C_TEXT_SOFT)?;
    dashed_h(&mut chart, x, th.error_bound, C_OTHER)?;
    let e = vec![
        (Mark::Line(C_EV, 2), "|eᵥ| = |sᵥ − g(μ)|".to_string()),
        (
            Mark::Dashed(C_TEXT_SOFT),
            format!("outlier bound {} (learn)", th.outlier_bound),
        ),
        (
            Mark::Dashed(C_OTHER),
            format!("error bound {} (evaluation)", th.error_bound),
        ),
    ];
    legend(&side, &e)?;
    if !fr.iter().any(|f| f.e_v.is_some_and(f64::is_finite)) {
        note(
            &plot,
            "no visual error: no forward model or no visual input",
        )?;
    }

    // (c) evidence.
    let (plot, side) = with_legend(&panels[2]);
    let mut chart = time_chart(&plot, "(c) evidence", x, (0.0, 1.02), "probability", &ctx)?;
    for run in runs(fr.iter().map(|f| (f.t, Some(f.p_norm)))) {
        chart.draw_series(LineSeries::new(run, C_PNORM.mix(0.6).stroke_width(1)))?;
    }
    for run in runs(fr.iter().map(|f| (f.t, Some(f.p_self)))) {
        chart.draw_series(LineSeries::new(run, C_PSELF.stroke_width(3)))?;
    }
    dashed_h(&mut chart, x, th.self_threshold, C_SELF)?;
    dashed_h(&mut chart, x, th.other_threshold, C_OTHER)?;
    let e = vec![
        (Mark::Line(C_PSELF, 3), "p_self (smoothed)".to_string()),
        (Mark::Faint(C_PNORM), "p_norm".to_string()),
        (
            Mark::Dashed(C_SELF),
            format!("self threshold {}", th.self_threshold),
        ),
        (
            Mark::Dashed(C_OTHER),
            format!("other threshold {}", th.other_threshold),
        ),
    ];
    legend(&side, &e)?;
    Ok(())
}

//! `fig4_forward_model.png`: the forward model on its training set (the paper's Fig. 5a): the
//! samples s_v against g(μ) at each sample's joints, in the image plane and per coordinate.

use super::canvas::Area;
use super::draw::{legend, note, title, trial_line, with_legend, Mark, TITLE_BAND};
use super::style::{font, C_G, C_GRID_BOLD, C_GRID_LIGHT, C_SAMPLE};
use super::{PlotError, Thresholds, IMAGE_H, IMAGE_W};
use crate::report::trace::TrialTrace;
use plotters::prelude::*;

/// Size of `fig4_forward_model.png`, pixels.
pub const FORWARD_MODEL_SIZE: (u32, u32) = (1400, 640);

/// The training samples s_v against g(μ) of the trained model at each sample's joints.
pub(super) fn figure(
    root: &Area<'_>,
    trace: &TrialTrace,
    _th: &Thresholds,
) -> Result<(), PlotError> {
    let samples = &trace.training;
    let preds: Vec<Option<[f64; 2]>> = samples
        .iter()
        .map(|s| {
            let g = trace.model.as_ref()?.g(&s.joints).0;
            g.iter().all(|v| v.is_finite()).then_some(g)
        })
        .collect();
    let errors: Vec<f64> = samples
        .iter()
        .zip(&preds)
        .filter_map(|(s, g)| {
            let g = (*g)?;
            let (dx, dy) = ((g[0] - s.s_v[0]) * IMAGE_W, (g[1] - s.s_v[1]) * IMAGE_H);
            Some(dx.hypot(dy)).filter(|e| e.is_finite())
        })
        .collect();
    let main = if samples.is_empty() {
        "Forward model g(μ): no training samples (the model never trained)".to_string()
    } else if trace.model.is_none() {
        format!(
            "Forward model: {} training samples; no trained model to compare",
            samples.len()
        )
    } else if errors.is_empty() {
        format!(
            "Forward model g(μ) on its {} training samples: no finite prediction",
            samples.len()
        )
    } else {
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let mut sorted = errors.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        format!(
            "Forward model g(μ) on its {} training samples: mean error {mean:.1} px \
             (median {median:.1} px)",
            samples.len()
        )
    };
    title(root, &main, &trial_line(trace))?;
    let (_, body) = root.split_vertically(TITLE_BAND);
    let (left, right) = body.split_horizontally(560);
    let (right, side) = with_legend(&right);
    let (top, bottom) = right.split_vertically(right.dim_in_pixel().1 / 2);

    // Image plane: y grows downwards, as in the image; plotted as −y with positive labels.
    let pts = samples
        .iter()
        .map(|s| s.s_v)
        .chain(preds.iter().flatten().copied())
        .filter(|p| p.iter().all(|v| v.is_finite()));
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in pts {
        let (x, y) = (p[0].clamp(-0.25, 1.25), p[1].clamp(-0.25, 1.25));
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if !(x0.is_finite() && y0.is_finite()) {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    // Pad, then widen the shorter side so one unit is as long in pixels on both axes
    // (the plot is about 440 x 440 pixels).
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let half = ((x1 - x0).max(y1 - y0) / 2.0 * 1.12).max(0.02);
    let (x0, x1, y0, y1) = (cx - half, cx + half, cy - half, cy + half);
    let inside = |p: &[f64; 2]| p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1;
    let mut chart = ChartBuilder::on(&left)
        .caption("(a) image plane", font(19))
        .margin(10)
        .x_label_area_size(46)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, -y1..-y0)?;
    chart
        .configure_mesh()
        .x_desc("x = u / 640")
        .y_desc("y = v / 480 (down)")
        .label_style(font(15))
        .axis_desc_style(font(17))
        .light_line_style(C_GRID_LIGHT)
        .bold_line_style(C_GRID_BOLD)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| format!("{v:.2}"))
        .y_label_formatter(&|v| format!("{:.2}", -v))
        .draw()?;
    chart.draw_series(samples.iter().zip(&preds).filter_map(|(s, g)| {
        let g = (*g)?;
        (inside(&s.s_v) && inside(&g)).then(|| {
            PathElement::new(
                vec![(s.s_v[0], -s.s_v[1]), (g[0], -g[1])],
                RGBColor(170, 170, 170).stroke_width(1),
            )
        })
    }))?;
    chart.draw_series(
        samples
            .iter()
            .filter(|s| inside(&s.s_v))
            .map(|s| Circle::new((s.s_v[0], -s.s_v[1]), 3, C_SAMPLE.filled())),
    )?;
    chart.draw_series(
        preds
            .iter()
            .flatten()
            .filter(|g| inside(g))
            .map(|g| Circle::new((g[0], -g[1]), 3, C_G.filled())),
    )?;
    if samples.is_empty() {
        note(&left, "no training samples")?;
    }

    // x and y against the sample index.
    let n = samples.len().max(2) as f64;
    for (k, (area, name, desc)) in [
        (&top, "(b) x against the sample index", "x = u / 640"),
        (&bottom, "(c) y against the sample index", "y = v / 480"),
    ]
    .into_iter()
    .enumerate()
    {
        let vals = samples
            .iter()
            .map(|s| s.s_v[k])
            .chain(preds.iter().flatten().map(|g| g[k]))
            .filter(|v| v.is_finite())
            .map(|v| v.clamp(-0.25, 1.25));
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (lo, hi) = if lo.is_finite() {
            let pad = ((hi - lo) * 0.08).max(0.01);
            (lo - pad, hi + pad)
        } else {
            (0.0, 1.0)
        };
        let mut chart = ChartBuilder::on(area)
            .caption(name, font(19))
            .margin(8)
            .margin_right(16)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..n - 0.5, lo..hi)?;
        chart
            .configure_mesh()
            .x_desc("training sample index")
            .y_desc(desc)
            .label_style(font(15))
            .axis_desc_style(font(17))
            .light_line_style(C_GRID_LIGHT)
            .bold_line_style(C_GRID_BOLD)
            .x_labels(10)
            .y_labels(5)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .draw()?;
        let in_y = |v: f64| v >= lo && v <= hi;
        chart.draw_series(
            samples
                .iter()
                .enumerate()
                .filter(|(_, s)| in_y(s.s_v[k]))
                .map(|(i, s)| Circle::new((i as f64, s.s_v[k]), 3, C_SAMPLE.filled())),
        )?;
        chart.draw_series(
            preds
                .iter()
                .enumerate()
                .filter_map(|(i, g)| g.map(|g| (i, g[k])))
                .filter(|(_, v)| in_y(*v))
                .map(|(i, v)| Circle::new((i as f64, v), 3, C_G.filled())),
        )?;
    }

    let mut e = vec![(Mark::Dot(C_SAMPLE), "sᵥ: training samples".to_string())];
    if trace.model.is_some() {
        e.push((Mark::Dot(C_G), "g(μ) at each sample's joints".to_string()));
        e.push((
            Mark::Line(RGBColor(170, 170, 170), 1),
            "residual sᵥ → g(μ)".to_string(),
        ));
        let outside = samples
            .iter()
            .zip(&preds)
            .filter(|(s, g)| !inside(&s.s_v) || g.is_some_and(|g| !inside(&g)))
            .count();
        if outside > 0 {
            e.push((Mark::Fill(WHITE), format!("{outside} off the plot")));
        }
    } else {
        e.push((Mark::Fill(WHITE), "no trained model".to_string()));
    }
    e.push((Mark::Fill(WHITE), "error: |g − sᵥ| in px".to_string()));
    e.push((Mark::Fill(WHITE), "(x · 640, y · 480)".to_string()));
    legend(&side, &e)?;
    Ok(())
}

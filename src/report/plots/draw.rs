//! Drawing helpers every figure uses: the title band, legends beside the plot, panels with
//! their axes and grid, dashed levels, notes on empty plots.

use super::canvas::{Area, Chart};
use super::style::{font, C_GRID_BOLD, C_GRID_LIGHT, C_TEXT_SOFT};
use super::PlotError;
use crate::report::trace::TrialTrace;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The height of the band the title and its second line take, pixels.
pub(crate) const TITLE_BAND: u32 = 70;
/// The width of the legend column beside a plot, pixels.
const LEGEND_WIDTH: u32 = 300;

/// At most `max` characters, with an ellipsis when cut.
pub(crate) fn clip(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut c: String = s.chars().take(max.saturating_sub(1)).collect();
        c.push('…');
        c
    }
}

/// The figure's title and a second, softer line under it.
pub(crate) fn title(root: &Area<'_>, main: &str, sub: &str) -> Result<(), PlotError> {
    let w = root.dim_in_pixel().0 as i32;
    let centre = Pos::new(HPos::Center, VPos::Top);
    root.draw_text(main, &font(26).pos(centre), (w / 2, 10))?;
    root.draw_text(
        &clip(sub, 150),
        &font(17).color(&C_TEXT_SOFT).pos(centre),
        (w / 2, 44),
    )?;
    Ok(())
}

/// The trial in one line: scene, seed, verdict and the time to decision.
pub(crate) fn trial_line(trace: &TrialTrace) -> String {
    let ttd = trace
        .time_to_decision_s
        .filter(|t| t.is_finite())
        .map_or("no decision".to_string(), |t| {
            format!("decided {t:.1} s after the first visual input")
        });
    let reason = if trace.reason.is_empty() {
        String::new()
    } else {
        format!(" — {}", trace.reason)
    };
    format!(
        "scene {} · seed {} · verdict: {} ({ttd}){reason}",
        trace.scene, trace.seed, trace.verdict
    )
}

/// How a legend entry is drawn.
pub(crate) enum Mark {
    Line(RGBColor, u32),
    Faint(RGBColor),
    Dashed(RGBColor),
    Fill(RGBColor),
    Dot(RGBColor),
}

/// A legend in its own box (beside the plot, never over the data).
pub(crate) fn legend(area: &Area<'_>, entries: &[(Mark, String)]) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let row = 26;
    let h = row * entries.len() as i32 + 14;
    let w = area.dim_in_pixel().0 as i32 - 16;
    let (x0, y0) = (8, 14);
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        RGBColor(250, 250, 250).filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        C_GRID_BOLD.stroke_width(1),
    ))?;
    for (i, (mark, text)) in entries.iter().enumerate() {
        let y = y0 + 7 + row * i as i32 + row / 2;
        let (a, b) = (x0 + 10, x0 + 40);
        match *mark {
            Mark::Line(c, width) => area.draw(&PathElement::new(
                vec![(a, y), (b, y)],
                c.stroke_width(width),
            ))?,
            Mark::Faint(c) => area.draw(&PathElement::new(
                vec![(a, y), (b, y)],
                c.mix(0.6).stroke_width(2),
            ))?,
            Mark::Dashed(c) => {
                for s in (a..b).step_by(10) {
                    area.draw(&PathElement::new(
                        vec![(s, y), ((s + 6).min(b), y)],
                        c.stroke_width(2),
                    ))?;
                }
            }
            Mark::Fill(c) => area.draw(&Rectangle::new([(a, y - 8), (b, y + 8)], c.filled()))?,
            Mark::Dot(c) => area.draw(&Circle::new(((a + b) / 2, y), 4, c.filled()))?,
        }
        area.draw_text(
            text,
            &font(16).pos(Pos::new(HPos::Left, VPos::Center)),
            (b + 10, y),
        )?;
    }
    Ok(())
}

/// Splits `area` into the plot and a legend column on its right.
pub(crate) fn with_legend<'a>(area: &Area<'a>) -> (Area<'a>, Area<'a>) {
    let w = area.dim_in_pixel().0;
    area.split_horizontally(w.saturating_sub(LEGEND_WIDTH))
}

/// A panel's axes: ranges, descriptions, how many labels (x, y) and how they read.
pub(crate) struct Axes<'f> {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub x_desc: &'f str,
    pub y_desc: &'f str,
    pub labels: (usize, usize),
    pub x_fmt: &'f dyn Fn(&f64) -> String,
    pub y_fmt: &'f dyn Fn(&f64) -> String,
    /// Pixels left of the plot for the y labels and description.
    pub y_label_width: u32,
}

impl<'f> Axes<'f> {
    /// `x` and `y` described by `desc` (x, y), 12 and 6 labels read by [`tick`].
    pub fn new(x: (f64, f64), y: (f64, f64), desc: (&'f str, &'f str)) -> Self {
        Self {
            x,
            y,
            x_desc: desc.0,
            y_desc: desc.1,
            labels: (12, 6),
            x_fmt: &tick,
            y_fmt: &tick,
            y_label_width: 78,
        }
    }
}

/// A tick's label: at most three decimals, no trailing zeros.
pub(crate) fn tick(v: &f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// A panel: its caption, the axes and the grid drawn.
pub(crate) fn panel<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    axes: &Axes<'_>,
) -> Result<Chart<'a, 'b>, PlotError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, font(19))
        .margin(8)
        .margin_right(16)
        .x_label_area_size(46)
        .y_label_area_size(axes.y_label_width)
        .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .label_style(font(15))
        .axis_desc_style(font(17))
        .light_line_style(C_GRID_LIGHT)
        .bold_line_style(C_GRID_BOLD)
        .x_labels(axes.labels.0)
        .y_labels(axes.labels.1)
        .x_label_formatter(axes.x_fmt)
        .y_label_formatter(axes.y_fmt)
        .draw()?;
    Ok(chart)
}

/// 0 to the largest finite value (and `floor`) plus a margin.
pub(crate) fn upper(values: impl Iterator<Item = f64>, floor: f64) -> f64 {
    let m = values.filter(|v| v.is_finite()).fold(floor, f64::max);
    if m > 0.0 {
        m * 1.08
    } else {
        1.0
    }
}

/// A dashed horizontal line at `y` across `x`.
pub(crate) fn dashed_h(
    chart: &mut Chart<'_, '_>,
    x: (f64, f64),
    y: f64,
    c: RGBColor,
) -> Result<(), PlotError> {
    chart.draw_series(DashedLineSeries::new(
        vec![(x.0, y), (x.1, y)],
        10,
        7,
        c.stroke_width(2),
    ))?;
    Ok(())
}

/// A note in the middle of an empty plot.
pub(crate) fn note(area: &Area<'_>, text: &str) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    area.draw_text(
        text,
        &font(20)
            .color(&C_TEXT_SOFT)
            .pos(Pos::new(HPos::Center, VPos::Center)),
        (w as i32 / 2, h as i32 / 2),
    )?;
    Ok(())
}

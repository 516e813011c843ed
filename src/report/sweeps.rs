//! The experiment's figures (`selfother experiment --plots DIR`): the robustness suite's
//! curves, `sweep_NAME.png` — (a) p(self) against the swept value with every trial's verdict
//! and the expected one, (b) the time to decision of every decided trial with the median and
//! the mean — and the decision times of a suite's conditions, `decision_times.png` — (a) an
//! ECDF per condition (the fraction of its trials decided by time t), (b) every trial's time,
//! coloured by its verdict. Drawn with the demo figures' font and helpers ([`super::plots`]).

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::plots::{
    blend, font, legend, note, panel, prepare, render, runs, title, upper, verdict_colour,
    with_legend, write_png, Area, Axes, Mark, PlotError, C_OTHER, C_PSELF, C_SELF, C_TEXT_SOFT,
    C_UNDECIDED, TITLE_BAND,
};
use crate::cli::experiment::robustness::{sweep, Sweep};
use crate::cli::experiment::suite::Split;
use crate::cli::experiment::table::{Row, TrialResult};
use actors::evidence::Verdict;

/// A sweep's figure, pixels.
pub const SWEEP_SIZE: (u32, u32) = (1400, 1000);
/// The decision times' figure, pixels.
pub const DECISION_TIMES_SIZE: (u32, u32) = (1400, 1000);

/// One colour per split's curve (test, dev).
const C_SPLIT: [RGBColor; 2] = [C_PSELF, RGBColor(148, 103, 189)];
/// One colour per condition (matplotlib's tab10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Writes `sweep_NAME.png` into `dir` (created if missing) for every sweep among `rows` (the
/// robustness suite's; rows of other conditions are left out); returns their paths.
pub fn write_sweeps(rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    prepare(dir)?;
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.condition.as_str()) {
            names.push(&r.condition);
        }
    }
    let mut out = Vec::new();
    for s in names.into_iter().filter_map(sweep) {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.condition == s.name).collect();
        let rgb = render(SWEEP_SIZE, |root| sweep_figure(root, s, &mine))?;
        let path = dir.join(format!("sweep_{}.png", s.name));
        write_png(&path, SWEEP_SIZE, &rgb)?;
        out.push(path);
    }
    Ok(out)
}

/// Writes `decision_times.png` into `dir` (created if missing): every row of `rows` a
/// condition; undecided trials are drawn at `max_duration`. Returns its path.
pub fn write_decision_times(
    rows: &[Row],
    max_duration: f64,
    dir: &Path,
) -> Result<PathBuf, PlotError> {
    prepare(dir)?;
    let rgb = render(DECISION_TIMES_SIZE, |root| {
        decision_figure(root, rows, max_duration)
    })?;
    let path = dir.join("decision_times.png");
    write_png(&path, DECISION_TIMES_SIZE, &rgb)?;
    Ok(path)
}

// ---------------------------------------------------------------- data preparation

/// The distinct `items`, in order of first appearance.
fn distinct<T: PartialEq>(items: impl Iterator<Item = T>) -> Vec<T> {
    let mut out = Vec::new();
    for item in items {
        if !out.contains(&item) {
            out.push(item);
        }
    }
    out
}

/// The splits among `rows`, in order of appearance.
fn splits<'a>(rows: impl Iterator<Item = &'a Row>) -> Vec<Split> {
    distinct(rows.map(|r| r.split))
}

fn split_names(splits: &[Split]) -> String {
    let names: Vec<&str> = splits.iter().map(|s| s.name()).collect();
    format!("{} split", names.join(" and "))
}

/// The x axis around `values`, with a margin.
fn x_range(values: &[f64]) -> (f64, f64) {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// How far apart a value's trials are spread in x: a little of the axis, well inside the
/// gap to the next value.
fn jitter_width(values: &[f64], x: (f64, f64)) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let gap = v
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|g| *g > 0.0)
        .fold(f64::INFINITY, f64::min);
    (0.025 * (x.1 - x.0)).min(0.35 * gap)
}

/// Trial `i` of `n`'s offset, spread evenly over `width` around 0.
fn offset(i: usize, n: usize, width: f64) -> f64 {
    if n <= 1 {
        0.0
    } else {
        (i as f64 / (n - 1) as f64 - 0.5) * width
    }
}

/// Where a trial's verdict sits on the p(self) axis: self 1, other 0, undecided ½.
fn verdict_y(t: &TrialResult) -> f64 {
    match t.verdict {
        Some(Verdict::SelfAgent) => 1.0,
        Some(Verdict::Other) => 0.0,
        None => 0.5,
    }
}

/// The mean of the decided trials' times.
fn mean_time(r: &Row) -> Option<f64> {
    let t: Vec<f64> = r
        .results
        .iter()
        .filter_map(|t| t.time_to_decision_s)
        .collect();
    (!t.is_empty()).then(|| t.iter().sum::<f64>() / t.len() as f64)
}

/// The runs of points (the row's value, `y` of the row) of `split`'s rows, broken where a
/// row has none.
fn curve(rows: &[&Row], split: Split, y: impl Fn(&Row) -> Option<f64>) -> Vec<Vec<(f64, f64)>> {
    runs(
        rows.iter()
            .filter(|r| r.split == split)
            .filter_map(|r| Some((r.value?, y(r)))),
    )
}

/// The trials of `rows` that ran, each with its x (the value, spread by `width`).
fn trial_points<'a>(rows: &'a [&'a Row], width: f64) -> Vec<(f64, &'a TrialResult)> {
    rows.iter()
        .flat_map(|r| {
            let n = r.results.len();
            let v = r.value.unwrap_or(0.0);
            r.results
                .iter()
                .enumerate()
                .filter(|(_, t)| t.error.is_none())
                .map(move |(i, t)| (v + offset(i, n, width), t))
        })
        .collect()
}

// ---------------------------------------------------------------- the figures

/// One sweep: p(self) and the time to decision against the swept value.
fn sweep_figure(root: &Area<'_>, s: &Sweep, rows: &[&Row]) -> Result<(), PlotError> {
    let splits = splits(rows.iter().copied());
    let per_value = rows.iter().map(|r| r.trials).max().unwrap_or(0);
    title(
        root,
        &format!("Robustness: {}", s.title),
        &format!(
            "scene {} · {} · {per_value} trials per value · {}",
            s.scene.name(),
            split_names(&splits),
            s.expectation
        ),
    )?;
    let (_, body) = root.split_vertically(TITLE_BAND);
    let h = body.dim_in_pixel().1;
    let (top, bottom) = body.split_vertically(h * 11 / 20);
    let x = x_range(s.values);
    let width = jitter_width(s.values, x);
    let points = trial_points(rows, width);

    // (a) p(self).
    let (plot, side) = with_legend(&top);
    let axes = Axes::new(x, (-0.08, 1.08), (s.axis, "p(self)"));
    let mut chart = panel(
        &plot,
        "(a) the fraction of trials ending “self”, and every trial's verdict",
        &axes,
    )?;
    let expected: Vec<(f64, f64)> = s
        .values
        .iter()
        .map(|&v| {
            (
                v,
                f64::from(u8::from((s.expected)(v) == Verdict::SelfAgent)),
            )
        })
        .collect();
    chart.draw_series(DashedLineSeries::new(
        expected,
        8,
        6,
        BLACK.mix(0.45).stroke_width(2),
    ))?;
    let mut entries = Vec::new();
    for (k, &split) in splits.iter().enumerate() {
        let c = C_SPLIT[k % C_SPLIT.len()];
        for line in curve(rows, split, Row::p_self) {
            chart.draw_series(line.iter().map(|&p| Circle::new(p, 6, c.filled())))?;
            chart.draw_series(LineSeries::new(line, c.stroke_width(3)))?;
        }
        entries.push((Mark::Line(c, 3), format!("p(self), {} split", split.name())));
    }
    // The trials over the curve (a value's middle trial sits on its point).
    chart.draw_series(points.iter().map(|(x, t)| {
        let c = verdict_colour(t.verdict_name());
        Circle::new((*x, verdict_y(t)), 4, c.mix(0.85).filled())
    }))?;
    // Below the axis's 0, under the value: how many of its trials did not run.
    let errors: usize = rows.iter().map(|r| r.errors).sum();
    for r in rows.iter().filter(|r| r.errors > 0) {
        let text = if r.errors == r.trials {
            "no trial ran".to_owned()
        } else {
            format!("{} of {} did not run", r.errors, r.trials)
        };
        let style = font(14)
            .color(&C_TEXT_SOFT)
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart.draw_series(std::iter::once(Text::new(
            text,
            (r.value.unwrap_or(0.0), -0.045),
            style,
        )))?;
    }
    entries.extend([
        (
            Mark::Dashed(blend(BLACK, 0.45)),
            "expected verdict".to_owned(),
        ),
        (Mark::Dot(C_SELF), "a trial: self (at 1)".to_owned()),
        (Mark::Dot(C_OTHER), "a trial: other (at 0)".to_owned()),
        (Mark::Dot(C_UNDECIDED), "a trial: undecided (½)".to_owned()),
    ]);
    if errors > 0 {
        entries.push((
            Mark::Fill(WHITE),
            format!("{errors} trials did not run (noted)"),
        ));
    }
    legend(&side, &entries)?;
    if points.is_empty() {
        note(&plot, "no trial ran")?;
    }

    // (b) time to decision.
    let (plot, side) = with_legend(&bottom);
    let times = points.iter().filter_map(|(_, t)| t.time_to_decision_s);
    let axes = Axes {
        y: (0.0, upper(times, 1.0)),
        y_desc: "time to decision (s)",
        ..axes
    };
    let mut chart = panel(
        &plot,
        "(b) the time to decision of every decided trial, with the median and the mean",
        &axes,
    )?;
    let mut entries = Vec::new();
    for (k, &split) in splits.iter().enumerate() {
        let c = C_SPLIT[k % C_SPLIT.len()];
        for median in curve(rows, split, |r| r.median_time_to_decision_s) {
            chart.draw_series(median.iter().map(|&p| Circle::new(p, 5, c.filled())))?;
            chart.draw_series(LineSeries::new(median, c.stroke_width(3)))?;
        }
        for mean in curve(rows, split, mean_time) {
            chart.draw_series(DashedLineSeries::new(mean, 8, 6, c.stroke_width(2)))?;
        }
        entries.push((Mark::Line(c, 3), format!("median, {} split", split.name())));
        entries.push((Mark::Dashed(c), format!("mean, {} split", split.name())));
    }
    chart.draw_series(points.iter().filter_map(|(x, t)| {
        let c = verdict_colour(t.verdict_name());
        t.time_to_decision_s
            .map(|y| Circle::new((*x, y), 4, c.mix(0.85).filled()))
    }))?;
    let undecided: usize = rows.iter().map(|r| r.undecided).sum();
    entries.extend([
        (Mark::Dot(C_SELF), "a trial ending self".to_owned()),
        (Mark::Dot(C_OTHER), "a trial ending other".to_owned()),
        (
            Mark::Fill(WHITE),
            format!("undecided: {undecided} (no time)"),
        ),
    ]);
    legend(&side, &entries)?;
    if !points.iter().any(|(_, t)| t.time_to_decision_s.is_some()) {
        note(&plot, "no trial decided")?;
    }
    Ok(())
}

/// The time to decision per condition: its ECDF, then every trial.
fn decision_figure(root: &Area<'_>, rows: &[Row], max_duration: f64) -> Result<(), PlotError> {
    let splits = splits(rows.iter());
    let label = |r: &Row| {
        if splits.len() > 1 {
            format!("{} {}", r.label(), r.split.name())
        } else {
            r.label()
        }
    };
    let trials: usize = rows.iter().map(|r| r.trials).sum();
    title(
        root,
        "Time to decision per condition",
        &format!(
            "{trials} trials · {} · sim seconds from the first visual input to the verdict; \
             undecided trials ran {max_duration} s",
            split_names(&splits)
        ),
    )?;
    let (_, body) = root.split_vertically(TITLE_BAND);
    let h = body.dim_in_pixel().1;
    let (top, bottom) = body.split_vertically(h / 2);
    let all = rows.iter().flat_map(|r| &r.results);
    let undecided = rows.iter().any(|r| r.undecided > 0);
    let x1 = upper(
        all.filter_map(|t| t.time_to_decision_s)
            .chain(undecided.then_some(max_duration)),
        1.0,
    );

    // (a) ECDF.
    let (plot, side) = with_legend(&top);
    let axes = Axes {
        labels: (14, 6),
        ..Axes::new(
            (0.0, x1),
            (0.0, 1.02),
            ("time to decision t (s)", "fraction decided by t"),
        )
    };
    let mut chart = panel(
        &plot,
        "(a) the fraction of each condition's trials decided by time t (ECDF; legend: \
         decided of run)",
        &axes,
    )?;
    // A colour per condition; its splits' curves told apart by the stroke (the first solid,
    // the second dashed).
    let conditions = distinct(rows.iter().map(Row::label));
    let mut entries = Vec::new();
    for r in rows {
        let name = r.label();
        let k = conditions.iter().position(|c| *c == name).unwrap_or(0);
        let c = PALETTE[k % PALETTE.len()];
        let dashed = splits.iter().position(|&s| s == r.split) == Some(1);
        let ran = (r.trials - r.errors).max(1) as f64;
        let mut t: Vec<f64> = r
            .results
            .iter()
            .filter_map(|t| t.time_to_decision_s)
            .collect();
        t.sort_by(f64::total_cmp);
        let mut steps = vec![(0.0, 0.0)];
        for (i, &ti) in t.iter().enumerate() {
            steps.push((ti, i as f64 / ran));
            steps.push((ti, (i + 1) as f64 / ran));
        }
        steps.push((x1, t.len() as f64 / ran));
        let text = format!("{} ({} of {})", label(r), t.len(), r.trials - r.errors);
        if dashed {
            chart.draw_series(DashedLineSeries::new(steps, 8, 5, c.stroke_width(2)))?;
            entries.push((Mark::Dashed(c), text));
        } else {
            chart.draw_series(LineSeries::new(steps, c.stroke_width(2)))?;
            entries.push((Mark::Line(c, 3), text));
        }
    }
    legend(&side, &entries)?;
    if rows.is_empty() {
        note(&plot, "no conditions")?;
    }

    // (b) every trial.
    let (plot, side) = with_legend(&bottom);
    let n = rows.len();
    let names: Vec<String> = rows.iter().map(label).collect();
    // The first condition at the top.
    let row_y = |k: usize| (n - 1 - k) as f64;
    let name_at = |v: &f64| {
        let k = v.round();
        if (v - k).abs() > 1e-6 || k < 0.0 || k as usize >= n {
            return String::new();
        }
        names[n - 1 - k as usize].clone()
    };
    let axes = Axes {
        y: (-0.6, n as f64 - 0.4),
        y_desc: "",
        labels: (14, n.max(1)),
        y_fmt: &name_at,
        // A label of 15 px type is about 8 px a character wide.
        y_label_width: names
            .iter()
            .map(|s| 8 * s.len() as u32 + 24)
            .fold(78, u32::max),
        ..axes
    };
    let mut chart = panel(
        &plot,
        "(b) every trial's time to decision, coloured by its verdict",
        &axes,
    )?;
    for (k, r) in rows.iter().enumerate() {
        let m = r.results.len();
        chart.draw_series(
            r.results
                .iter()
                .enumerate()
                .filter(|(_, t)| t.error.is_none())
                .map(|(i, t)| {
                    let y = row_y(k) + offset(i, m, 0.4);
                    match t.time_to_decision_s {
                        Some(x) => {
                            let c = verdict_colour(t.verdict_name());
                            Circle::new((x, y), 4, c.mix(0.75).filled())
                        }
                        None => Circle::new((max_duration, y), 4, C_UNDECIDED.stroke_width(1)),
                    }
                }),
        )?;
    }
    legend(
        &side,
        &[
            (Mark::Dot(C_SELF), "a trial ending self".to_owned()),
            (Mark::Dot(C_OTHER), "a trial ending other".to_owned()),
            (
                Mark::Dot(C_UNDECIDED),
                format!("undecided (at {max_duration} s)"),
            ),
        ],
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::experiment::robustness::robustness;
    use crate::cli::experiment::suite::paper;
    use crate::cli::experiment::table::tests::{failed, ran};
    use crate::report::plots::tick;

    fn is_png(path: &Path) {
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{}",
            path.display()
        );
        assert!(
            bytes.len() > 20_000,
            "{}: {} bytes",
            path.display(),
            bytes.len()
        );
    }

    #[test]
    fn the_figures_are_written_with_errors_and_undecided_trials() {
        let dir = std::env::temp_dir().join(format!("selfother-sweeps-{}", std::process::id()));
        let (me, other) = (Some(Verdict::SelfAgent), Some(Verdict::Other));
        let trials = [
            vec![
                ran(me, Some(10.0)),
                ran(me, Some(12.0)),
                ran(other, Some(20.0)),
            ],
            vec![ran(me, Some(15.0)), ran(None, None), failed("no placement")],
            vec![failed("no placement"), failed("no placement")],
            vec![ran(other, Some(20.0)); 3],
        ];
        let rows: Vec<Row> = robustness(&["frame-drop".into()], Some(3))
            .iter()
            .zip(trials)
            .map(|(c, t)| Row::new(c, Split::Test, t))
            .collect();
        let written = write_sweeps(&rows, &dir).unwrap();
        assert_eq!(written, [dir.join("sweep_frame-drop.png")]);
        is_png(&written[0]);
        let rows: Vec<Row> = paper(true, Some(2))
            .iter()
            .map(|c| Row::new(c, Split::Dev, vec![ran(me, Some(9.0)), ran(None, None)]))
            .collect();
        let path = write_decision_times(&rows, 60.0, &dir).unwrap();
        assert_eq!(path, dir.join("decision_times.png"));
        is_png(&path);
        if std::env::var_os("SELFOTHER_KEEP_FIGURES").is_none() {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }

    #[test]
    fn ticks_and_spreads() {
        assert_eq!(tick(&0.25), "0.25");
        assert_eq!(tick(&100.0), "100");
        assert_eq!(tick(&0.30000000000000004), "0.3");
        assert_eq!(tick(&-0.0001), "0");
        let values = [0.0, 33.0, 100.0, 1000.0];
        let x = x_range(&values);
        assert!(x.0 < 0.0 && x.1 > 1000.0);
        let w = jitter_width(&values, x);
        assert!(w > 0.0 && w < 33.0 * 0.5, "{w}");
        assert_eq!(offset(0, 1, w), 0.0);
        assert_eq!(offset(0, 3, 2.0), -1.0);
        assert_eq!(offset(2, 3, 2.0), 1.0);
        let (lo, hi) = x_range(&[0.5]);
        assert!((lo - 0.44).abs() < 1e-12 && (hi - 0.56).abs() < 1e-12);
    }
}

//! The demo's figures, as PNG files: the evidence over the trial (errors and p_self, the
//! paper's Fig. 8a), the forward model on its training set (Fig. 5a), p(contingent) over the
//! trial, and a contact sheet of camera snapshots. Drawn by `plotters` into RGB buffers and
//! encoded by `png`; text uses a DejaVu Sans subset embedded from `assets/fonts/`, so nothing
//! outside the binary (no fontconfig, no system fonts) is needed at build or run time.

use super::trace::{FrameRow, Snapshot, TracePhase, TrialTrace};
use actors::evidence::EvidenceConfig;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// DejaVu Sans, cut to Latin-1, Greek, sub/superscripts, arrows and maths operators
/// (assets/fonts/README.md says how; the licence is beside it).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");
/// The family every text style here names; the embedded font is registered under it.
const FAMILY: &str = "sans-serif";

/// Image width and height the visual quantities are normalised by (pixels).
const IMAGE_W: f64 = 640.0;
const IMAGE_H: f64 = 480.0;

/// Size of `fig6_evidence.png`, pixels.
pub const EVIDENCE_SIZE: (u32, u32) = (1400, 1050);
/// Size of `fig4_forward_model.png`, pixels.
pub const FORWARD_MODEL_SIZE: (u32, u32) = (1400, 640);
/// Size of `fig5_contingency.png`, pixels.
pub const CONTINGENCY_SIZE: (u32, u32) = (1400, 520);
/// One snapshot's cell on the contact sheet (the frame scaled to fit), pixels.
pub const CELL: (u32, u32) = (320, 240);
/// Snapshots per row of the contact sheet.
pub const SHEET_COLUMNS: usize = 4;
/// At most this many snapshots go on the sheet (evenly picked when there are more).
pub const SHEET_MAX: usize = 24;

const SHEET_GAP: u32 = 10;
const SHEET_CAPTION: u32 = 26;
const SHEET_TITLE: u32 = 64;
const SHEET_LEGEND: u32 = 40;
pub(crate) const TITLE_BAND: u32 = 70;
const LEGEND_WIDTH: u32 = 300;

// Colours (matplotlib's tab10, so the figures read like the usual Python ones).
const C_EP: RGBColor = RGBColor(31, 119, 180);
const C_EV: RGBColor = RGBColor(255, 127, 14);
pub(crate) const C_PSELF: RGBColor = RGBColor(31, 119, 180);
const C_PNORM: RGBColor = RGBColor(127, 127, 127);
const C_PCONT: RGBColor = RGBColor(148, 103, 189);
const C_PTIMING: RGBColor = RGBColor(44, 160, 44);
const C_PCLASS: RGBColor = RGBColor(140, 140, 140);
const C_SAMPLE: RGBColor = RGBColor(31, 119, 180);
const C_G: RGBColor = RGBColor(214, 39, 40);
pub(crate) const C_SELF: RGBColor = RGBColor(44, 160, 44);
pub(crate) const C_OTHER: RGBColor = RGBColor(214, 39, 40);
pub(crate) const C_UNDECIDED: RGBColor = RGBColor(90, 90, 90);
const C_COLLECT: RGBColor = RGBColor(255, 221, 140);
const C_TRAIN: RGBColor = RGBColor(255, 170, 120);
const C_GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
const C_GRID_BOLD: RGBColor = RGBColor(210, 210, 210);
pub(crate) const C_TEXT_SOFT: RGBColor = RGBColor(90, 90, 90);
const C_BBOX: RGBColor = RGBColor(255, 214, 0);
const C_SV_MARK: RGBColor = RGBColor(0, 229, 255);
const C_G_MARK: RGBColor = RGBColor(255, 0, 255);

/// Writing the figures failed.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot encode {} as PNG: {source}", path.display())]
    Encode {
        path: PathBuf,
        source: png::EncodingError,
    },
    #[error("drawing failed: {0}")]
    Draw(String),
    #[error("the embedded font cannot be parsed")]
    Font,
    #[error(
        "snapshot {index} is {width}x{height} and needs {expected} rgb8 bytes, but has {actual}"
    )]
    Snapshot {
        index: usize,
        width: u32,
        height: u32,
        expected: usize,
        actual: usize,
    },
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// The decision thresholds the figures draw (from the evidence actor's configuration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// p_self at or above it decides "self".
    pub self_threshold: f64,
    /// p_self at or below it decides "other".
    pub other_threshold: f64,
    /// delta: a sample is contingent when p(cont) > delta.
    pub delta: f64,
    /// |e_v| above it is an outlier and starts learning (normalised units).
    pub outlier_bound: f64,
    /// The median |e_v| while evaluating above it means "the model cannot explain it".
    pub error_bound: f64,
}

impl From<&EvidenceConfig> for Thresholds {
    fn from(c: &EvidenceConfig) -> Self {
        Self {
            self_threshold: c.self_threshold,
            other_threshold: c.other_threshold,
            delta: c.delta,
            outlier_bound: c.outlier_bound,
            error_bound: c.error_bound,
        }
    }
}

impl Default for Thresholds {
    /// The evidence actor's defaults (0.8, 0.2, delta 0.5, bounds 0.1 and 0.05).
    fn default() -> Self {
        Self::from(&EvidenceConfig::default())
    }
}

/// Writes `fig6_evidence.png`, `fig4_forward_model.png`, `fig5_contingency.png`,
/// `frames.png` and `fig7_blobs.png` ([`super::blobs`]) into `dir` (created if missing), with
/// the thresholds the trial ran with; returns their paths in that order.
pub fn write_all(
    trace: &TrialTrace,
    dir: &Path,
    th: &Thresholds,
) -> Result<Vec<PathBuf>, PlotError> {
    check_snapshots(&trace.snapshots)?;
    prepare(dir)?;
    let mut out = Vec::with_capacity(5);
    let figures: [(&str, (u32, u32), Painter); 5] = [
        ("fig6_evidence.png", EVIDENCE_SIZE, evidence_figure),
        (
            "fig4_forward_model.png",
            FORWARD_MODEL_SIZE,
            forward_model_figure,
        ),
        ("fig5_contingency.png", CONTINGENCY_SIZE, contingency_figure),
        (
            "frames.png",
            sheet_size(trace.snapshots.len()),
            frames_figure,
        ),
        (
            "fig7_blobs.png",
            super::blobs::BLOBS_SIZE,
            super::blobs::figure,
        ),
    ];
    for (name, size, paint) in figures {
        let rgb = render(size, |root| paint(root, trace, th))?;
        let path = dir.join(name);
        write_png(&path, size, &rgb)?;
        out.push(path);
    }
    Ok(out)
}

/// The contact sheet's size for `n` snapshots, pixels.
pub fn sheet_size(n: usize) -> (u32, u32) {
    let n = n.min(SHEET_MAX);
    let cols = n.clamp(1, SHEET_COLUMNS) as u32;
    let rows = n.div_ceil(SHEET_COLUMNS).max(1) as u32;
    let w = (cols * (CELL.0 + SHEET_GAP) + SHEET_GAP).max(2 * CELL.0 + 3 * SHEET_GAP);
    let h = SHEET_TITLE + rows * (SHEET_CAPTION + CELL.1 + SHEET_GAP) + SHEET_LEGEND;
    (w, h)
}

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type Painter = fn(&Area<'_>, &TrialTrace, &Thresholds) -> Result<(), PlotError>;

/// Registers the embedded font with plotters once per process.
fn register() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// Registers the font and creates `dir` (and its parents) for figures.
pub(crate) fn prepare(dir: &Path) -> Result<(), PlotError> {
    register()?;
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Draws with `paint` on a white `size` canvas and returns its rgb8 pixels.
pub(crate) fn render(
    size: (u32, u32),
    paint: impl FnOnce(&Area<'_>) -> Result<(), PlotError>,
) -> Result<Vec<u8>, PlotError> {
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE)?;
        paint(&root)?;
        root.present()?;
    }
    Ok(buf)
}

pub(crate) fn write_png(path: &Path, size: (u32, u32), rgb: &[u8]) -> Result<(), PlotError> {
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let enc_err = |source| PlotError::Encode {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(enc_err)?;
    w.write_image_data(rgb).map_err(enc_err)?;
    w.finish().map_err(enc_err)
}

fn check_snapshots(snaps: &[Snapshot]) -> Result<(), PlotError> {
    for (index, s) in snaps.iter().enumerate() {
        let expected = s.width as usize * s.height as usize * 3;
        if expected == 0 || s.rgb.len() != expected {
            return Err(PlotError::Snapshot {
                index,
                width: s.width,
                height: s.height,
                expected,
                actual: s.rgb.len(),
            });
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- data preparation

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

/// 0 to the largest finite value (and `floor`) plus a margin.
pub(crate) fn upper(values: impl Iterator<Item = f64>, floor: f64) -> f64 {
    let m = values.filter(|v| v.is_finite()).fold(floor, f64::max);
    if m > 0.0 {
        m * 1.08
    } else {
        1.0
    }
}

pub(crate) fn verdict_colour(verdict: &str) -> RGBColor {
    match verdict {
        "self" => C_SELF,
        "other" => C_OTHER,
        _ => C_UNDECIDED,
    }
}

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

// ---------------------------------------------------------------- drawing helpers

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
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

/// `c` at opacity `a` over white.
pub(crate) fn blend(c: RGBColor, a: f64) -> RGBColor {
    let m = |v: u8| (f64::from(v) * a + 255.0 * (1.0 - a)).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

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

// ---------------------------------------------------------------- the figures

/// |e_p|, |e_v| and p_self (with p_norm) over sim time.
fn evidence_figure(root: &Area<'_>, trace: &TrialTrace, th: &Thresholds) -> Result<(), PlotError> {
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

/// p(contingent) over sim time with the threshold delta.
fn contingency_figure(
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

/// The training samples s_v against g(μ) of the trained model at each sample's joints.
fn forward_model_figure(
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

/// The snapshots side by side, each with the blob's box, s_v and g(μ) drawn.
fn frames_figure(root: &Area<'_>, trace: &TrialTrace, _th: &Thresholds) -> Result<(), PlotError> {
    let picked = pick(trace.snapshots.len(), SHEET_MAX);
    let main = format!(
        "Camera snapshots ({} of {})",
        picked.len(),
        trace.snapshots.len()
    );
    title(root, &main, &trial_line(trace))?;
    let (w, h) = root.dim_in_pixel();
    if picked.is_empty() {
        note(root, "no snapshots were kept")?;
    }
    for (slot, &index) in picked.iter().enumerate() {
        let s = &trace.snapshots[index];
        let (col, row) = ((slot % SHEET_COLUMNS) as u32, (slot / SHEET_COLUMNS) as u32);
        let cx = (SHEET_GAP + col * (CELL.0 + SHEET_GAP)) as i32;
        let cy = (SHEET_TITLE + row * (SHEET_CAPTION + CELL.1 + SHEET_GAP)) as i32;
        let phase = nearest_phase(&trace.frames, s.t).map_or("", TracePhase::name);
        let mut caption = format!("t = {:.2} s  {phase}", s.t);
        if let (Some(v), Some(g)) = (s.s_v, s.g) {
            let e = ((g[0] - v[0]) * IMAGE_W).hypot((g[1] - v[1]) * IMAGE_H);
            caption.push_str(&format!("  |eᵥ| {e:.0} px"));
        }
        root.draw_text(
            &caption,
            &font(16).pos(Pos::new(HPos::Left, VPos::Center)),
            (cx + 2, cy + SHEET_CAPTION as i32 / 2),
        )?;
        let top = cy + SHEET_CAPTION as i32;
        root.draw(&Rectangle::new(
            [(cx, top), (cx + CELL.0 as i32, top + CELL.1 as i32)],
            RGBColor(30, 30, 30).filled(),
        ))?;
        let (sw, sh, rgb) = fit(s, CELL);
        let (ox, oy) = (
            cx + (CELL.0 - sw) as i32 / 2,
            top + (CELL.1 - sh) as i32 / 2,
        );
        if let Some(img) = BitMapElement::with_owned_buffer((ox, oy), (sw, sh), rgb) {
            root.draw(&img)?;
        }
        let kx = f64::from(sw) / f64::from(s.width);
        let ky = f64::from(sh) / f64::from(s.height);
        let px = |x: f64, y: f64| (ox + (x * kx).round() as i32, oy + (y * ky).round() as i32);
        if let Some([x0, y0, x1, y1]) = s.bbox {
            let (a, b) = (
                px(f64::from(x0), f64::from(y0)),
                px(f64::from(x1 + 1), f64::from(y1 + 1)),
            );
            root.draw(&Rectangle::new([a, b], C_BBOX.stroke_width(1)))?;
            root.draw(&Rectangle::new(
                [(a.0 + 1, a.1 + 1), (b.0 - 1, b.1 - 1)],
                C_BBOX.stroke_width(1),
            ))?;
        }
        let inside =
            |p: (i32, i32)| p.0 >= ox && p.1 >= oy && p.0 < ox + sw as i32 && p.1 < oy + sh as i32;
        if let Some(v) = s.s_v.filter(|v| v.iter().all(|c| c.is_finite())) {
            let p = px(v[0] * f64::from(s.width), v[1] * f64::from(s.height));
            if inside(p) {
                root.draw(&Cross::new(p, 7, BLACK.stroke_width(4)))?;
                root.draw(&Cross::new(p, 7, C_SV_MARK.stroke_width(2)))?;
            }
        }
        if let Some(g) = s.g.filter(|g| g.iter().all(|c| c.is_finite())) {
            let p = px(g[0] * f64::from(s.width), g[1] * f64::from(s.height));
            if inside(p) {
                root.draw(&Circle::new(p, 8, BLACK.stroke_width(4)))?;
                root.draw(&Circle::new(p, 8, C_G_MARK.stroke_width(2)))?;
            }
        }
    }

    // The key, along the bottom.
    let y = h as i32 - SHEET_LEGEND as i32 / 2;
    let mut x = SHEET_GAP as i32 + 4;
    let key = font(16).pos(Pos::new(HPos::Left, VPos::Center));
    root.draw(&Rectangle::new(
        [(x, y - 7), (x + 22, y + 7)],
        C_BBOX.stroke_width(2),
    ))?;
    root.draw_text("largest moving blob", &key, (x + 30, y))?;
    x += 220;
    root.draw(&Cross::new((x + 10, y), 7, C_SV_MARK.stroke_width(2)))?;
    root.draw_text("sᵥ (its centroid)", &key, (x + 26, y))?;
    x += 190;
    root.draw(&Circle::new((x + 10, y), 8, C_G_MARK.stroke_width(2)))?;
    let g_key = if w >= 800 {
        "g(μ) (where the model expects the hand)"
    } else {
        "g(μ)"
    };
    root.draw_text(g_key, &key, (x + 26, y))?;
    Ok(())
}

/// Up to `max` indices out of `n`, evenly spread, first and last included.
fn pick(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    let mut v: Vec<usize> = (0..max)
        .map(|i| (i as f64 * (n - 1) as f64 / (max - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// The phase of the frame nearest in time to `t`.
fn nearest_phase(frames: &[FrameRow], t: f64) -> Option<TracePhase> {
    frames
        .iter()
        .filter(|f| f.t.is_finite())
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .map(|f| f.phase)
}

/// The snapshot scaled to fit in `cell` (aspect kept): each output pixel is the mean of the
/// source pixels it covers. Returns width, height and rgb8 pixels.
pub(crate) fn fit(s: &Snapshot, cell: (u32, u32)) -> (u32, u32, Vec<u8>) {
    let scale =
        (f64::from(cell.0) / f64::from(s.width)).min(f64::from(cell.1) / f64::from(s.height));
    let w = ((f64::from(s.width) * scale).round() as u32).clamp(1, cell.0);
    let h = ((f64::from(s.height) * scale).round() as u32).clamp(1, cell.1);
    let (sw, sh) = (s.width as usize, s.height as usize);
    let span = |d: usize, out: usize, src: usize| {
        let a = d * src / out;
        let b = ((d + 1) * src / out).max(a + 1).min(src);
        a..b
    };
    let mut out = Vec::with_capacity(w as usize * h as usize * 3);
    for dy in 0..h as usize {
        let ys = span(dy, h as usize, sh);
        for dx in 0..w as usize {
            let xs = span(dx, w as usize, sw);
            let mut sum = [0u64; 3];
            let mut n = 0u64;
            for y in ys.clone() {
                for x in xs.clone() {
                    let i = (y * sw + x) * 3;
                    for (acc, v) in sum.iter_mut().zip(&s.rgb[i..i + 3]) {
                        *acc += u64::from(*v);
                    }
                    n += 1;
                }
            }
            out.extend(sum.iter().map(|v| ((v + n / 2) / n) as u8));
        }
    }
    (w, h, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::blobs::BLOBS_SIZE;
    use crate::report::trace::{BlobTrace, TrainingSample};
    use actors::evidence::Verdict;
    use actors::forward_model::{fit as fit_mdn, MdnConfig};

    /// A trial shaped like a mirror run: observing, collecting, training, evaluating,
    /// accumulating, decided "self".
    fn synthetic(with_model: bool) -> TrialTrace {
        let joints = |i: usize| {
            let a = (i as f64 * 0.11).sin();
            [0.2 + 0.5 * a, 0.3, -0.1 * a, 1.2, 0.4 * a, 0.1, 0.0]
        };
        let hand = |q: &[f64; 7]| [0.5 + 0.3 * q[0], 0.45 - 0.2 * q[4]];
        let training: Vec<TrainingSample> = (0..60)
            .map(|i| {
                let q = joints(i);
                TrainingSample {
                    joints: q,
                    s_v: hand(&q),
                }
            })
            .collect();
        let model = with_model.then(|| {
            let x: Vec<[f64; 7]> = training.iter().map(|s| s.joints).collect();
            let y: Vec<[f64; 2]> = training.iter().map(|s| s.s_v).collect();
            let cfg = MdnConfig {
                epochs: 200,
                ..MdnConfig::default()
            };
            fit_mdn(&x, &y, &cfg)
                .expect("the MDN trains on 60 samples")
                .0
        });
        let frames: Vec<FrameRow> = (0..300)
            .map(|i| {
                let t = i as f64 / 10.0;
                let phase = match t {
                    t if t < 2.0 => TracePhase::Observing,
                    t if t < 12.0 => TracePhase::Collecting,
                    t if t < 13.0 => TracePhase::Training,
                    t if t < 15.0 => TracePhase::Evaluating,
                    t if t < 25.0 => TracePhase::Accumulating,
                    _ => TracePhase::Decided,
                };
                let trained = t >= 13.0;
                let p = ((t - 15.0) / 8.0).clamp(0.0, 1.0);
                FrameRow {
                    t,
                    phase,
                    e_p: 0.05 + 0.03 * (t * 2.0).sin().abs(),
                    e_v: trained.then_some(0.02 + 0.01 * (t * 3.0).cos().abs()),
                    p_self: p,
                    p_norm: (p + 0.1 * (t * 5.0).sin()).clamp(0.0, 1.0),
                    p_cont: 0.5 + 0.45 * (t * 1.3).sin(),
                    p_classifier: 0.5 + 0.45 * (t * 1.3).sin(),
                    p_timing: Some(0.9),
                    s_v: (t >= 1.0).then_some([0.5, 0.4]),
                    g: trained.then_some([0.52, 0.41]),
                }
            })
            .collect();
        let snapshots = (0..5)
            .map(|i| Snapshot {
                t: 3.0 * i as f64,
                width: 64,
                height: 48,
                rgb: [0u8, 128, 64].repeat(64 * 48),
                bbox: Some([20, 10, 40, 30]),
                s_v: Some([0.5, 0.4]),
                g: (i >= 3).then_some([0.55, 0.42]),
            })
            .collect();
        TrialTrace {
            scene: "mirror".into(),
            seed: 7,
            frames,
            training,
            model,
            verdict: "self".into(),
            reason: "p_self held above 0.8".into(),
            time_to_decision_s: Some(24.0),
            snapshots,
            blobs: synthetic_blobs(),
        }
    }

    /// Two blobs over the accumulation: one rising to "self", one falling to "other", and
    /// a fragment too short to draw.
    fn synthetic_blobs() -> Vec<BlobTrace> {
        let series = |f: fn(f64) -> f64| {
            (0..60)
                .map(|i| (20.0 + 0.1 * f64::from(i), f(f64::from(i))))
                .collect()
        };
        vec![
            BlobTrace {
                id: 3,
                verdict: Some(Verdict::SelfAgent),
                samples: 60,
                centroid: [0.5, 0.4],
                p_self: series(|i| 0.5 + 0.0075 * i),
                mine: Some(true),
            },
            BlobTrace {
                id: 5,
                verdict: Some(Verdict::Other),
                samples: 60,
                centroid: [0.2, 0.7],
                p_self: series(|i| 0.5 - 0.0075 * i),
                mine: Some(false),
            },
            BlobTrace {
                id: 6,
                verdict: None,
                samples: 2,
                centroid: [0.9, 0.1],
                p_self: vec![(21.0, 0.5), (21.1, 0.49)],
                mine: None,
            },
        ]
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("selfother-plots-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// Decodes a PNG: width, height and rgb8 pixels.
    fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
        let file = std::fs::File::open(path).expect("the PNG exists");
        let mut r = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .expect("a PNG header");
        let mut buf = vec![0; r.output_buffer_size().expect("a buffer size")];
        let info = r.next_frame(&mut buf).expect("PNG data");
        assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
        assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    /// Pixels within `tol` of `c` on every channel.
    fn count(rgb: &[u8], c: RGBColor, tol: i32) -> usize {
        rgb.chunks_exact(3)
            .filter(|p| {
                (i32::from(p[0]) - i32::from(c.0)).abs() <= tol
                    && (i32::from(p[1]) - i32::from(c.1)).abs() <= tol
                    && (i32::from(p[2]) - i32::from(c.2)).abs() <= tol
            })
            .count()
    }

    fn non_white(rgb: &[u8]) -> usize {
        rgb.chunks_exact(3)
            .filter(|p| p != &[255, 255, 255])
            .count()
    }

    #[test]
    fn writes_five_valid_pngs_with_their_content() {
        let dir = scratch("full");
        let trace = synthetic(true);
        let paths = write_all(&trace, &dir, &Thresholds::default()).expect("plots written");
        let names: Vec<_> = paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "fig6_evidence.png",
                "fig4_forward_model.png",
                "fig5_contingency.png",
                "frames.png",
                "fig7_blobs.png"
            ]
        );
        let sizes = [
            EVIDENCE_SIZE,
            FORWARD_MODEL_SIZE,
            CONTINGENCY_SIZE,
            sheet_size(5),
            BLOBS_SIZE,
        ];
        let mut images = Vec::new();
        for (p, size) in paths.iter().zip(sizes) {
            let (w, h, rgb) = decode(p);
            assert_eq!((w, h), size, "{}", p.display());
            assert!(
                non_white(&rgb) > (w * h / 50) as usize,
                "{} is nearly blank",
                p.display()
            );
            images.push(rgb);
        }
        // 5 snapshots: 4 columns, 2 rows.
        assert_eq!(sheet_size(5), (4 * 330 + 10, 64 + 2 * 276 + 40));

        let [ev, fm, ct, sheet, blobs] = &images[..] else {
            unreachable!()
        };
        // Evidence: the error and p_self curves, the learning shading, the verdict line.
        assert!(count(ev, C_EP, 0) > 500, "no |e_p| / p_self curve");
        assert!(count(ev, C_EV, 0) > 300, "no |e_v| curve");
        assert!(
            count(ev, blend(C_COLLECT, 0.45), 2) > 5_000,
            "no learning shading"
        );
        assert!(
            count(ev, blend(C_TRAIN, 0.45), 2) > 500,
            "no training shading"
        );
        assert!(
            count(ev, C_SELF, 0) > 300,
            "no verdict line / self threshold"
        );
        // Forward model: samples and predictions.
        assert!(count(fm, C_SAMPLE, 0) > 1_000, "no training samples drawn");
        assert!(count(fm, C_G, 0) > 1_000, "no g(mu) drawn");
        // Contingency: the curve and its points.
        assert!(count(ct, C_PCONT, 0) > 1_000, "no p(contingent) drawn");
        // Frames: the snapshot pixels (scaled) and the bounding boxes.
        assert!(
            count(sheet, RGBColor(0, 128, 64), 0) > 4 * 320 * 240,
            "snapshots missing"
        );
        assert!(count(sheet, C_BBOX, 0) > 5 * 200, "bounding boxes missing");
        assert!(count(sheet, C_G_MARK, 0) > 2 * 40, "g(mu) circles missing");
        // Blobs: the last snapshot, a curve and a ring for "self" and for "other".
        assert!(
            count(blobs, RGBColor(0, 128, 64), 0) > 300 * 200,
            "no snapshot"
        );
        assert!(count(blobs, C_SELF, 0) > 400, "no self blob drawn");
        assert!(count(blobs, C_OTHER, 0) > 400, "no other blob drawn");
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    #[test]
    fn without_a_model_the_forward_model_figure_shows_only_the_samples() {
        let dir = scratch("nomodel");
        let paths =
            write_all(&synthetic(false), &dir, &Thresholds::default()).expect("plots written");
        let (_, _, fm) = decode(&paths[1]);
        assert!(count(&fm, C_SAMPLE, 0) > 1_000);
        assert_eq!(count(&fm, C_G, 0), 0, "g(mu) drawn without a model");
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    #[test]
    fn an_empty_trial_still_gives_five_figures() {
        let dir = scratch("empty");
        let mut t = synthetic(false);
        t.frames.clear();
        t.training.clear();
        t.snapshots.clear();
        t.blobs.clear();
        t.verdict = "undecided".into();
        t.time_to_decision_s = None;
        let paths = write_all(&t, &dir, &Thresholds::default()).expect("plots written");
        assert_eq!(paths.len(), 5);
        let (w, h, _) = decode(&paths[3]);
        assert_eq!((w, h), sheet_size(0));
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    #[test]
    fn a_snapshot_with_the_wrong_buffer_is_an_error() {
        let dir = scratch("badsnap");
        let mut t = synthetic(false);
        t.snapshots[2].rgb.pop();
        match write_all(&t, &dir, &Thresholds::default()) {
            Err(PlotError::Snapshot {
                index: 2,
                width: 64,
                height: 48,
                expected,
                actual,
            }) => assert_eq!((expected, actual), (9216, 9215)),
            other => panic!("expected a snapshot error, got {other:?}"),
        }
        assert!(!dir.exists(), "nothing is written for bad input");
    }

    #[test]
    fn a_file_in_the_way_is_an_io_error() {
        let dir = scratch("file");
        std::fs::write(&dir, b"not a directory").expect("scratch file");
        assert!(matches!(
            write_all(&synthetic(false), &dir, &Thresholds::default()),
            Err(PlotError::Io { .. })
        ));
        std::fs::remove_file(&dir).expect("clean up");
    }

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

    #[test]
    fn fit_averages_the_pixels_it_covers() {
        // 4x2: left half black, right half white -> 2x1 halves the size.
        let mut rgb = Vec::new();
        for _ in 0..2 {
            rgb.extend([0u8; 6]);
            rgb.extend([255u8; 6]);
        }
        let s = Snapshot {
            t: 0.0,
            width: 4,
            height: 2,
            rgb,
            bbox: None,
            s_v: None,
            g: None,
        };
        assert_eq!(fit(&s, (2, 2)), (2, 1, vec![0, 0, 0, 255, 255, 255]));
        assert_eq!(pick(10, 4), vec![0, 3, 6, 9]);
        assert_eq!(pick(3, 4), vec![0, 1, 2]);
    }
}

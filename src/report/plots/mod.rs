//! The demo's figures, as PNG files: the evidence over the trial (errors and p_self, the
//! paper's Fig. 8a), the forward model on its training set (Fig. 5a), p(contingent) over the
//! trial, and a contact sheet of camera snapshots. Drawn by `plotters` into RGB buffers and
//! encoded by `png`; text uses a DejaVu Sans subset embedded from `assets/fonts/`, so nothing
//! outside the binary (no fontconfig, no system fonts) is needed at build or run time.
//!
//! Layout: one file per figure ([`evidence`], [`forward_model`], [`contingency`], [`frames`];
//! `fig7_blobs.png` is [`super::blobs`]), and what they share: the look ([`style`]), the canvas
//! and PNG writing ([`canvas`]), titles, legends and panels ([`draw`]), time series
//! ([`time`]).

mod canvas;
mod contingency;
mod draw;
mod evidence;
mod forward_model;
mod frames;
mod style;
mod time;

pub use contingency::CONTINGENCY_SIZE;
pub use evidence::EVIDENCE_SIZE;
pub use forward_model::FORWARD_MODEL_SIZE;
pub use frames::sheet_size;

pub(crate) use canvas::{prepare, render, write_png, Area};
// Read by sweeps' tests.
#[cfg(test)]
pub(crate) use draw::tick;
pub(crate) use draw::{
    dashed_h, legend, note, panel, title, trial_line, upper, with_legend, Axes, Mark, TITLE_BAND,
};
pub(crate) use frames::fit;
pub(crate) use style::{
    blend, font, verdict_colour, C_OTHER, C_PSELF, C_SELF, C_TEXT_SOFT, C_UNDECIDED,
};
pub(crate) use time::{runs, time_chart, time_range, TimeContext};

use super::trace::{Snapshot, TrialTrace};
use actors::evidence::EvidenceConfig;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Image width and height the visual quantities are normalised by (pixels).
const IMAGE_W: f64 = 640.0;
const IMAGE_H: f64 = 480.0;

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
        ("fig6_evidence.png", EVIDENCE_SIZE, evidence::figure),
        (
            "fig4_forward_model.png",
            FORWARD_MODEL_SIZE,
            forward_model::figure,
        ),
        (
            "fig5_contingency.png",
            CONTINGENCY_SIZE,
            contingency::figure,
        ),
        (
            "frames.png",
            sheet_size(trace.snapshots.len()),
            frames::figure,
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

/// A figure: draws the trace on its canvas.
type Painter = fn(&Area<'_>, &TrialTrace, &Thresholds) -> Result<(), PlotError>;

/// Checks that every snapshot's buffer holds its rgb8 pixels.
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

#[cfg(test)]
mod tests {
    use super::style::*;
    use super::*;
    use crate::report::blobs::BLOBS_SIZE;
    use crate::report::trace::{BlobTrace, FrameRow, TracePhase, TrainingSample};
    use actors::evidence::Verdict;
    use actors::forward_model::{fit as fit_mdn, MdnConfig};

    /// A trial shaped like a mirror run: observing, collecting, training, evaluating,
    /// accumulating, decided "self".
    pub(super) fn synthetic(with_model: bool) -> TrialTrace {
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
}

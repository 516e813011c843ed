//! `frames.png`: a contact sheet of the trial's camera snapshots, each with the largest blob's
//! box, s_v and g(μ) drawn.

use super::canvas::Area;
use super::draw::{note, title, trial_line};
use super::style::{font, C_BBOX, C_G_MARK, C_SV_MARK};
use super::{PlotError, Thresholds, IMAGE_H, IMAGE_W};
use crate::report::trace::{FrameRow, Snapshot, TracePhase, TrialTrace};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

/// The contact sheet's size for `n` snapshots, pixels.
pub fn sheet_size(n: usize) -> (u32, u32) {
    let n = n.min(SHEET_MAX);
    let cols = n.clamp(1, SHEET_COLUMNS) as u32;
    let rows = n.div_ceil(SHEET_COLUMNS).max(1) as u32;
    let w = (cols * (CELL.0 + SHEET_GAP) + SHEET_GAP).max(2 * CELL.0 + 3 * SHEET_GAP);
    let h = SHEET_TITLE + rows * (SHEET_CAPTION + CELL.1 + SHEET_GAP) + SHEET_LEGEND;
    (w, h)
}

/// The snapshots side by side, each with the blob's box, s_v and g(μ) drawn.
pub(super) fn figure(
    root: &Area<'_>,
    trace: &TrialTrace,
    _th: &Thresholds,
) -> Result<(), PlotError> {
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

//! The figures' look: the embedded font and its text styles, the colours (matplotlib's
//! tab10, so the figures read like the usual Python ones) and colour blending.

use super::PlotError;
use plotters::prelude::*;
use std::sync::OnceLock;

/// DejaVu Sans, cut to Latin-1, Greek, sub/superscripts, arrows and maths operators
/// (assets/fonts/README.md says how; the licence is beside it).
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans-subset.ttf");
/// The family every text style here names; the embedded font is registered under it.
const FAMILY: &str = "sans-serif";

pub(super) const C_EP: RGBColor = RGBColor(31, 119, 180);
pub(super) const C_EV: RGBColor = RGBColor(255, 127, 14);
pub(crate) const C_PSELF: RGBColor = RGBColor(31, 119, 180);
pub(super) const C_PNORM: RGBColor = RGBColor(127, 127, 127);
pub(super) const C_PCONT: RGBColor = RGBColor(148, 103, 189);
pub(super) const C_PTIMING: RGBColor = RGBColor(44, 160, 44);
pub(super) const C_PCLASS: RGBColor = RGBColor(140, 140, 140);
pub(super) const C_SAMPLE: RGBColor = RGBColor(31, 119, 180);
pub(super) const C_G: RGBColor = RGBColor(214, 39, 40);
pub(crate) const C_SELF: RGBColor = RGBColor(44, 160, 44);
pub(crate) const C_OTHER: RGBColor = RGBColor(214, 39, 40);
pub(crate) const C_UNDECIDED: RGBColor = RGBColor(90, 90, 90);
pub(super) const C_COLLECT: RGBColor = RGBColor(255, 221, 140);
pub(super) const C_TRAIN: RGBColor = RGBColor(255, 170, 120);
pub(super) const C_GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
pub(super) const C_GRID_BOLD: RGBColor = RGBColor(210, 210, 210);
pub(crate) const C_TEXT_SOFT: RGBColor = RGBColor(90, 90, 90);
pub(super) const C_BBOX: RGBColor = RGBColor(255, 214, 0);
pub(super) const C_SV_MARK: RGBColor = RGBColor(0, 229, 255);
pub(super) const C_G_MARK: RGBColor = RGBColor(255, 0, 255);

/// Registers the embedded font with plotters once per process.
pub(super) fn register() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// Text of `size` pixels in the embedded font, black.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// `c` at opacity `a` over white.
pub(crate) fn blend(c: RGBColor, a: f64) -> RGBColor {
    let m = |v: u8| (f64::from(v) * a + 255.0 * (1.0 - a)).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// The colour of a verdict: self, other, or undecided.
pub(crate) fn verdict_colour(verdict: &str) -> RGBColor {
    match verdict {
        "self" => C_SELF,
        "other" => C_OTHER,
        _ => C_UNDECIDED,
    }
}

//! `frames.csv`: the numbers behind Fig. 6 and Fig. 5, one row per camera frame, for anyone
//! who would rather plot them with their own tools. Empty cells where a quantity does not
//! exist at that frame (no moving blob, no model yet).

use std::fmt::Write as _;
use std::path::Path;

use super::trace::FrameRow;

/// The header row.
pub const HEADER: &str =
    "t_s,phase,e_p_rad,e_v,p_self,p_norm,p_cont,p_classifier,p_timing,s_v_x,s_v_y,g_x,g_y";

fn cell(out: &mut String, v: Option<f64>) {
    out.push(',');
    if let Some(v) = v {
        let _ = write!(out, "{v}");
    }
}

/// The CSV text of `rows` (header included).
pub fn frames_csv(rows: &[FrameRow]) -> String {
    let mut out = String::with_capacity(64 * (rows.len() + 1));
    out.push_str(HEADER);
    out.push('\n');
    for r in rows {
        let _ = write!(out, "{},{}", r.t, r.phase.name());
        for v in [
            Some(r.e_p),
            r.e_v,
            Some(r.p_self),
            Some(r.p_norm),
            Some(r.p_cont),
            Some(r.p_classifier),
            r.p_timing,
        ] {
            cell(&mut out, v);
        }
        for xy in [r.s_v, r.g] {
            cell(&mut out, xy.map(|p| p[0]));
            cell(&mut out, xy.map(|p| p[1]));
        }
        out.push('\n');
    }
    out
}

/// Writes [`frames_csv`] to `path`.
pub fn write_frames(rows: &[FrameRow], path: &Path) -> std::io::Result<()> {
    std::fs::write(path, frames_csv(rows))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::trace::TracePhase;

    #[test]
    fn one_row_per_frame_with_empty_cells_for_what_is_missing() {
        let rows = [
            FrameRow {
                t: 0.0,
                phase: TracePhase::Collecting,
                e_p: 0.01,
                e_v: None,
                p_self: 0.5,
                p_norm: 0.0,
                p_cont: 0.25,
                p_classifier: 0.25,
                p_timing: None,
                s_v: Some([0.5, 0.75]),
                g: None,
            },
            FrameRow {
                t: 1.5,
                phase: TracePhase::Accumulating,
                e_p: 0.0,
                e_v: Some(0.125),
                p_self: 0.875,
                p_norm: 1.0,
                p_cont: 1.0,
                p_classifier: 1.0,
                p_timing: Some(1.0),
                s_v: None,
                g: Some([0.25, 0.5]),
            },
        ];
        let text = frames_csv(&rows);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], HEADER);
        assert_eq!(lines[1], "0,collecting,0.01,,0.5,0,0.25,0.25,,0.5,0.75,,");
        assert_eq!(
            lines[2],
            "1.5,accumulating,0,0.125,0.875,1,1,1,1,,,0.25,0.5"
        );
        for l in &lines {
            assert_eq!(l.matches(',').count(), HEADER.matches(',').count());
        }
    }
}

//! The result table: one row per (metric, payload), columns Rust, C, Rust/C, goal, met?;
//! printed as text or written as JSON.

use std::fmt::Write as _;

/// What a row must reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Rust/C at most this (lower is better: latency).
    RatioAtMost(f64),
    /// Rust/C at least this (higher is better: throughput).
    RatioAtLeast(f64),
    /// The Rust value itself at least this, in the row's unit.
    RustAtLeast(f64),
    /// Reported only.
    None,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// What is measured, with its unit, e.g. `latency median (µs)`.
    pub metric: String,
    /// Which payload, e.g. `100 B`.
    pub payload: String,
    pub rust: f64,
    pub c: f64,
    /// Rust/C: of the two values, or — for measurements repeated in rounds — the median of
    /// the per-round ratios (each round's Rust and C ran back to back). NaN when unknown.
    pub ratio: f64,
    /// Decimals to print the values with.
    pub decimals: usize,
    pub goal: Goal,
}

/// `rust / c`, or NaN when C is zero or either is not a number.
pub fn ratio(rust: f64, c: f64) -> f64 {
    if c == 0.0 || !c.is_finite() || !rust.is_finite() {
        f64::NAN
    } else {
        rust / c
    }
}

impl Row {
    /// Whether the goal is met; `None` for rows without one or without a value.
    pub fn met(&self) -> Option<bool> {
        let r = self.ratio;
        match self.goal {
            Goal::RatioAtMost(g) => (!r.is_nan()).then_some(r <= g),
            Goal::RatioAtLeast(g) => (!r.is_nan()).then_some(r >= g),
            Goal::RustAtLeast(g) => self.rust.is_finite().then_some(self.rust >= g),
            Goal::None => None,
        }
    }

    fn goal_text(&self) -> String {
        match self.goal {
            Goal::RatioAtMost(g) => format!("Rust/C <= {g:.2}"),
            Goal::RatioAtLeast(g) => format!("Rust/C >= {g:.2}"),
            Goal::RustAtLeast(g) => format!("Rust >= {g}"),
            Goal::None => "-".to_owned(),
        }
    }
}

fn value(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "-".to_owned()
    }
}

fn met_text(m: Option<bool>) -> &'static str {
    match m {
        Some(true) => "yes",
        Some(false) => "NO",
        None => "-",
    }
}

/// The rows as an aligned text table.
pub fn table(rows: &[Row]) -> String {
    let header = ["metric", "payload", "Rust", "C", "Rust/C", "goal", "met?"];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.metric.clone(),
                r.payload.clone(),
                value(r.rust, r.decimals),
                value(r.c, r.decimals),
                value(r.ratio, 2),
                r.goal_text(),
                met_text(r.met()).to_owned(),
            ]
        })
        .collect();
    // Text columns left-aligned, numbers right-aligned.
    aligned(&header, &cells, |i| matches!(i, 0 | 1 | 5 | 6))
}

/// Any table as aligned text: the header, a rule of dashes, the rows; the columns for which
/// `left` is true are left-aligned, the others right-aligned (numbers).
pub fn aligned(header: &[&str], rows: &[Vec<String>], left: impl Fn(usize) -> bool) -> String {
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (i, c) in row.iter().enumerate() {
            match width.get_mut(i) {
                Some(w) => *w = (*w).max(c.chars().count()),
                None => width.push(c.chars().count()),
            }
        }
    }
    let mut out = String::new();
    let mut line = |cols: &[String]| {
        let mut s = String::new();
        for (i, (c, &w)) in cols.iter().zip(&width).enumerate() {
            let pad = " ".repeat(w - c.chars().count());
            if left(i) {
                s.push_str(c);
                s.push_str(&pad);
            } else {
                s.push_str(&pad);
                s.push_str(c);
            }
            s.push_str("  ");
        }
        out.push_str(s.trim_end());
        out.push('\n');
    };
    line(&header.iter().map(|h| h.to_string()).collect::<Vec<_>>());
    line(&width.iter().map(|&w| "-".repeat(w)).collect::<Vec<_>>());
    for row in rows {
        line(row);
    }
    out
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn json_number(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".to_owned()
    }
}

/// The rows as a JSON document, with `settings` (name, value) as strings beside them.
pub fn json(settings: &[(&str, String)], rows: &[Row]) -> String {
    let mut out = String::from("{\n  \"settings\": {");
    for (i, (k, v)) in settings.iter().enumerate() {
        let sep = if i == 0 { "" } else { "," };
        let _ = write!(out, "{sep}\n    {}: {}", json_string(k), json_string(v));
    }
    out.push_str("\n  },\n  \"rows\": [");
    for (i, r) in rows.iter().enumerate() {
        let sep = if i == 0 { "" } else { "," };
        let met = match r.met() {
            Some(m) => m.to_string(),
            None => "null".to_owned(),
        };
        let _ = write!(
            out,
            "{sep}\n    {{\"metric\": {}, \"payload\": {}, \"rust\": {}, \"c\": {}, \
             \"ratio\": {}, \"goal\": {}, \"met\": {met}}}",
            json_string(&r.metric),
            json_string(&r.payload),
            json_number(r.rust),
            json_number(r.c),
            json_number(r.ratio),
            json_string(&r.goal_text()),
        );
    }
    out.push_str("\n  ]\n}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(rust: f64, c: f64, goal: Goal) -> Row {
        Row {
            metric: "m".into(),
            payload: "p".into(),
            rust,
            c,
            ratio: ratio(rust, c),
            decimals: 1,
            goal,
        }
    }

    #[test]
    fn goals() {
        assert_eq!(row(10.5, 10.0, Goal::RatioAtMost(1.1)).met(), Some(true));
        assert_eq!(row(11.5, 10.0, Goal::RatioAtMost(1.1)).met(), Some(false));
        assert_eq!(row(8.0, 10.0, Goal::RatioAtLeast(0.9)).met(), Some(false));
        assert_eq!(row(9.5, 10.0, Goal::RatioAtLeast(0.9)).met(), Some(true));
        assert_eq!(row(2.5, 30.0, Goal::RustAtLeast(2.0)).met(), Some(true));
        assert_eq!(row(1.0, 0.0, Goal::RatioAtLeast(0.9)).met(), None);
        assert_eq!(row(1.0, 1.0, Goal::None).met(), None);
    }

    #[test]
    fn table_aligns_and_json_escapes() {
        let mut r = row(1.0, 2.0, Goal::RatioAtMost(1.1));
        r.metric = "a \"quoted\" µs".into();
        let t = table(&[r.clone()]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(
            lines[2].contains("0.50") && lines[2].ends_with("yes"),
            "{t}"
        );
        let j = json(&[("messages", "10".into())], &[r]);
        assert!(j.contains(r#""metric": "a \"quoted\" µs""#), "{j}");
        assert!(
            j.contains(r#""ratio": 0.5"#) && j.contains(r#""met": true"#),
            "{j}"
        );
    }
}

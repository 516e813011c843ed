//! A suite's results: one record per trial, one row per condition (and split), the table as
//! text with a breakdown of every condition by reason.

use std::collections::BTreeMap;

use actors::evidence::{Reason, Verdict};
use serde::{Serialize, Serializer};

use super::suite::Split;

/// A trial's result.
#[derive(Debug, Clone, Serialize)]
pub struct TrialResult {
    pub scene_seed: u64,
    pub seed: u64,
    /// `None`: undecided.
    #[serde(serialize_with = "verdict_name")]
    pub verdict: Option<Verdict>,
    /// `None`: undecided.
    #[serde(serialize_with = "reason_name")]
    pub reason: Option<Reason>,
    pub time_to_decision_s: Option<f64>,
    pub wall_s: f64,
    pub sim_s: f64,
}

fn verdict_name<S: Serializer>(v: &Option<Verdict>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(Verdict::name_of(*v))
}

fn reason_name<S: Serializer>(r: &Option<Reason>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(reason_label(*r))
}

/// A reason's name; "undecided" for none.
pub fn reason_label(r: Option<Reason>) -> &'static str {
    r.map_or("undecided", Reason::name)
}

/// One row of the table: a condition on one split.
#[derive(Debug, Serialize)]
pub struct Row {
    pub condition: String,
    pub split: Split,
    #[serde(serialize_with = "expected_name")]
    pub expected: Verdict,
    /// The swept parameter and its value (robustness suites).
    pub parameter: Option<&'static str>,
    pub value: Option<f64>,
    pub trials: usize,
    #[serde(rename = "self")]
    pub self_: usize,
    pub other: usize,
    pub undecided: usize,
    /// Trials with the expected verdict / trials, 0..1.
    pub accuracy: f64,
    /// Over decided trials, sim seconds; null when none decided.
    pub median_time_to_decision_s: Option<f64>,
    pub p90_time_to_decision_s: Option<f64>,
    /// Wall seconds per trial, mean.
    pub mean_wall_s: f64,
    /// Trials per reason (`undecided` for those without a verdict).
    pub by_reason: BTreeMap<&'static str, usize>,
    /// Every trial, in seed order.
    pub results: Vec<TrialResult>,
}

fn expected_name<S: Serializer>(v: &Verdict, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.name())
}

/// The q-quantile (nearest rank) of sorted values.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}

impl Row {
    /// The row of `results` (sorted here by seed).
    pub fn new(
        condition: &super::suite::Condition,
        split: Split,
        mut results: Vec<TrialResult>,
    ) -> Row {
        results.sort_by_key(|t| (t.scene_seed, t.seed));
        let count = |v: Option<Verdict>| results.iter().filter(|r| r.verdict == v).count();
        let mut ttd: Vec<f64> = results
            .iter()
            .filter_map(|r| r.time_to_decision_s)
            .collect();
        ttd.sort_by(f64::total_cmp);
        let n = results.len();
        let mut by_reason = BTreeMap::new();
        for r in &results {
            *by_reason.entry(reason_label(r.reason)).or_insert(0) += 1;
        }
        Row {
            condition: condition.name.clone(),
            split,
            expected: condition.expected,
            parameter: condition.tweak.map(|t| t.parameter),
            value: condition.tweak.map(|t| t.value),
            trials: n,
            self_: count(Some(Verdict::SelfAgent)),
            other: count(Some(Verdict::Other)),
            undecided: count(None),
            accuracy: if n == 0 {
                0.0
            } else {
                count(Some(condition.expected)) as f64 / n as f64
            },
            median_time_to_decision_s: quantile(&ttd, 0.5),
            p90_time_to_decision_s: quantile(&ttd, 0.9),
            mean_wall_s: results.iter().map(|r| r.wall_s).sum::<f64>() / n.max(1) as f64,
            by_reason,
            results,
        }
    }

    /// The trials that did not end as expected.
    pub fn failures(&self) -> impl Iterator<Item = &TrialResult> {
        self.results
            .iter()
            .filter(move |r| r.verdict != Some(self.expected))
    }
}

/// The table as text: a line per row, then each row's trials by reason.
pub fn table(rows: &[Row]) -> String {
    let secs = |v: Option<f64>| v.map_or("-".to_owned(), |s| format!("{s:.1}"));
    let name = |r: &Row| match (r.parameter, r.value) {
        (Some(p), Some(v)) => format!("{} {p} {v}", r.condition),
        _ => r.condition.clone(),
    };
    let width = rows.iter().map(|r| name(r).len()).max().unwrap_or(0).max(9);
    let mut out = format!(
        "{:<width$} {:>8} {:>5} {:>6} {:>6} {:>6} {:>9} {:>9} {:>9} {:>8}\n",
        "condition",
        "expected",
        "split",
        "trials",
        "self",
        "other",
        "undecided",
        "accuracy",
        "median s",
        "p90 s"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<width$} {:>8} {:>5} {:>6} {:>6} {:>6} {:>9} {:>8.1}% {:>9} {:>8}\n",
            name(r),
            r.expected.name(),
            r.split.name(),
            r.trials,
            r.self_,
            r.other,
            r.undecided,
            100.0 * r.accuracy,
            secs(r.median_time_to_decision_s),
            secs(r.p90_time_to_decision_s)
        ));
    }
    out.push_str("\nby reason (outcome: 1 nothing contingent, 2 the model does not predict, 3 the evidence):\n");
    for r in rows {
        let reasons: Vec<String> = r
            .by_reason
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        out.push_str(&format!(
            "{:<width$} {:>5}  {}\n",
            name(r),
            r.split.name(),
            reasons.join(", ")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::suite::paper;
    use super::*;

    #[test]
    fn rows_count_rank_and_break_down_by_reason() {
        let c = &paper(true, Some(4))[0];
        let r = |verdict, reason, t| TrialResult {
            scene_seed: 1,
            seed: 1,
            verdict,
            reason,
            time_to_decision_s: t,
            wall_s: 1.0,
            sim_s: 10.0,
        };
        let results = vec![
            r(
                Some(Verdict::SelfAgent),
                Some(Reason::EvidenceHigh),
                Some(10.0),
            ),
            r(
                Some(Verdict::SelfAgent),
                Some(Reason::EvidenceHigh),
                Some(12.0),
            ),
            r(Some(Verdict::Other), Some(Reason::FitErrorHigh), Some(20.0)),
            r(None, None, None),
        ];
        let row = Row::new(c, Split::Test, results);
        assert_eq!((row.self_, row.other, row.undecided), (2, 1, 1));
        assert_eq!(row.accuracy, 0.5);
        assert_eq!(row.median_time_to_decision_s, Some(12.0));
        assert_eq!(row.p90_time_to_decision_s, Some(20.0));
        assert_eq!(row.failures().count(), 2);
        assert_eq!(
            row.by_reason
                .iter()
                .map(|(k, v)| (*k, *v))
                .collect::<Vec<_>>(),
            [
                ("evidence_high", 2),
                ("fit_error_high", 1),
                ("undecided", 1)
            ]
        );
        let json = serde_json::to_value(&row).unwrap();
        for key in [
            "condition",
            "split",
            "trials",
            "self",
            "other",
            "undecided",
            "accuracy",
            "by_reason",
        ] {
            assert!(json.get(key).is_some(), "{key} in {json}");
        }
        assert_eq!(json["results"][2]["reason"], "fit_error_high");
        assert_eq!(json["results"][3]["verdict"], "undecided");
        let text = table(&[row]);
        assert!(
            text.contains("evidence_high 2, fit_error_high 1, undecided 1"),
            "{text}"
        );
    }
}

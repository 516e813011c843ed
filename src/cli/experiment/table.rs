//! A suite's results: one record per trial, one row per condition (and split), the table as
//! text with a breakdown of every condition by reason.

use std::collections::BTreeMap;

use actors::evidence::{Reason, Verdict};
use serde::{Deserialize, Serialize, Serializer};

use super::suite::Split;
use crate::report::truth::BlobTruth;

/// Which blob a trial with two agents in view held "self" at its end (its verdict and the
/// tail after it), by the simulator's truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SelfBlob {
    /// My hand or its reflection.
    Mine,
    /// Another agent's.
    NotMine,
    /// A blob the truth says nothing of (never seen in a frame the simulator described).
    Unknown,
    /// No blob held "self".
    None,
}

impl SelfBlob {
    /// `SELF_EVIDENCE.self_blob` (0: none) against `truth`.
    pub fn of(self_blob: i32, truth: &BlobTruth) -> SelfBlob {
        if self_blob == 0 {
            return SelfBlob::None;
        }
        match truth.is_mine(self_blob) {
            Some(true) => SelfBlob::Mine,
            Some(false) => SelfBlob::NotMine,
            None => SelfBlob::Unknown,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SelfBlob::Mine => "mine",
            SelfBlob::NotMine => "not_mine",
            SelfBlob::Unknown => "unknown",
            SelfBlob::None => "none",
        }
    }
}

/// A trial's result. As JSON, `verdict` and `reason` are names ("undecided" for none, "error"
/// for a trial that did not run) and `error` says why it did not (null when it ran); read
/// back (`selfother experiment merge`) it is the same result.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(into = "TrialJson<&'static str>", try_from = "TrialJson<String>")]
pub struct TrialResult {
    pub scene_seed: u64,
    pub seed: u64,
    /// `None`: undecided (or not run).
    pub verdict: Option<Verdict>,
    /// `None`: undecided (or not run).
    pub reason: Option<Reason>,
    pub time_to_decision_s: Option<f64>,
    pub wall_s: f64,
    pub sim_s: f64,
    /// The last `SELF_EVIDENCE`'s p_self and the contingent samples collected (`None`: no
    /// evidence came), to see how close a trial came to the other verdict.
    pub p_self: Option<f64>,
    pub samples: Option<i32>,
    /// Two agents in view ([`super::suite::Condition::names_blob`]): the blob held "self";
    /// `None` for every other condition.
    pub self_blob: Option<SelfBlob>,
    /// Why the trial did not run (the scene could not be built: no mirror placement keeps
    /// the arm visible, a parameter out of range; the pipeline failed); `None`: it ran.
    pub error: Option<String>,
}

impl TrialResult {
    /// The verdict's name, "undecided", or "error" when the trial did not run.
    pub fn verdict_name(&self) -> &'static str {
        if self.error.is_some() {
            "error"
        } else {
            Verdict::name_of(self.verdict)
        }
    }
}

/// How a [`TrialResult`] is written (`S`: `&'static str`) and read (`String`).
#[derive(Serialize, Deserialize)]
struct TrialJson<S> {
    scene_seed: u64,
    seed: u64,
    verdict: S,
    reason: S,
    time_to_decision_s: Option<f64>,
    wall_s: f64,
    sim_s: f64,
    p_self: Option<f64>,
    samples: Option<i32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    self_blob: Option<SelfBlob>,
    error: Option<String>,
}

/// `$to { verdict, reason, every other field of the trial `$t` }`: what [`TrialResult`] and
/// [`TrialJson`] share, listed once.
macro_rules! with_labels {
    ($to:ident, $t:ident, $verdict:expr, $reason:expr) => {
        $to {
            verdict: $verdict,
            reason: $reason,
            scene_seed: $t.scene_seed,
            seed: $t.seed,
            time_to_decision_s: $t.time_to_decision_s,
            wall_s: $t.wall_s,
            sim_s: $t.sim_s,
            p_self: $t.p_self,
            samples: $t.samples,
            self_blob: $t.self_blob,
            error: $t.error,
        }
    };
}

impl From<TrialResult> for TrialJson<&'static str> {
    fn from(t: TrialResult) -> Self {
        let verdict = t.verdict_name();
        let reason = if t.error.is_some() {
            "error"
        } else {
            reason_label(t.reason)
        };
        with_labels!(TrialJson, t, verdict, reason)
    }
}

impl TryFrom<TrialJson<String>> for TrialResult {
    type Error = String;

    fn try_from(t: TrialJson<String>) -> Result<Self, String> {
        let verdict = match t.verdict.as_str() {
            "undecided" | "error" => None,
            name => Some(
                [Verdict::SelfAgent, Verdict::Other]
                    .into_iter()
                    .find(|v| v.name() == name)
                    .ok_or_else(|| format!("no verdict is called {name:?}"))?,
            ),
        };
        let reason = match t.reason.as_str() {
            "undecided" | "error" => None,
            name => Some(
                Reason::ALL
                    .into_iter()
                    .find(|r| r.name() == name)
                    .ok_or_else(|| format!("no reason is called {name:?}"))?,
            ),
        };
        if (t.verdict == "error") != t.error.is_some() {
            return Err(format!(
                "verdict {:?} with error {:?}: a trial that did not run has both",
                t.verdict, t.error
            ));
        }
        Ok(with_labels!(TrialResult, t, verdict, reason))
    }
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
    /// The scene the condition runs.
    pub scene: &'static str,
    /// The swept parameter and its value (robustness suites).
    pub parameter: Option<&'static str>,
    pub value: Option<f64>,
    pub trials: usize,
    #[serde(rename = "self")]
    pub self_: usize,
    pub other: usize,
    pub undecided: usize,
    /// Trials that did not run (their `error` says why).
    pub errors: usize,
    /// Trials with the expected verdict / trials that ran, 0..1; null when none ran.
    pub accuracy: Option<f64>,
    /// Over decided trials, sim seconds; null when none decided.
    pub median_time_to_decision_s: Option<f64>,
    pub p90_time_to_decision_s: Option<f64>,
    /// Wall seconds per trial, mean.
    pub mean_wall_s: f64,
    /// Trials per reason (`undecided` for those without a verdict).
    pub by_reason: BTreeMap<&'static str, usize>,
    /// Two agents in view: trials by the blob held "self" (empty for other conditions).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub by_self_blob: BTreeMap<&'static str, usize>,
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
        let count = |v: Option<Verdict>| {
            results
                .iter()
                .filter(|r| r.verdict == v && r.error.is_none())
                .count()
        };
        let errors = results.iter().filter(|r| r.error.is_some()).count();
        let mut ttd: Vec<f64> = results
            .iter()
            .filter_map(|r| r.time_to_decision_s)
            .collect();
        ttd.sort_by(f64::total_cmp);
        let n = results.len();
        let mut by_reason = BTreeMap::new();
        for r in &results {
            let reason = match r.error {
                Some(_) => "error",
                None => reason_label(r.reason),
            };
            *by_reason.entry(reason).or_insert(0) += 1;
        }
        let mut by_self_blob = BTreeMap::new();
        for b in results.iter().filter_map(|r| r.self_blob) {
            *by_self_blob.entry(b.name()).or_insert(0) += 1;
        }
        let ran = n - errors;
        Row {
            condition: condition.name.clone(),
            split,
            expected: condition.expected,
            scene: condition.scene.name(),
            parameter: condition.tweak.map(|t| t.parameter),
            value: condition.tweak.map(|t| t.value),
            trials: n,
            self_: count(Some(Verdict::SelfAgent)),
            other: count(Some(Verdict::Other)),
            undecided: count(None),
            errors,
            accuracy: (ran > 0).then(|| count(Some(condition.expected)) as f64 / ran as f64),
            median_time_to_decision_s: quantile(&ttd, 0.5),
            p90_time_to_decision_s: quantile(&ttd, 0.9),
            mean_wall_s: results.iter().map(|r| r.wall_s).sum::<f64>() / n.max(1) as f64,
            by_reason,
            by_self_blob,
            results,
        }
    }

    /// The trials that ran and did not end as expected.
    pub fn failures(&self) -> impl Iterator<Item = &TrialResult> {
        self.results
            .iter()
            .filter(move |r| r.error.is_none() && r.verdict != Some(self.expected))
    }

    /// The trials that did not run.
    pub fn errors(&self) -> impl Iterator<Item = &TrialResult> {
        self.results.iter().filter(|r| r.error.is_some())
    }

    /// The fraction of the trials that ran ending "self"; `None` when none ran.
    pub fn p_self(&self) -> Option<f64> {
        let ran = self.trials - self.errors;
        (ran > 0).then(|| self.self_ as f64 / ran as f64)
    }

    /// The condition's name, with the swept parameter's value ("delay delay_ms=100").
    pub fn label(&self) -> String {
        match (self.parameter, self.value) {
            (Some(p), Some(v)) => format!("{} {p}={v}", self.condition),
            _ => self.condition.clone(),
        }
    }
}

/// The table as text: a line per row, then each row's trials by reason. An `errors` column
/// (trials that did not run) is shown when some row has any.
pub fn table(rows: &[Row]) -> String {
    let secs = |v: Option<f64>| v.map_or("-".to_owned(), |s| format!("{s:.1}"));
    let name = Row::label;
    let width = rows.iter().map(|r| name(r).len()).max().unwrap_or(0).max(9);
    let with_errors = rows.iter().any(|r| r.errors > 0);
    let errors = |v: String| {
        if with_errors {
            format!(" {v:>6}")
        } else {
            String::new()
        }
    };
    let mut out = format!(
        "{:<width$} {:>8} {:>5} {:>6} {:>6} {:>6} {:>9}{} {:>9} {:>9} {:>8}\n",
        "condition",
        "expected",
        "split",
        "trials",
        "self",
        "other",
        "undecided",
        errors("errors".into()),
        "accuracy",
        "median s",
        "p90 s"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<width$} {:>8} {:>5} {:>6} {:>6} {:>6} {:>9}{} {:>9} {:>9} {:>8}\n",
            name(r),
            r.expected.name(),
            r.split.name(),
            r.trials,
            r.self_,
            r.other,
            r.undecided,
            errors(r.errors.to_string()),
            r.accuracy
                .map_or("-".to_owned(), |a| format!("{:.1}%", 100.0 * a)),
            secs(r.median_time_to_decision_s),
            secs(r.p90_time_to_decision_s)
        ));
    }
    breakdown(
        &mut out,
        "by reason (outcome: 1 nothing contingent, 2 the model does not predict, 3 the evidence)",
        rows,
        width,
        |r| &r.by_reason,
    );
    breakdown(
        &mut out,
        "the blob held \"self\" (two agents in view; mine: my reflection's, by the simulator)",
        rows,
        width,
        |r| &r.by_self_blob,
    );
    out
}

/// Under `title`, a line per row with counts (`key n, …`); nothing when no row has any.
fn breakdown(
    out: &mut String,
    title: &str,
    rows: &[Row],
    width: usize,
    counts: impl Fn(&Row) -> &BTreeMap<&'static str, usize>,
) {
    let rows: Vec<&Row> = rows.iter().filter(|r| !counts(r).is_empty()).collect();
    if rows.is_empty() {
        return;
    }
    out.push_str(&format!("\n{title}:\n"));
    for r in rows {
        let counts: Vec<String> = counts(r).iter().map(|(k, n)| format!("{k} {n}")).collect();
        out.push_str(&format!(
            "{:<width$} {:>5}  {}\n",
            r.label(),
            r.split.name(),
            counts.join(", ")
        ));
    }
}

#[cfg(test)]
pub(crate) mod tests {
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
            p_self: None,
            samples: None,
            self_blob: None,
            error: None,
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
        assert_eq!(row.accuracy, Some(0.5));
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
        assert!(
            !text.contains("errors"),
            "no errors column without errors: {text}"
        );
    }

    /// A trial that ran, ending `verdict`, and one that did not.
    pub(crate) fn ran(verdict: Option<Verdict>, t: Option<f64>) -> TrialResult {
        TrialResult {
            scene_seed: 1,
            seed: 1,
            verdict,
            reason: verdict.map(|_| Reason::EvidenceHigh),
            time_to_decision_s: t,
            wall_s: 1.0,
            sim_s: 10.0,
            p_self: None,
            samples: None,
            self_blob: None,
            error: None,
        }
    }

    #[test]
    fn a_trial_read_back_is_the_trial_written() {
        let trials = [
            TrialResult {
                p_self: Some(0.8526459750205304),
                samples: Some(412),
                ..ran(Some(Verdict::SelfAgent), Some(26.366666666666667))
            },
            ran(Some(Verdict::Other), Some(20.0)),
            ran(None, None),
            failed("no mirror placement"),
            TrialResult {
                self_blob: Some(SelfBlob::NotMine),
                ..ran(Some(Verdict::SelfAgent), Some(0.1 + 0.2))
            },
        ];
        for t in trials {
            let json = serde_json::to_string(&t).unwrap();
            let back: TrialResult = serde_json::from_str(&json).unwrap();
            assert_eq!(serde_json::to_string(&back).unwrap(), json);
            assert_eq!(
                (back.verdict, back.reason, back.time_to_decision_s),
                (t.verdict, t.reason, t.time_to_decision_s)
            );
        }
        let read =
            |text: &str| serde_json::from_str::<TrialResult>(text).map_err(|e| e.to_string());
        let json = serde_json::to_string(&ran(None, None)).unwrap();
        let bad_reason = json.replace("\"reason\":\"undecided\"", "\"reason\":\"luck\"");
        assert!(read(&bad_reason)
            .unwrap_err()
            .contains("no reason is called \"luck\""));
        let no_error = json.replace("\"verdict\":\"undecided\"", "\"verdict\":\"error\"");
        assert!(read(&no_error)
            .unwrap_err()
            .contains("a trial that did not run has both"));
    }

    pub(crate) fn failed(why: &str) -> TrialResult {
        TrialResult {
            error: Some(why.to_owned()),
            ..ran(None, None)
        }
    }

    #[test]
    fn two_agent_trials_count_the_blob_they_held_self() {
        use crate::report::truth::tests::{tracks, truth};
        let mut blobs = BlobTruth::default();
        blobs.sim_truth(&truth(0, [320.0, 240.0], true));
        blobs.contingency(&tracks(0, &[(1, [0.5, 0.5]), (2, [0.1, 0.9])]));
        let of = |id| SelfBlob::of(id, &blobs);
        assert_eq!(
            [of(0), of(1), of(2), of(3)],
            [
                SelfBlob::None,
                SelfBlob::Mine,
                SelfBlob::NotMine,
                SelfBlob::Unknown
            ]
        );
        let c = paper(true, None).pop().unwrap();
        assert!(c.names_blob && c.name == "mirror+human", "{c:?}");
        let named = |b| TrialResult {
            self_blob: Some(b),
            ..ran(Some(Verdict::SelfAgent), Some(20.0))
        };
        let row = Row::new(
            &c,
            Split::Test,
            vec![
                named(SelfBlob::Mine),
                named(SelfBlob::Mine),
                named(SelfBlob::None),
            ],
        );
        assert_eq!(
            row.by_self_blob
                .iter()
                .map(|(k, v)| (*k, *v))
                .collect::<Vec<_>>(),
            [("mine", 2), ("none", 1)]
        );
        let json = serde_json::to_value(&row).unwrap();
        assert_eq!(json["results"][0]["self_blob"], "mine");
        assert_eq!(json["by_self_blob"]["none"], 1);
        let plain = Row::new(&paper(true, None)[0], Split::Test, vec![ran(None, None)]);
        let plain_json = serde_json::to_value(&plain).unwrap();
        assert!(plain_json.get("by_self_blob").is_none(), "{plain_json}");
        assert!(plain_json["results"][0].get("self_blob").is_none());
        let text = table(&[plain, row]);
        assert!(text.contains("the blob held \"self\""), "{text}");
        assert!(text.contains("mine 2, none 1"), "{text}");
    }

    #[test]
    fn trials_that_did_not_run_are_errors_not_undecided() {
        let c = &paper(true, Some(3))[0];
        let row = Row::new(
            c,
            Split::Dev,
            vec![
                ran(Some(Verdict::SelfAgent), Some(5.0)),
                failed("no mirror placement"),
                ran(None, None),
            ],
        );
        assert_eq!((row.trials, row.errors, row.undecided), (3, 1, 1));
        assert_eq!(row.accuracy, Some(0.5), "over the trials that ran");
        assert_eq!(row.p_self(), Some(0.5));
        assert_eq!(row.failures().count(), 1);
        assert_eq!(row.errors().count(), 1);
        assert_eq!(row.by_reason["error"], 1);
        let json = serde_json::to_value(&row).unwrap();
        assert_eq!(json["errors"], 1);
        assert_eq!(json["scene"], "mirror");
        assert_eq!(json["results"][0]["verdict"], "self");
        assert_eq!(json["results"][0]["error"], serde_json::Value::Null);
        let errored = &json["results"][1];
        assert_eq!(
            (&errored["verdict"], &errored["reason"], &errored["error"]),
            (
                &"error".into(),
                &"error".into(),
                &"no mirror placement".into()
            )
        );
        let none = Row::new(c, Split::Dev, vec![failed("x"), failed("y")]);
        assert_eq!((none.accuracy, none.p_self()), (None, None));
        let text = table(&[row, none]);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].contains(" errors "), "{text}");
        assert!(
            lines[2].contains(" 2 ") && lines[2].contains(" - "),
            "{text}"
        );
    }
}

//! `selfother bench pipeline --trials 1` runs a lock-step trial of each scene and prints a row
//! each (their verdicts, and every column the goals are read from) and the paper suite's
//! estimate. Speeds are reported, not asserted: these machines are shared and noisy.

mod support;

#[test]
fn a_row_per_scene_with_every_goal_column_and_the_suite_estimate() {
    let out = support::run_selfother(&["bench", "pipeline", "--trials", "1", "--log", "warn"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for goal in [
        "x real time (goal ≥ 30)",
        "bus % of wall (goal < 5)",
        "(goal ≤ 64)",
    ] {
        assert!(
            text.lines().next().unwrap_or("").contains(goal),
            "{goal}:\n{text}"
        );
    }
    for (scene, verdict) in [("mirror", "self"), ("robot", "other"), ("human", "other")] {
        let row = text
            .lines()
            .find(|l| l.starts_with(&format!("| {scene} seed 1 |")))
            .unwrap_or_else(|| panic!("no {scene} row:\n{text}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], verdict, "{row}");
        // sim s, wall s, x real time, frames/s, CPU s, bus %: numbers, positive but the bus's.
        for (k, cell) in cells[3..9].iter().enumerate() {
            let v: f64 = cell.trim_end_matches('x').parse().unwrap_or(f64::NAN);
            assert!(
                v > 0.0 || (k == 5 && v >= 0.0),
                "column {}: {cell:?} in {row}",
                k + 3
            );
        }
    }
    assert!(
        text.contains("paper suite (340 trials) estimated") && text.contains("(goal ≤ 3 min"),
        "{text}"
    );
}

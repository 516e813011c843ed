//! `selfother demo`, the README's first command, as a newcomer runs it: the mirror ends "self"
//! by outcome 3, and the figures, `summary.json` and `frames.csv` are written.

use std::process::Command;

#[test]
fn the_demo_recognises_itself_in_the_mirror_and_writes_its_report() {
    let out_dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("demo_cli");
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args(["demo", "--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.starts_with("verdict: self after "), "{stdout}");

    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scene"], "mirror");
    assert_eq!(summary["seed"], 1);
    assert_eq!(summary["verdict"], "self");
    assert!(summary["reason"].as_str().unwrap().starts_with("outcome 3"));
    let t = summary["time_to_decision_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 60.0, "{t}");

    for png in [
        "fig6_evidence",
        "fig4_forward_model",
        "fig5_contingency",
        "frames",
    ] {
        let bytes = std::fs::read(out_dir.join(format!("{png}.png"))).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{png}");
        assert!(bytes.len() > 10_000, "{png}: {} bytes", bytes.len());
    }

    let csv = std::fs::read_to_string(out_dir.join("frames.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("t_s,phase,"), "{}", rows[0]);
    let frames = summary["frames"].as_u64().unwrap();
    assert!(
        (rows.len() as u64 - 1).abs_diff(frames) <= 2,
        "{} rows for {frames} frames",
        rows.len() - 1
    );
    assert!(rows.iter().any(|r| r.contains(",accumulating,")));
}

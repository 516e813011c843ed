//! `selfother experiment --suite robustness`, cut down to one sweep, one trial per value and a
//! few sim seconds, with a frame of camera latency: the table names every value, the JSON has
//! every row with its trials and the latency in its run record, and the sweep's figure is
//! written.

mod support;

use support::run_selfother as selfother;

#[test]
fn one_sweep_writes_its_table_json_and_figure() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("experiment_cli");
    let _ = std::fs::remove_dir_all(&dir);
    let json = dir.join("robustness.json");
    let plots = dir.join("figures");
    std::fs::create_dir_all(&dir).unwrap();
    let out = selfother(&[
        "experiment",
        "--suite",
        "robustness",
        "--sweep",
        "frame-drop",
        "--trials",
        "1",
        "--max-duration",
        "1.5",
        "--jobs",
        "1",
        "--split",
        "dev",
        "--json",
        json.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
        "--camera-latency",
        "1",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for value in ["0", "0.1", "0.25", "0.5"] {
        assert!(
            stdout.contains(&format!("frame-drop p_drop={value} ")),
            "{stdout}"
        );
    }

    let run: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(run["run"]["suite"], "robustness");
    assert_eq!(run["run"]["sweeps"], serde_json::json!(["frame-drop"]));
    assert_eq!(run["run"]["shard"], "1/1");
    assert_eq!(run["run"]["camera_latency_frames"], 1);
    let rows = run["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for (row, value) in rows.iter().zip([0.0, 0.1, 0.25, 0.5]) {
        assert_eq!(row["condition"], "frame-drop");
        assert_eq!(row["scene"], "mirror");
        assert_eq!(row["parameter"], "p_drop");
        assert_eq!(row["value"], value);
        assert_eq!(row["split"], "dev");
        assert_eq!(row["trials"], 1);
        assert_eq!(row["errors"], 0);
        let trial = &row["results"][0];
        assert_eq!(trial["error"], serde_json::Value::Null);
        assert!(trial["sim_s"].as_f64().unwrap() > 1.0, "{trial}");
        let p_self = trial["p_self"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p_self), "{trial}");
        assert!(trial["samples"].as_i64().is_some(), "{trial}");
    }

    let png = std::fs::read(plots.join("sweep_frame-drop.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    assert!(png.len() > 20_000, "{} bytes", png.len());
}

#[test]
fn sweeps_belong_to_the_robustness_suite() {
    let out = selfother(&["experiment", "--suite", "smoke", "--sweep", "delay"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--suite robustness"), "{stderr}");
    let out = selfother(&["experiment", "--suite", "robustness", "--sweep", "nope"]);
    assert!(!out.status.success());
}

#[test]
fn camera_latency_is_at_most_30_frames() {
    for args in [
        &["experiment", "--suite", "smoke", "--camera-latency", "31"][..],
        &["bench", "pipeline", "--camera-latency", "31"],
    ] {
        let out = selfother(args);
        assert!(!out.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("--camera-latency") && stderr.contains("0..=30"),
            "{args:?}: {stderr}"
        );
    }
}

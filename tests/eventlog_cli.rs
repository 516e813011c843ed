//! The event-log subcommands (`log-info`, `replay`, `record`) as a user runs them, on logs
//! written with the `eventlog` crate. Runs without liblcm: the bus is `inproc`.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use eventlog::{Item, LogReader, LogWriter};
use lcmtypes::selfother::{Contingency, JointState};
use lcmtypes::Message;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_selfother");
const T0: u64 = 1_700_000_000_000_000;

fn temp_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("eventlog_cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn selfother(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env("SELFOTHER_LOG", "warn")
        .output()
        .expect("running selfother")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn joint_state(i: usize) -> Vec<u8> {
    JointState {
        num_joints: 2,
        name: vec!["a".into(), format!("j{i}")],
        position: vec![0.1, i as f64],
        velocity: vec![0.0, 0.5],
        effort: vec![1.0, 2.0],
        ..Default::default()
    }
    .encode()
    .unwrap()
}

/// A log of 10 JointState at 100 Hz on `JOINT_STATE`, and on `MIXED` a Contingency, a
/// Contingency cut short (a decode error), an unknown fingerprint and a 3-byte payload.
/// Returns the bytes and the offset of each event.
fn mixed_log() -> (Vec<u8>, Vec<u64>) {
    let mut w = LogWriter::new(Vec::new());
    let mut offsets = Vec::new();
    let contingency = Contingency {
        p_contingent: 0.75,
        ..Default::default()
    }
    .encode()
    .unwrap();
    let mut unknown = 0x0123_4567_89ab_cdefu64.to_be_bytes().to_vec();
    unknown.extend_from_slice(b"whatever");
    for i in 0..10 {
        offsets.push(w.bytes_written());
        w.write(T0 + i as u64 * 10_000, "JOINT_STATE", &joint_state(i))
            .unwrap();
    }
    for (i, data) in [
        contingency.clone(),
        contingency[..contingency.len() - 3].to_vec(),
        unknown,
        vec![1, 2, 3],
    ]
    .iter()
    .enumerate()
    {
        offsets.push(w.bytes_written());
        w.write(T0 + 5_000 + i as u64 * 20_000, "MIXED", data)
            .unwrap();
    }
    offsets.push(w.bytes_written());
    (w.into_inner().unwrap(), offsets)
}

/// `mixed_log` with 9 garbage bytes before event 3 and the last event cut in half.
/// Returns the bytes, the garbage offset and the offset of the cut event.
fn damaged_log() -> (Vec<u8>, u64, u64) {
    let (bytes, offsets) = mixed_log();
    let at = offsets[3] as usize;
    let mut damaged = bytes[..at].to_vec();
    damaged.extend_from_slice(b"\x00garbage\xff");
    damaged.extend_from_slice(&bytes[at..]);
    let last = offsets[offsets.len() - 2] + 9;
    let end = offsets[offsets.len() - 1] + 9;
    damaged.truncate(((last + end) / 2) as usize);
    (damaged, at as u64, last)
}

fn channel<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["channel"] == name)
        .unwrap_or_else(|| panic!("no channel {name} in {report}"))
}

#[test]
fn log_info_json_counts_channels_types_rates_and_errors() {
    let (bytes, _) = mixed_log();
    let path = temp_path("mixed.lcm");
    std::fs::write(&path, &bytes).unwrap();
    let out = selfother(&["log-info", "--json", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();

    assert_eq!(report["file_bytes"], bytes.len() as u64);
    assert_eq!(report["events"], 14);
    assert_eq!(report["first_timestamp_us"], T0);
    assert_eq!(report["last_timestamp_us"], T0 + 90_000);
    assert_eq!(report["duration_s"], 0.09);
    assert_eq!(report["skipped"].as_array().unwrap().len(), 0);
    assert!(report["truncated"].is_null());

    let joints = channel(&report, "JOINT_STATE");
    assert_eq!(joints["events"], 10);
    let joint_bytes: usize = (0..10).map(|i| joint_state(i).len()).sum();
    assert_eq!(joints["bytes"], joint_bytes as u64);
    let rate = joints["rate_hz"].as_f64().unwrap();
    assert!((rate - 100.0).abs() < 1e-9, "{rate}");
    assert_eq!(joints["decode_errors"], 0);
    assert_eq!(joints["types"][0]["name"], JointState::TYPE_NAME);
    assert_eq!(
        joints["types"][0]["fingerprint"],
        format!("0x{:016x}", JointState::FINGERPRINT)
    );

    let mixed = channel(&report, "MIXED");
    assert_eq!(mixed["events"], 4);
    assert_eq!(mixed["decode_errors"], 1);
    assert!(mixed["first_decode_error"].as_str().is_some());
    let types = mixed["types"].as_array().unwrap();
    let by_name = |n: &str| types.iter().find(|t| t["name"] == n).cloned();
    let c = by_name(Contingency::TYPE_NAME).expect("contingency type");
    assert_eq!(
        (c["events"].as_u64(), c["decode_errors"].as_u64()),
        (Some(2), Some(1))
    );
    let u = by_name("unknown 0x0123456789abcdef").expect("unknown type");
    assert_eq!(
        (u["known"].as_bool(), u["events"].as_u64()),
        (Some(false), Some(1))
    );
    let short = by_name("no fingerprint").expect("short payload");
    assert!(short["fingerprint"].is_null());
}

#[test]
fn log_info_reports_damage_in_json_and_table() {
    let (bytes, garbage_at, cut_at) = damaged_log();
    let path = temp_path("damaged-info.lcm");
    std::fs::write(&path, &bytes).unwrap();
    let file = path.to_str().unwrap();

    let out = selfother(&["log-info", "--json", file]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["events"], 13);
    let skipped = report["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 1, "{report}");
    assert_eq!(skipped[0]["offset"], garbage_at);
    assert_eq!(skipped[0]["len"], 9);
    assert_eq!(report["truncated"]["offset"], cut_at);

    let out = selfother(&["log-info", file]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "JOINT_STATE",
        "MIXED",
        JointState::TYPE_NAME,
        "unknown 0x0123456789abcdef",
        "100.00",
        &format!("offset {garbage_at}: 9 bytes"),
        &format!("truncated final event at offset {cut_at}"),
    ] {
        assert!(table.contains(needle), "{needle:?} missing from\n{table}");
    }
}

#[test]
fn replay_of_a_damaged_log_warns_with_offsets_and_succeeds() {
    let (bytes, garbage_at, cut_at) = damaged_log();
    let path = temp_path("damaged-replay.lcm");
    std::fs::write(&path, &bytes).unwrap();
    let out = selfother(&[
        "replay",
        path.to_str().unwrap(),
        "--bus",
        "inproc",
        "--speed",
        "50",
    ]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!(
            "skipped 9 bytes at offset {garbage_at} (no sync word)"
        )),
        "{err}"
    );
    assert!(
        err.contains(&format!("truncated final event at offset {cut_at}")),
        "{err}"
    );
    assert!(err.contains("replayed 13 events"), "{err}");
    assert!(err.contains("1 skipped ranges (9 bytes)"), "{err}");
}

#[test]
fn replay_filters_channels() {
    let (bytes, _) = mixed_log();
    let path = temp_path("filter.lcm");
    std::fs::write(&path, &bytes).unwrap();
    let out = selfother(&[
        "replay",
        path.to_str().unwrap(),
        "--bus",
        "inproc",
        "--fast",
        "--channel",
        "MIX.*",
    ]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("replayed 4 events"), "{err}");
    assert!(err.contains("10 events filtered out"), "{err}");
    assert!(err.contains("0 skipped ranges"), "{err}");
}

#[test]
fn replay_refuses_bad_arguments_and_missing_files() {
    let missing = temp_path("missing.lcm");
    let out = selfother(&["replay", missing.to_str().unwrap(), "--bus", "inproc"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("missing.lcm"), "{}", stderr(&out));

    let (bytes, _) = mixed_log();
    let path = temp_path("args.lcm");
    std::fs::write(&path, &bytes).unwrap();
    let file = path.to_str().unwrap();
    let out = selfother(&["replay", file, "--bus", "inproc", "--speed", "0"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("--speed"), "{}", stderr(&out));
    let out = selfother(&["replay", file, "--speed", "2", "--fast"]);
    assert!(!out.status.success(), "--speed and --fast together");
    let out = selfother(&["replay", file, "--bus", "tcp://nowhere"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("tcp://nowhere"), "{}", stderr(&out));
}

#[cfg(not(feature = "lcm"))]
#[test]
fn udpm_without_the_lcm_feature_explains_itself() {
    let (bytes, _) = mixed_log();
    let path = temp_path("notbuilt.lcm");
    std::fs::write(&path, &bytes).unwrap();
    let out = selfother(&["replay", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("udpm://239.255.76.67:7667?ttl=0"), "{err}");
    assert!(err.contains("--features lcm"), "{err}");
}

fn read_log(path: &Path) -> Vec<Item> {
    LogReader::open(path)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

#[test]
fn record_stops_after_its_duration_with_an_empty_log() {
    let path = temp_path("record-duration.lcm");
    let out = selfother(&[
        "record",
        "--bus",
        "inproc",
        "-o",
        path.to_str().unwrap(),
        "--duration",
        "0.2",
    ]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("recorded 0 events (0 bytes)"), "{err}");
    assert!(read_log(&path).is_empty());
}

#[test]
fn record_stops_on_sigint_and_flushes() {
    let path = temp_path("record-sigint.lcm");
    let mut child = Command::new(BIN)
        .args(["record", "--bus", "inproc", "-o", path.to_str().unwrap()])
        .env("SELFOTHER_LOG", "warn")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(line.starts_with("recording inproc"), "{line}");
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    assert!(status.success(), "{rest}");
    assert!(rest.contains("recorded 0 events"), "{rest}");
    assert!(path.exists());
}

#[test]
fn record_refuses_a_bad_pattern_and_duration() {
    let path = temp_path("record-bad.lcm");
    let file = path.to_str().unwrap();
    let out = selfother(&["record", "--bus", "inproc", "-o", file, "--channel", "("]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("bad channel pattern"),
        "{}",
        stderr(&out)
    );
    let out = selfother(&["record", "--bus", "inproc", "-o", file, "--duration=-1"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("--duration"), "{}", stderr(&out));
}

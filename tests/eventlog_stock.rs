//! Our event logs against the stock LCM tools (Debian's liblcm-bin 1.3.1 and PyPI's
//! `lcm==1.5.3`): `lcm-logplayer` plays our logs, `lcm-logger` records what `selfother replay`
//! publishes, `selfother replay` plays `lcm-logger`'s logs, Python's `lcm.EventLog` reads ours
//! and we read its. Every event must arrive intact and in order.
//!
//! Needs liblcm (cargo feature `lcm`), `lcm-logger`/`lcm-logplayer` on the PATH, and a Python
//! with `lcm` installed: `$SELFOTHER_PYTHON`, else `target/pyenv/bin/python` (create it with
//! `python3 -m venv target/pyenv && target/pyenv/bin/pip install lcm==1.5.3`). Multicast stays
//! on this host (`ttl=0`); each test has its own port.
#![cfg(feature = "lcm")]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use eventlog::{Event, Item, LogReader, LogWriter};

const BIN: &str = env!("CARGO_BIN_EXE_selfother");
const T0: u64 = 1_700_000_000_000_000;

/// How long any wait may take before the test gives up (a guard against hangs, not a
/// measurement: everything here normally takes well under a second).
const PATIENCE: Duration = Duration::from_secs(60);

fn url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=4194304")
}

fn temp_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("eventlog_stock");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// A child process that is killed if the test ends early.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

impl Guard {
    fn interrupt(&mut self) {
        let status = Command::new("kill")
            .args(["-INT", &self.0.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
    }

    fn wait(&mut self) -> std::process::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.0.try_wait().unwrap() {
                return status;
            }
            assert!(start.elapsed() < PATIENCE, "child {} hangs", self.0.id());
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

fn wait_until(what: &str, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < PATIENCE, "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Test traffic: several channels, an empty payload, LCM messages, and a 300 kB event that
/// LCM sends in fragments. Timestamps 2 ms apart.
fn traffic() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for (i, t) in lcmtypes::TYPES.iter().enumerate() {
        out.push((format!("TYPE_{i}"), (t.sample)(i as u64, 4)));
    }
    out.push(("EMPTY".to_owned(), Vec::new()));
    for i in 0..10u8 {
        out.push(("COUNTER".to_owned(), vec![i; 1 + i as usize]));
    }
    let big: Vec<u8> = (0..300_000u32).map(|i| (i * 7 % 256) as u8).collect();
    out.push(("CAMERA_RGB".to_owned(), big));
    out.push(("LAST".to_owned(), b"end".to_vec()));
    out
}

fn write_log(path: &Path, traffic: &[(String, Vec<u8>)]) {
    let mut w = LogWriter::create(path).unwrap();
    for (i, (channel, data)) in traffic.iter().enumerate() {
        w.write(T0 + i as u64 * 2_000, channel, data).unwrap();
    }
    w.flush().unwrap();
}

/// The events of a log; a truncated final event (a log still being written) is left out,
/// skipped ranges fail the test.
fn read_events(path: &Path) -> Vec<Event> {
    let mut events = Vec::new();
    for item in LogReader::open(path).unwrap() {
        match item.unwrap() {
            Item::Event { event, .. } => events.push(event),
            Item::Skipped(s) => panic!("{}: skipped {s}", path.display()),
            Item::Truncated(_) => {}
        }
    }
    events
}

fn channels_and_data(events: &[Event]) -> Vec<(String, Vec<u8>)> {
    events
        .iter()
        .map(|e| (e.channel.clone(), e.data.clone()))
        .collect()
}

/// Spawns `selfother record` and waits until it has subscribed.
fn start_record(url: &str, out: &Path, extra: &[&str]) -> (Guard, BufReader<ChildStderr>) {
    let mut child = Command::new(BIN)
        .args(["record", "--bus", url, "-o", out.to_str().unwrap()])
        .args(extra)
        .env("SELFOTHER_LOG", "warn")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let guard = Guard(child);
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(line.starts_with("recording "), "record said {line:?}");
    (guard, err)
}

/// Spawns `lcm-logger` on `url` writing `out`, and waits until it records.
fn start_logger(url: &str, out: &Path) -> Guard {
    let logger = Guard(
        Command::new("lcm-logger")
            .arg(format!("--lcm-url={url}"))
            .args(["--flush-interval=20", "-q", "-f"])
            .arg(out)
            .spawn()
            .expect("running lcm-logger (Debian package liblcm-bin)"),
    );
    wait_logged(url, out, |events| {
        events.iter().any(|e| e.channel == "PROBE")
    });
    logger
}

/// Publishes on `PROBE` until the log lcm-logger writes to `out` satisfies `done`.
/// lcm-logger flushes its file only when it writes an event (at most every
/// `--flush-interval`), so the probes also push the events before them to disk.
fn wait_logged(url: &str, out: &Path, mut done: impl FnMut(&[Event]) -> bool) {
    let bus = bus::open(url).unwrap();
    wait_until("lcm-logger to log", || {
        bus.publish("PROBE", b"probe").unwrap();
        std::thread::sleep(Duration::from_millis(50));
        out.exists() && done(&read_events(out))
    });
}

fn python() -> PathBuf {
    let python = std::env::var_os("SELFOTHER_PYTHON").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("target/pyenv/bin/python"),
        PathBuf::from,
    );
    assert!(
        python.exists(),
        "no Python at {} (set SELFOTHER_PYTHON, or run `python3 -m venv target/pyenv && \
         target/pyenv/bin/pip install lcm==1.5.3`)",
        python.display()
    );
    python
}

fn run_python(script: &str, args: &[&Path]) -> String {
    let out = Command::new(python())
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn python_lcm_reads_our_log_and_we_read_its() {
    let ours = temp_path("ours-for-python.lcm");
    let traffic = traffic();
    write_log(&ours, &traffic);
    let listing = run_python(
        "import lcm, sys\n\
         for e in lcm.EventLog(sys.argv[1], 'r'):\n\
         \x20   print(e.eventnum, e.timestamp, e.channel, e.data.hex())\n",
        &[&ours],
    );
    let expected: Vec<String> = traffic
        .iter()
        .enumerate()
        .map(|(i, (c, d))| format!("{i} {} {c} {}", T0 + i as u64 * 2_000, hex(d)))
        .collect();
    assert_eq!(listing.lines().collect::<Vec<_>>(), expected);

    let theirs = temp_path("python-for-us.lcm");
    run_python(
        "import lcm, sys\n\
         log = lcm.EventLog(sys.argv[1], 'w', overwrite=True)\n\
         log.write_event(5, 'A', b'')\n\
         log.write_event(7, 'B' * 63, bytes(range(256)) * 1000)\n\
         log.write_event(6, 'C', b'\\xed\\xa1\\xda\\x01')\n\
         log.close()\n",
        &[&theirs],
    );
    let events = read_events(&theirs);
    let summary: Vec<(u64, u64, &str, usize)> = events
        .iter()
        .map(|e| (e.number, e.timestamp_us, e.channel.as_str(), e.data.len()))
        .collect();
    let b63 = "B".repeat(63);
    assert_eq!(
        summary,
        vec![
            (0, 5, "A", 0),
            (1, 7, b63.as_str(), 256_000),
            (2, 6, "C", 4)
        ]
    );
    assert_eq!(events[1].data[..256], (0..=255).collect::<Vec<u8>>()[..]);
    assert_eq!(events[2].data, [0xED, 0xA1, 0xDA, 0x01]);
}

#[test]
fn lcm_logplayer_plays_our_log_to_selfother_record() {
    let url = url(7661);
    let log = temp_path("ours-for-logplayer.lcm");
    let recorded = temp_path("recorded-from-logplayer.lcm");
    let traffic = traffic();
    write_log(&log, &traffic);
    let n = traffic.len().to_string();
    let (mut record, mut err) = start_record(&url, &recorded, &["--max-events", &n]);
    let status = Command::new("lcm-logplayer")
        .arg(format!("--lcm-url={url}"))
        .arg(&log)
        .status()
        .expect("running lcm-logplayer (Debian package liblcm-bin)");
    assert!(status.success());
    let status = record.wait();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    assert!(status.success(), "{rest}");
    assert!(rest.contains(&format!("recorded {n} events")), "{rest}");
    let events = read_events(&recorded);
    assert_eq!(channels_and_data(&events), traffic);
    let numbers: Vec<u64> = events.iter().map(|e| e.number).collect();
    assert_eq!(numbers, (0..traffic.len() as u64).collect::<Vec<_>>());
    assert!(events
        .windows(2)
        .all(|w| w[0].timestamp_us <= w[1].timestamp_us));
}

#[test]
fn lcm_logger_records_what_selfother_replay_publishes() {
    let url = url(7662);
    let log = temp_path("ours-for-logger.lcm");
    let logged = temp_path("logged-by-lcm-logger.lcm");
    let traffic = traffic();
    write_log(&log, &traffic);
    let mut logger = start_logger(&url, &logged);
    let out = Command::new(BIN)
        .args([
            "replay",
            log.to_str().unwrap(),
            "--bus",
            &url,
            "--speed",
            "2",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!("replayed {} events", traffic.len())),
        "{err}"
    );
    wait_logged(&url, &logged, |events| {
        events.iter().any(|e| e.channel == "LAST")
    });
    logger.interrupt();
    logger.wait();
    let events = read_events(&logged);
    let replayed: Vec<Event> = events
        .into_iter()
        .filter(|e| e.channel != "PROBE")
        .collect();
    assert_eq!(channels_and_data(&replayed), traffic);
}

#[test]
fn selfother_replays_an_lcm_logger_log() {
    let (url_in, url_out) = (url(7663), url(7664));
    let logged = temp_path("lcm-logger-for-replay.lcm");
    let traffic = traffic();
    let mut logger = start_logger(&url_in, &logged);
    let publisher = bus::open(&url_in).unwrap();
    for (channel, data) in &traffic {
        publisher.publish(channel, data).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    wait_logged(&url_in, &logged, |events| {
        events.iter().any(|e| e.channel == "LAST")
    });
    logger.interrupt();
    logger.wait();
    let expected = channels_and_data(&read_events(&logged));
    let published: Vec<_> = expected
        .iter()
        .filter(|(c, _)| c != "PROBE")
        .cloned()
        .collect();
    assert_eq!(published, traffic);

    let received = Arc::new(Mutex::new(Vec::new()));
    let bus = bus::open(&url_out).unwrap();
    let sink = received.clone();
    let _sub = bus
        .subscribe(
            ".*",
            Box::new(move |m: &bus::Received| {
                sink.lock()
                    .unwrap()
                    .push((m.channel.to_string(), m.data.to_vec()));
            }),
        )
        .unwrap();
    let out = Command::new(BIN)
        .args(["replay", logged.to_str().unwrap(), "--bus", &url_out])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("0 skipped ranges"), "{err}");
    wait_until("the replay to arrive", || {
        received.lock().unwrap().len() >= expected.len()
    });
    assert_eq!(*received.lock().unwrap(), expected);
}

#[test]
fn fast_replay_over_udpm_reaches_selfother_record_intact() {
    let url = url(7665);
    let log = temp_path("ours-fast.lcm");
    let recorded = temp_path("recorded-fast.lcm");
    let mut traffic = Vec::new();
    for i in 0..300u32 {
        traffic.push((
            format!("FAST_{}", i % 3),
            i.to_be_bytes().repeat(1 + i as usize % 50),
        ));
    }
    write_log(&log, &traffic);
    let n = traffic.len().to_string();
    let (mut record, mut err) = start_record(&url, &recorded, &["--max-events", &n]);
    let out = Command::new(BIN)
        .args(["replay", log.to_str().unwrap(), "--bus", &url, "--fast"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let status = record.wait();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    assert!(status.success(), "{rest}");
    assert_eq!(channels_and_data(&read_events(&recorded)), traffic);
}

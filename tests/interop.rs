//! Interop with real LCM peers: Debian's lcm-gen makes C from our .lcm files and PyPI's lcm
//! makes Python, and both must read what our generated Rust writes and write what it reads.
//!
//! Into `target/tmp/interop` this runs `/usr/bin/lcm-gen -c` on `lcmtypes/*.lcm` and
//! `lcmtypes/testtypes/*.lcm`, compiles lcmgen's C harness against that code and liblcm,
//! and runs PyPI lcm's `lcm-gen -p` (from `SELFOTHER_PYTHON`, else `target/pyenv/bin/python`)
//! for `tests/interop/lcm_dump.py`. Both peers print the canonical dump of
//! `lcmtypes::testing` and their own re-encoding, which must equal Rust's, field by field and
//! byte for byte, for every type of `lcmtypes::TYPES` and `lcmtypes_test::TYPES`.
#![cfg(feature = "lcm")]

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

use lcmtypes::{Message, TypeInfo};

const SEEDS: std::ops::Range<u64> = 0..6;
const MAX_LENS: [usize; 3] = [0, 1, 5];
/// Python values per type, seed and max_len.
const FILLS: usize = 2;

fn all_types() -> impl Iterator<Item = &'static TypeInfo> {
    lcmtypes::TYPES.iter().chain(lcmtypes_test::TYPES)
}

fn type_named(name: &str) -> Option<&'static TypeInfo> {
    all_types().find(|t| t.name == name)
}

/// The built peers.
struct Peers {
    dir: PathBuf,
    harness: PathBuf,
    python: PathBuf,
    pydir: PathBuf,
    script: PathBuf,
}

fn peers() -> &'static Peers {
    static PEERS: OnceLock<Peers> = OnceLock::new();
    PEERS.get_or_init(|| build_peers().unwrap_or_else(|e| panic!("setting up the LCM peers: {e}")))
}

fn build_peers() -> Result<Peers, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("interop");
    match std::fs::remove_dir_all(&dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!("removing {}: {e}", dir.display()))
        }
        _ => {}
    }
    let (cdir, pydir) = (dir.join("c"), dir.join("py"));
    for d in [&cdir, &pydir] {
        std::fs::create_dir_all(d).map_err(|e| format!("creating {}: {e}", d.display()))?;
    }
    let generator = lcmgen::Generator::new()
        .dir(root.join("lcmtypes"))
        .dir(root.join("lcmtypes/testtypes"));
    let schema = generator.load().map_err(|e| e.to_string())?;

    // C: Debian's lcm-gen, our harness, liblcm.
    run(
        Command::new("/usr/bin/lcm-gen")
            .arg("-c")
            .arg("--c-cpath")
            .arg(&cdir)
            .arg("--c-hpath")
            .arg(&cdir)
            .args(generator.files()),
        None,
    )?;
    let harness_c = dir.join("harness.c");
    std::fs::write(&harness_c, schema.emit_c_harness())
        .map_err(|e| format!("writing {}: {e}", harness_c.display()))?;
    let lcm_flags = run(
        Command::new("pkg-config").args(["--cflags", "--libs", "lcm"]),
        None,
    )?;
    let lcm_flags: Vec<&str> = lcm_flags.split_whitespace().collect();
    let harness_o = dir.join("harness.o");
    // Our code must compile without warnings; lcm-gen's is compiled as it comes.
    run(
        Command::new("cc")
            .args(["-std=gnu11", "-O1", "-Wall", "-Wextra", "-Werror", "-c"])
            .arg("-I")
            .arg(&cdir)
            .arg(&harness_c)
            .args(&lcm_flags)
            .arg("-o")
            .arg(&harness_o),
        None,
    )?;
    let mut lcm_sources: Vec<PathBuf> = std::fs::read_dir(&cdir)
        .map_err(|e| format!("listing {}: {e}", cdir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "c"))
        .collect();
    lcm_sources.sort();
    let harness = dir.join("harness");
    run(
        Command::new("cc")
            .args(["-std=gnu11", "-O1", "-I"])
            .arg(&cdir)
            .arg(&harness_o)
            .args(&lcm_sources)
            .args(&lcm_flags)
            .arg("-o")
            .arg(&harness),
        None,
    )?;

    // Python: PyPI lcm's lcm-gen, through the module (the venv's `lcm-gen` script has the
    // venv's path in its #! line, and a bare `lcm-gen` on PATH may be Debian's).
    let python = std::env::var_os("SELFOTHER_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/pyenv/bin/python"));
    if !python.exists() {
        return Err(format!(
            "no Python at {}: set SELFOTHER_PYTHON or run \
             `python3 -m venv target/pyenv && target/pyenv/bin/pip install lcm==1.5.3`",
            python.display()
        ));
    }
    let lcm_gen_py = |cmd: &mut Command| {
        cmd.arg("-c")
            .arg("import sys, lcm; sys.argv[0] = 'lcm-gen'; lcm.run_gen()");
    };
    let mut version = Command::new(&python);
    lcm_gen_py(&mut version);
    let version = run(version.arg("--version"), None)?;
    if !version.contains("1.5.3") {
        return Err(format!(
            "{} has lcm-gen {version:?}, expected PyPI lcm 1.5.3",
            python.display()
        ));
    }
    let mut gen = Command::new(&python);
    lcm_gen_py(&mut gen);
    run(
        gen.arg("-p")
            .arg("--ppath")
            .arg(&pydir)
            .args(generator.files()),
        None,
    )?;

    Ok(Peers {
        dir,
        harness,
        python,
        pydir,
        script: root.join("tests/interop/lcm_dump.py"),
    })
}

/// Runs `cmd` (stdin from `input`, if any) and returns its stdout; any failure is an error
/// naming the command, with its stderr.
fn run(cmd: &mut Command, input: Option<&Path>) -> Result<String, String> {
    let stdin = match input {
        Some(p) => Stdio::from(
            std::fs::File::open(p).map_err(|e| format!("opening {}: {e}", p.display()))?,
        ),
        None => Stdio::null(),
    };
    let out = cmd
        .stdin(stdin)
        .output()
        .map_err(|e| format!("running {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8(out.stdout).map_err(|e| format!("{cmd:?} printed invalid UTF-8: {e}"))
}

impl Peers {
    /// The C harness's records for `lines` (`TYPE HEX`).
    fn c_decode(&self, name: &str, lines: &[String]) -> Vec<Record> {
        let input = self.input(&format!("{name}.c.in"), lines);
        let out = run(Command::new(&self.harness).arg("decode"), Some(&input));
        parse_records(&out.unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("C: {e}"))
    }

    /// The Python peer's records for `lines` (`TYPE HEX`).
    fn python_decode(&self, name: &str, lines: &[String]) -> Vec<Record> {
        let input = self.input(&format!("{name}.py.in"), lines);
        let out = run(self.python_cmd().arg("decode"), Some(&input));
        parse_records(&out.unwrap_or_else(|e| panic!("{e}")))
            .unwrap_or_else(|e| panic!("Python: {e}"))
    }

    fn python_cmd(&self) -> Command {
        let mut cmd = Command::new(&self.python);
        cmd.arg(&self.script).arg(&self.pydir);
        cmd
    }

    /// Writes `lines` to a file in the work directory (a file, not a pipe: no deadlock
    /// between our writes and the peer's output).
    fn input(&self, file: &str, lines: &[String]) -> PathBuf {
        let path = self.dir.join(file);
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
        path
    }
}

/// One peer record: `== TYPE`, then `!! reason` or dump lines and `>> HEX`.
#[derive(Debug)]
struct Record {
    type_name: String,
    outcome: Result<Decoded, String>,
}

#[derive(Debug)]
struct Decoded {
    dump: String,
    hex: String,
}

fn parse_records(out: &str) -> Result<Vec<Record>, String> {
    let mut records = Vec::new();
    let mut current: Option<(String, String)> = None;
    for (n, line) in out.lines().enumerate() {
        let at = || format!("output line {}: {line:?}", n + 1);
        if let Some(t) = line.strip_prefix("== ") {
            if let Some((t, _)) = current.take() {
                return Err(format!("record {t} has no '>>' line before {}", at()));
            }
            current = Some((t.to_owned(), String::new()));
        } else if let Some(reason) = line.strip_prefix("!! ") {
            let (t, dump) = current
                .take()
                .ok_or_else(|| format!("'!!' outside a record at {}", at()))?;
            if !dump.is_empty() {
                return Err(format!("error after dump lines at {}", at()));
            }
            records.push(Record {
                type_name: t,
                outcome: Err(reason.to_owned()),
            });
        } else if let Some(hex) = line.strip_prefix(">> ") {
            let (t, dump) = current
                .take()
                .ok_or_else(|| format!("'>>' outside a record at {}", at()))?;
            records.push(Record {
                type_name: t,
                outcome: Ok(Decoded {
                    dump,
                    hex: hex.to_owned(),
                }),
            });
        } else {
            let (_, dump) = current
                .as_mut()
                .ok_or_else(|| format!("dump line outside a record at {}", at()))?;
            dump.push_str(line);
            dump.push('\n');
        }
    }
    if let Some((t, _)) = current {
        return Err(format!("the output ends inside record {t}"));
    }
    Ok(records)
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .fold(String::with_capacity(bytes.len() * 2), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

fn unhex(text: &str) -> Result<Vec<u8>, String> {
    text.as_bytes()
        .chunks(2)
        .enumerate()
        .map(|(i, pair)| {
            std::str::from_utf8(pair)
                .ok()
                .filter(|d| d.len() == 2)
                .and_then(|d| u8::from_str_radix(d, 16).ok())
                .ok_or_else(|| format!("bad hex at {} in {text:?}", 2 * i))
        })
        .collect()
}

/// Where two dumps first differ, with a few lines of each from there.
fn dump_diff(left_name: &str, left: &str, right_name: &str, right: &str) -> String {
    let l: Vec<&str> = left.lines().collect();
    let r: Vec<&str> = right.lines().collect();
    let Some(first) = (0..l.len().max(r.len())).find(|&i| l.get(i) != r.get(i)) else {
        return "the dumps are equal".to_owned();
    };
    let show = |lines: &[&str]| -> String {
        let shown: Vec<String> = (first..first + 3)
            .map(|i| {
                lines
                    .get(i)
                    .map_or("<end of dump>".to_owned(), |s| format!("{s:?}"))
            })
            .collect();
        shown.join(", ")
    };
    format!(
        "dumps differ from line {} ({} vs {} lines):\n      {left_name:>6}: {}\n      {right_name:>6}: {}",
        first + 1,
        l.len(),
        r.len(),
        show(&l),
        show(&r)
    )
}

/// Fails the test with every problem found (the first ten in full).
fn report(what: &str, failures: &[String]) {
    if failures.is_empty() {
        return;
    }
    let mut msg = format!("{what}: {} failures\n", failures.len());
    for f in failures.iter().take(10) {
        let _ = writeln!(msg, "  - {f}");
    }
    panic!("{msg}");
}

/// Checks a peer's records against what was sent: `(case label, type, dump, bytes)`.
fn compare(
    peer: &str,
    sent_by: &str,
    expected: &[(String, &str, String, Vec<u8>)],
    records: &[Record],
    failures: &mut Vec<String>,
) {
    if records.len() != expected.len() {
        failures.push(format!(
            "{peer} printed {} records for {} messages",
            records.len(),
            expected.len()
        ));
        return;
    }
    for ((label, type_name, dump, bytes), rec) in expected.iter().zip(records) {
        if rec.type_name != *type_name {
            failures.push(format!("{label}: {peer}'s record is for {}", rec.type_name));
            continue;
        }
        match &rec.outcome {
            Err(reason) => failures.push(format!("{label}: {peer} could not decode it: {reason}")),
            Ok(d) if d.dump != *dump => {
                failures.push(format!("{label}: {}", dump_diff(sent_by, dump, peer, &d.dump)))
            }
            Ok(d) if d.hex != hex(bytes) => failures.push(format!(
                "{label}: {peer} re-encodes it differently:\n      {sent_by:>6}: {}\n      {peer:>6}: {}",
                hex(bytes),
                d.hex
            )),
            Ok(_) => {}
        }
    }
}

#[test]
fn c_and_python_decode_what_rust_encodes() {
    let peers = peers();
    let mut expected = Vec::new();
    let mut lines = Vec::new();
    for t in all_types() {
        for max_len in MAX_LENS {
            for seed in SEEDS {
                let s = (t.sampled)(seed, max_len);
                lines.push(format!("{} {}", t.name, hex(&s.bytes)));
                let label = format!("{} seed {seed} max_len {max_len}", t.name);
                expected.push((label, t.name, s.dump, s.bytes));
            }
        }
    }
    let mut failures = Vec::new();
    let c = peers.c_decode("rust_samples", &lines);
    compare("C", "Rust", &expected, &c, &mut failures);
    let py = peers.python_decode("rust_samples", &lines);
    compare("Python", "Rust", &expected, &py, &mut failures);
    report("Rust samples through C and Python", &failures);
}

#[test]
fn rust_and_c_decode_what_python_encodes() {
    let peers = peers();
    let names: Vec<&str> = all_types().map(|t| t.name).collect();
    let mut failures = Vec::new();
    let mut for_c = Vec::new();
    let mut lines = Vec::new();
    for seed in SEEDS {
        for max_len in MAX_LENS {
            let out = run(
                peers
                    .python_cmd()
                    .arg("fill")
                    .arg(seed.to_string())
                    .arg(max_len.to_string())
                    .arg(FILLS.to_string())
                    .args(&names),
                None,
            )
            .unwrap_or_else(|e| panic!("{e}"));
            let records = parse_records(&out).unwrap_or_else(|e| panic!("Python fill: {e}"));
            assert_eq!(
                records.len(),
                names.len() * FILLS,
                "Python fill's record count"
            );
            for (i, rec) in records.into_iter().enumerate() {
                let label = format!(
                    "Python's {} seed {seed} max_len {max_len} #{}",
                    rec.type_name,
                    i % FILLS
                );
                let d = rec
                    .outcome
                    .unwrap_or_else(|e| panic!("{label}: Python failed: {e}"));
                let bytes = unhex(&d.hex).unwrap_or_else(|e| panic!("{label}: {e}"));
                let t = type_named(&rec.type_name)
                    .unwrap_or_else(|| panic!("{label}: Python filled a type we do not have"));
                match (t.dump)(&bytes) {
                    Err(e) => failures.push(format!("{label}: Rust could not decode it: {e}")),
                    Ok(dump) if dump != d.dump => failures.push(format!(
                        "{label}: {}",
                        dump_diff("Python", &d.dump, "Rust", &dump)
                    )),
                    Ok(_) => {}
                }
                match (t.reencode)(&bytes) {
                    Err(e) => failures.push(format!("{label}: Rust could not re-encode it: {e}")),
                    Ok(again) if again != bytes => failures.push(format!(
                        "{label}: Rust re-encodes it differently:\n      Python: {}\n        Rust: {}",
                        d.hex,
                        hex(&again)
                    )),
                    Ok(_) => {}
                }
                lines.push(format!("{} {}", t.name, d.hex));
                for_c.push((label, t.name, d.dump, bytes));
            }
        }
    }
    let c = peers.c_decode("python_fills", &lines);
    compare("C", "Python", &for_c, &c, &mut failures);
    report("Python values through Rust and C", &failures);
}

fn parse_fingerprints(peer: &str, out: &str) -> BTreeMap<String, u64> {
    out.lines()
        .map(|l| {
            let (name, fp) = l
                .split_once(" 0x")
                .unwrap_or_else(|| panic!("{peer}: bad fingerprint line {l:?}"));
            let fp = u64::from_str_radix(fp, 16).unwrap_or_else(|e| panic!("{peer}: {l:?}: {e}"));
            (name.to_owned(), fp)
        })
        .collect()
}

#[test]
fn fingerprints_agree_with_lcm_gen() {
    let peers = peers();
    let ours: BTreeMap<String, u64> = all_types()
        .map(|t| (t.name.to_owned(), t.fingerprint))
        .collect();
    let c = run(Command::new(&peers.harness).arg("fingerprints"), None)
        .unwrap_or_else(|e| panic!("{e}"));
    // The harness covers every struct of the schemas: this also checks that TYPES does.
    assert_eq!(
        parse_fingerprints("C", &c),
        ours,
        "Debian lcm-gen's C fingerprints vs ours"
    );
    let names: Vec<&String> = ours.keys().collect();
    let py = run(peers.python_cmd().arg("fingerprints").args(&names), None)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        parse_fingerprints("Python", &py),
        ours,
        "PyPI lcm-gen's Python fingerprints vs ours"
    );
}

/// NOTES.md's vectors, decoded by both peers from bytes written down by hand.
#[test]
fn notes_vectors_decode_in_c_and_python() {
    let peers = peers();
    let temperature = "a07fa3d64cbea6ea00000000000000014004000000000000";
    let point = lcmtypes_test::demo::Point {
        utime: 7,
        x: [1.0, -2.0, 0.5],
        name: "hello".into(),
    }
    .encode()
    .unwrap();
    assert_eq!(point.len(), 50);
    let lines = [
        format!("exlcm.temperature_t {temperature}"),
        format!("demo.point_t {}", hex(&point)),
    ];
    let expected = [
        (
            "temperature".to_owned(),
            "exlcm.temperature_t",
            "utime 1\ndegCelsius 0x4004000000000000\n".to_owned(),
            unhex(temperature).unwrap(),
        ),
        (
            "point".to_owned(),
            "demo.point_t",
            "utime 7\nx[0] 0x3ff0000000000000\nx[1] 0xc000000000000000\nx[2] 0x3fe0000000000000\n\
             name s:68656c6c6f\n"
                .to_owned(),
            point,
        ),
    ];
    let mut failures = Vec::new();
    compare(
        "C",
        "NOTES",
        &expected,
        &peers.c_decode("notes", &lines),
        &mut failures,
    );
    compare(
        "Python",
        "NOTES",
        &expected,
        &peers.python_decode("notes", &lines),
        &mut failures,
    );
    report("NOTES.md vectors", &failures);
}

#[test]
fn peers_report_bad_input_and_keep_going() {
    let peers = peers();
    let good = "a07fa3d64cbea6ea00000000000000014004000000000000";
    let lines = [
        // Another type's fingerprint.
        format!("exlcm.temperature_t cc0c3e6fee7501b9{}", &good[16..]),
        // Truncated.
        format!("exlcm.temperature_t {}", &good[..40]),
        // A byte after the end.
        format!("exlcm.temperature_t {good}00"),
        "nosuch.thing_t 00".to_owned(),
        "exlcm.temperature_t 0g".to_owned(),
        "no-space-here".to_owned(),
        format!("exlcm.temperature_t {good}"),
    ];
    for (peer, records) in [
        ("C", peers.c_decode("bad_input", &lines)),
        ("Python", peers.python_decode("bad_input", &lines)),
    ] {
        assert_eq!(
            records.len(),
            lines.len(),
            "{peer}: one record per line: {records:#?}"
        );
        for (line, rec) in lines.iter().zip(&records).take(lines.len() - 1) {
            assert!(rec.outcome.is_err(), "{peer} accepted {line:?}: {rec:?}");
        }
        let last = records.last().unwrap();
        assert_eq!(last.type_name, "exlcm.temperature_t");
        let d = last
            .outcome
            .as_ref()
            .unwrap_or_else(|e| panic!("{peer}: {e}"));
        assert_eq!(d.dump, "utime 1\ndegCelsius 0x4004000000000000\n", "{peer}");
        assert_eq!(d.hex, good, "{peer}");
    }
}

/// A camera-sized message: long input lines and a quarter of a million dump lines.
#[test]
fn a_large_image_crosses_both_peers() {
    let peers = peers();
    let (width, height) = (320, 240);
    let data: Vec<u8> = (0..width * height * 3)
        .map(|i| (i * 7 % 251) as u8)
        .collect();
    let image = lcmtypes::selfother::Image {
        width,
        height,
        row_stride: width * 3,
        encoding: "rgb8".into(),
        size: data.len() as i32,
        data,
        ..Default::default()
    };
    let bytes = image.encode().unwrap();
    let expected = [(
        "320x240 image".to_owned(),
        "selfother.image_t",
        lcmtypes::Dump::dump_string(&image),
        bytes.clone(),
    )];
    let lines = [format!("selfother.image_t {}", hex(&bytes))];
    let mut failures = Vec::new();
    compare(
        "C",
        "Rust",
        &expected,
        &peers.c_decode("image", &lines),
        &mut failures,
    );
    compare(
        "Python",
        "Rust",
        &expected,
        &peers.python_decode("image", &lines),
        &mut failures,
    );
    report("a large image", &failures);
}

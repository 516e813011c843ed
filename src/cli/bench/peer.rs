//! The C peer, `benches/lcm_peer.c`: built on first use (and again when its sources are newer
//! than the binary) into `target/bench-lcm/`, then run once per measurement.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

use anyhow::{bail, Context};

use super::codec::Codec;
use super::transport::{Latency, Throughput};

/// The message definitions the peer's codec measurement uses (lcm-gen turns them into C).
const TYPES: [&str; 3] = ["image", "header", "contingency"];

/// A built C peer.
pub struct Peer {
    exe: PathBuf,
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// Runs `cmd`, failing with its stderr if it cannot start or exits non-zero.
fn run(cmd: &mut Command, what: &str) -> anyhow::Result<String> {
    let out = cmd
        .output()
        .with_context(|| format!("cannot run {what} ({cmd:?})"))?;
    if !out.status.success() {
        bail!(
            "{what} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    String::from_utf8(out.stdout).with_context(|| format!("{what} printed non-UTF-8"))
}

impl Peer {
    /// Builds the peer unless an up-to-date binary exists. Needs `lcm-gen` (liblcm-bin),
    /// `pkg-config`, a C compiler (`$CC`, else `cc`) and liblcm-dev.
    pub fn build() -> anyhow::Result<Self> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let src = root.join("benches/lcm_peer.c");
        if !src.is_file() {
            bail!(
                "the C peer's source {} is not there: run the benchmark from a source checkout",
                src.display()
            );
        }
        let lcm_files: Vec<PathBuf> = TYPES
            .iter()
            .map(|t| root.join("lcmtypes").join(format!("{t}.lcm")))
            .collect();
        let dir = root.join("target/bench-lcm");
        let gen = dir.join("gen");
        let exe = dir.join("lcm_peer");
        let newest_source = std::iter::once(&src)
            .chain(&lcm_files)
            .filter_map(|p| modified(p))
            .max();
        if let (Some(built), Some(newest)) = (modified(&exe), newest_source) {
            if built >= newest {
                return Ok(Self { exe });
            }
        }
        // Afresh: only what lcm-gen makes now is compiled.
        let _ = std::fs::remove_dir_all(&gen);
        std::fs::create_dir_all(&gen).with_context(|| format!("creating {}", gen.display()))?;
        run(
            Command::new("lcm-gen")
                .arg("-c")
                .arg("--c-cpath")
                .arg(&gen)
                .arg("--c-hpath")
                .arg(&gen)
                .args(&lcm_files),
            "lcm-gen (Debian: apt-get install liblcm-bin)",
        )?;
        let flags = run(
            Command::new("pkg-config").args(["--cflags", "--libs", "lcm"]),
            "pkg-config lcm (Debian: apt-get install liblcm-dev libglib2.0-dev pkg-config)",
        )?;
        // Every type lcm-gen made, also those a file holds beside its namesake (contingency.lcm
        // has track_t).
        let mut c_files: Vec<PathBuf> = std::fs::read_dir(&gen)
            .with_context(|| format!("listing {}", gen.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "c"))
            .collect();
        c_files.sort();
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
        let tmp = dir.join("lcm_peer.tmp");
        run(
            Command::new(&cc)
                .args(["-O2", "-Wall", "-o"])
                .arg(&tmp)
                .arg("-I")
                .arg(&gen)
                .arg(&src)
                .args(c_files)
                .args(flags.split_whitespace())
                .arg("-lpthread"),
            "the C compiler",
        )?;
        std::fs::rename(&tmp, &exe).with_context(|| format!("moving {}", tmp.display()))?;
        Ok(Self { exe })
    }

    /// Where the binary is.
    pub fn path(&self) -> &Path {
        &self.exe
    }

    /// Runs the peer with `args` and returns its `key value…` lines.
    fn call(&self, args: &[String]) -> anyhow::Result<BTreeMap<String, String>> {
        let out = run(Command::new(&self.exe).args(args), "the C peer")?;
        Ok(out
            .lines()
            .filter_map(|l| {
                let (k, v) = l.split_once(' ').unwrap_or((l, ""));
                (!k.is_empty()).then(|| (k.to_owned(), v.to_owned()))
            })
            .collect())
    }

    /// The C peer's latency measurement (see `transport::latency`).
    pub fn latency(
        &self,
        url: &str,
        size: usize,
        count: u64,
        warmup: u64,
    ) -> anyhow::Result<Latency> {
        let args = [
            url.into(),
            size.to_string(),
            count.to_string(),
            warmup.to_string(),
        ];
        self.latency_of("latency", &args)
    }

    /// The C peer's typed image latency measurement (see `transport::typed_latency`).
    pub fn typed_latency(&self, url: &str, count: u64, warmup: u64) -> anyhow::Result<Latency> {
        let args = [url.into(), count.to_string(), warmup.to_string()];
        self.latency_of("typed-latency", &args)
    }

    fn latency_of(&self, mode: &str, args: &[String]) -> anyhow::Result<Latency> {
        let mut all = vec![mode.to_owned()];
        all.extend_from_slice(args);
        let m = self.call(&all)?;
        let samples_ns = field(&m, "latency_ns")?
            .split_whitespace()
            .map(|v| v.parse().with_context(|| format!("bad latency '{v}'")))
            .collect::<anyhow::Result<_>>()?;
        Ok(Latency {
            samples_ns,
            lost: number(&m, "lost")?,
        })
    }

    /// The C peer's throughput measurement (see `transport::throughput`).
    pub fn throughput(
        &self,
        url: &str,
        size: usize,
        count: u64,
        window: u64,
    ) -> anyhow::Result<Throughput> {
        let m = self.call(&[
            "throughput".into(),
            url.into(),
            size.to_string(),
            count.to_string(),
            window.to_string(),
        ])?;
        Ok(Throughput {
            sent: number(&m, "sent")?,
            received: number(&m, "received")?,
            elapsed_ns: number(&m, "elapsed_ns")?,
        })
    }

    /// The C peer's codec measurement (see `codec::run`).
    pub fn codec(&self, image_iters: u64, small_iters: u64) -> anyhow::Result<Codec> {
        let m = self.call(&[
            "codec".into(),
            image_iters.to_string(),
            small_iters.to_string(),
        ])?;
        let hex = |k: &str| -> anyhow::Result<u64> {
            let v = field(&m, k)?;
            u64::from_str_radix(v, 16).with_context(|| format!("bad {k} '{v}' from the C peer"))
        };
        Ok(Codec {
            image_bytes: number(&m, "image_bytes")?,
            image_fnv1a: hex("image_fnv1a")?,
            image_encode_ns: number(&m, "image_encode_ns")?,
            image_decode_ns: number(&m, "image_decode_ns")?,
            small_bytes: number(&m, "small_bytes")?,
            small_fnv1a: hex("small_fnv1a")?,
            small_encode_ns: number(&m, "small_encode_ns")?,
            small_decode_ns: number(&m, "small_decode_ns")?,
        })
    }
}

fn field<'a>(m: &'a BTreeMap<String, String>, key: &str) -> anyhow::Result<&'a str> {
    m.get(key)
        .map(|s| s.trim())
        .with_context(|| format!("the C peer printed no '{key}' line"))
}

fn number(m: &BTreeMap<String, String>, key: &str) -> anyhow::Result<u64> {
    let v = field(m, key)?;
    v.parse()
        .with_context(|| format!("bad {key} '{v}' from the C peer"))
}

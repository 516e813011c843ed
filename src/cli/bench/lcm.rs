//! `selfother bench lcm`: our LCM message layer against liblcm from C, in the same run.
//! The design (fair and identical on both sides) is described in `benches/README.md`.

use std::path::PathBuf;

use anyhow::{bail, Context};

use super::codec::{self, Codec};
use super::peer::Peer;
use super::report::{self, Goal, Row};
use super::stats::{median, quantile};
use super::transport::{self, Latency, Throughput};

/// The two payloads: a small message and a 640x480 rgb8 image.
const SIZES: [usize; 2] = [100, 921_600];
/// The image message's label in the table.
const IMAGE: &str = "image_t 640x480 rgb8";
/// Messages published before latencies are recorded.
const WARMUP: u64 = 20;

#[derive(clap::Args)]
pub struct Args {
    /// Latency samples per payload; the throughput runs send 20 times as many 100-byte
    /// messages and half as many images [default: 1000, with --quick 200].
    #[arg(long)]
    messages: Option<u64>,
    /// UDP port of the C side; the Rust side uses the next one, so they cannot hear each other.
    #[arg(long, default_value_t = 7790)]
    port: u16,
    /// A quick look: 200 messages, fewer codec iterations, one round.
    #[arg(long)]
    quick: bool,
    /// Rounds, alternating which side goes first. Each value is the median over the rounds,
    /// each Rust/C the median of the per-round ratios [default: 5, with --quick 1].
    #[arg(long)]
    rounds: Option<u32>,
    /// Most 100-byte messages in flight (published, not yet handled) in the throughput run.
    #[arg(long, default_value_t = 16)]
    window: u64,
    /// Most images in flight in the throughput run.
    #[arg(long, default_value_t = 4)]
    image_window: u64,
    /// Also write the table as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Which implementation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Rust,
    C,
}

/// The settings of one run, after defaults.
struct Plan {
    messages: u64,
    rounds: u32,
    image_iters: u64,
    small_iters: u64,
    c_url: String,
    rust_url: String,
}

impl Plan {
    fn throughput_count(&self, size: usize) -> u64 {
        if size == SIZES[0] {
            20 * self.messages
        } else {
            (self.messages / 2).max(1)
        }
    }
}

fn url(port: u32) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=4194304")
}

fn size_label(size: usize) -> String {
    if size >= 1000 {
        format!("{},{:03} B", size / 1000, size % 1000)
    } else {
        format!("{size} B")
    }
}

/// Everything measured, per side.
#[derive(Default)]
struct Results {
    /// Per side, per payload, one entry per round.
    latency: [[Vec<Latency>; 2]; 2],
    typed: [Vec<Latency>; 2],
    throughput: [[Vec<Throughput>; 2]; 2],
    codec: [Vec<Codec>; 2],
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Rust => 0,
        Side::C => 1,
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let plan = Plan {
        messages: args.messages.unwrap_or(if args.quick { 200 } else { 1000 }),
        rounds: args.rounds.unwrap_or(if args.quick { 1 } else { 5 }),
        image_iters: if args.quick { 200 } else { 2000 },
        small_iters: if args.quick { 100_000 } else { 1_000_000 },
        c_url: url(u32::from(args.port)),
        rust_url: url(u32::from(args.port) + 1),
    };
    if plan.messages == 0 || plan.rounds == 0 {
        bail!("--messages and --rounds must be at least 1");
    }
    if args.port == u16::MAX {
        bail!("--port must leave room for the Rust side on the next port");
    }
    if args.window == 0 || args.image_window == 0 {
        bail!("--window and --image-window must be at least 1");
    }
    // Fail early, and clearly, in a build without the LCM backend.
    drop(bus::open(&plan.rust_url).context("the Rust side cannot open its bus")?);
    let peer = Peer::build().context("building the C peer (benches/lcm_peer.c)")?;
    tracing::info!("C peer: {}", peer.path().display());

    let mut res = Results::default();
    for round in 0..plan.rounds {
        tracing::info!("round {} of {}", round + 1, plan.rounds);
        measure_round(&plan, &args, &peer, round, &mut res)?;
    }
    check_same_bytes(&res)?;

    let rows = rows(&plan, &res);
    println!(
        "selfother bench lcm: {} latency samples per payload and side, {} round(s), \
         windows {}/{}; C on {}, Rust on {}",
        plan.messages, plan.rounds, args.window, args.image_window, plan.c_url, plan.rust_url
    );
    print!("{}", report::table(&rows));
    for side in [Side::Rust, Side::C] {
        let i = side_index(side);
        let runs = SIZES
            .iter()
            .enumerate()
            .map(|(si, &size)| (size_label(size), &res.latency[i][si]))
            .chain([(IMAGE.to_owned(), &res.typed[i])]);
        for (label, rounds) in runs {
            let lost: u64 = rounds.iter().map(|l| l.lost).sum();
            if lost > 0 {
                println!("note: {side:?} lost {lost} latency message(s) of {label}");
            }
        }
    }
    if let Some(path) = &args.json {
        let settings = [
            ("messages", plan.messages.to_string()),
            ("rounds", plan.rounds.to_string()),
            ("window", args.window.to_string()),
            ("image_window", args.image_window.to_string()),
            ("image_iters", plan.image_iters.to_string()),
            ("small_iters", plan.small_iters.to_string()),
            ("c_url", plan.c_url.clone()),
            ("rust_url", plan.rust_url.clone()),
        ];
        std::fs::write(path, report::json(&settings, &rows))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// One round: every measurement, C and Rust back to back, C first in even rounds.
fn measure_round(
    plan: &Plan,
    args: &Args,
    peer: &Peer,
    round: u32,
    res: &mut Results,
) -> anyhow::Result<()> {
    let order = if round % 2 == 0 {
        [Side::C, Side::Rust]
    } else {
        [Side::Rust, Side::C]
    };
    for (si, &size) in SIZES.iter().enumerate() {
        for side in order {
            let l = match side {
                Side::Rust => {
                    let bus = bus::open(&plan.rust_url)?;
                    transport::latency(&*bus, &*bus, size, plan.messages, WARMUP)?
                }
                Side::C => peer.latency(&plan.c_url, size, plan.messages, WARMUP)?,
            };
            res.latency[side_index(side)][si].push(l);
        }
    }
    for side in order {
        let l = match side {
            Side::Rust => transport::typed_latency(&plan.rust_url, plan.messages, WARMUP)?,
            Side::C => peer.typed_latency(&plan.c_url, plan.messages, WARMUP)?,
        };
        res.typed[side_index(side)].push(l);
    }
    for (si, &size) in SIZES.iter().enumerate() {
        let window = if si == 0 {
            args.window
        } else {
            args.image_window
        };
        let count = plan.throughput_count(size);
        for side in order {
            let t = match side {
                Side::Rust => {
                    let bus = bus::open(&plan.rust_url)?;
                    transport::throughput(&*bus, &*bus, size, count, window)?
                }
                Side::C => peer.throughput(&plan.c_url, size, count, window)?,
            };
            res.throughput[side_index(side)][si].push(t);
        }
    }
    for side in order {
        let c = match side {
            Side::Rust => codec::run(plan.image_iters, plan.small_iters)?,
            Side::C => peer.codec(plan.image_iters, plan.small_iters)?,
        };
        res.codec[side_index(side)].push(c);
    }
    Ok(())
}

/// C and Rust must have encoded the very same bytes, or the codec rows compare nothing.
fn check_same_bytes(res: &Results) -> anyhow::Result<()> {
    let (Some(r), Some(c)) = (res.codec[0].first(), res.codec[1].first()) else {
        return Ok(());
    };
    if (r.image_bytes, r.image_fnv1a) != (c.image_bytes, c.image_fnv1a)
        || (r.small_bytes, r.small_fnv1a) != (c.small_bytes, c.small_fnv1a)
    {
        bail!(
            "Rust and C encode different bytes: image {} B {:016x} vs {} B {:016x}, \
             contingency {} B {:016x} vs {} B {:016x}",
            r.image_bytes,
            r.image_fnv1a,
            c.image_bytes,
            c.image_fnv1a,
            r.small_bytes,
            r.small_fnv1a,
            c.small_bytes,
            c.small_fnv1a
        );
    }
    Ok(())
}

/// The median over rounds of `f` per side, and the median of the per-round ratios.
fn paired<T>(per_side: [&[T]; 2], f: impl Fn(&T) -> f64) -> ([f64; 2], f64) {
    let values = per_side.map(|v| v.iter().map(&f).collect::<Vec<f64>>());
    let ratios: Vec<f64> = values[0]
        .iter()
        .zip(&values[1])
        .map(|(&r, &c)| report::ratio(r, c))
        .collect();
    (values.each_ref().map(|v| median(v)), median(&ratios))
}

/// The `q`-quantile of one run's latencies, in µs.
fn latency_us(l: &Latency, q: f64) -> f64 {
    quantile(&l.samples_ns, q).map_or(f64::NAN, |ns| ns as f64 / 1e3)
}

/// The table rows, Rust and C values side by side.
fn rows(plan: &Plan, res: &Results) -> Vec<Row> {
    let mut rows = Vec::new();
    let mut push = |metric: &str, payload: &str, v: [f64; 2], ratio: f64, decimals, goal| {
        rows.push(Row {
            metric: metric.to_owned(),
            payload: payload.to_owned(),
            rust: v[0],
            c: v[1],
            ratio,
            decimals,
            goal,
        })
    };
    let within = Goal::RatioAtMost(1.10);
    let lat_rows = SIZES
        .iter()
        .enumerate()
        .map(|(si, &size)| {
            (
                size_label(size),
                [&res.latency[0][si][..], &res.latency[1][si][..]],
            )
        })
        .chain([(
            format!("{IMAGE}, typed"),
            [&res.typed[0][..], &res.typed[1][..]],
        )]);
    for (label, l) in lat_rows {
        for (metric, q) in [("latency median (us)", 0.5), ("latency p99 (us)", 0.99)] {
            let (v, r) = paired(l, |l| latency_us(l, q));
            push(metric, &label, v, r, 1, within);
        }
    }
    let at_least = Goal::RatioAtLeast(0.90);
    for (si, &size) in SIZES.iter().enumerate() {
        let label = size_label(size);
        let runs = [&res.throughput[0][si][..], &res.throughput[1][si][..]];
        let rate = |t: &Throughput| {
            if t.elapsed_ns == 0 {
                f64::NAN
            } else {
                t.received as f64 * 1e9 / t.elapsed_ns as f64
            }
        };
        let (v, r) = paired(runs, rate);
        push("throughput (msg/s)", &label, v, r, 0, at_least);
        let (v, r) = paired(runs, |t| rate(t) * size as f64 / 1e6);
        push("throughput (MB/s)", &label, v, r, 1, at_least);
        let (v, _) = paired(runs, |t| {
            100.0 * (t.sent - t.received.min(t.sent)) as f64 / t.sent.max(1) as f64
        });
        push("throughput loss (%)", &label, v, f64::NAN, 2, Goal::None);
    }
    let codec = [&res.codec[0][..], &res.codec[1][..]];
    let image_iters = plan.image_iters as f64;
    let small_iters = plan.small_iters as f64;
    let gbps = |ns: u64, bytes: u64| bytes as f64 * image_iters / ns.max(1) as f64;
    let (v, r) = paired(codec, |c| gbps(c.image_encode_ns, c.image_bytes));
    push("encode (GB/s)", IMAGE, v, r, 2, Goal::RustAtLeast(2.0));
    let (v, r) = paired(codec, |c| gbps(c.image_decode_ns, c.image_bytes));
    push("decode (GB/s)", IMAGE, v, r, 2, Goal::RustAtLeast(2.0));
    let small = res.codec[0].first().map_or_else(
        || "contingency_t".to_owned(),
        |c| format!("contingency_t {} B", c.small_bytes),
    );
    let (v, r) = paired(codec, |c| c.small_encode_ns as f64 / small_iters);
    push("encode (ns/msg)", &small, v, r, 1, Goal::None);
    let (v, r) = paired(codec, |c| c.small_decode_ns as f64 / small_iters);
    push("decode (ns/msg)", &small, v, r, 1, Goal::None);
    rows
}

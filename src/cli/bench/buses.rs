//! `selfother bench buses`: the buses side by side in one run, on this machine — in-process,
//! LCM udpm (two `lcm_t` on one loopback group, as two processes would be), Zenoh (two client
//! sessions through a router of ours on loopback) and the bridge (LCM udpm -> `bus::bridge` ->
//! Zenoh client). For a `JOINT_STATE`-sized message and a 921,600-byte `CAMERA_RGB` frame:
//! publish→handler latency (p50, p99; one message in flight), throughput (a window of 4
//! frames in flight) and a 30 Hz frame stream (paced by the clock: how many arrive).
//! Built without `lcm` or `zenoh`, the rows needing them are left out (and said so).

use std::any::Any;
use std::sync::Arc;

use anyhow::bail;
use bus::Bus;
use lcmtypes::selfother::{Header, JointState};
use lcmtypes::Message;

use super::stats::quantile;
use super::transport::{self, Latency, Throughput};

/// A 640x480 rgb8 frame.
const FRAME: usize = 921_600;
/// Frames in flight in the throughput run.
const FRAME_WINDOW: u64 = 4;
/// The camera's rate.
const CAMERA_HZ: f64 = 30.0;

#[derive(clap::Args)]
pub struct Args {
    /// Latency samples per payload and bus [default: 1000, with --quick 200].
    #[arg(long)]
    messages: Option<u64>,
    /// A quick look: 200 latency samples, 3 s of 30 Hz frames.
    #[arg(long)]
    quick: bool,
    /// First loopback port; the buses use this one and the next three.
    #[arg(long, default_value_t = 7794)]
    port: u16,
}

/// A publishing and a subscribing end, and whatever must live as long (router, bridge).
struct Link {
    name: &'static str,
    publisher: Arc<dyn Bus>,
    subscriber: Arc<dyn Bus>,
    _keep: Vec<Box<dyn Any>>,
}

/// What was measured on one link.
struct Measured {
    name: &'static str,
    small: Latency,
    frame: Latency,
    throughput: Throughput,
    paced: Throughput,
}

/// The size of a `JOINT_STATE` as the simulator sends it: TIAGo's seven arm joints.
fn joint_state_size() -> anyhow::Result<usize> {
    let n = 7;
    let msg = JointState {
        header: Header {
            utime: 1,
            seq: 1,
            source: "sim".into(),
        },
        num_joints: n as i32,
        name: (1..=n).map(|i| format!("arm_{i}_joint")).collect(),
        position: vec![0.1; n],
        velocity: vec![0.1; n],
        effort: vec![0.0; n],
    };
    Ok(msg.encode()?.len())
}

fn links(port: u16) -> anyhow::Result<(Vec<Link>, Vec<&'static str>)> {
    let mut links = Vec::new();
    let mut missing = Vec::new();
    let inproc = bus::InprocBus::new("inproc");
    links.push(Link {
        name: "inproc",
        publisher: inproc.clone(),
        subscriber: inproc,
        _keep: Vec::new(),
    });
    let udpm = |port: u16| format!("udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=4194304");
    if cfg!(feature = "lcm") {
        let url = udpm(port);
        links.push(Link {
            name: "lcm udpm",
            publisher: bus::open(&url)?,
            subscriber: bus::open(&url)?,
            _keep: Vec::new(),
        });
    } else {
        missing.push("lcm udpm (--features lcm)");
    }
    if !cfg!(feature = "zenoh") {
        missing.push("zenoh and the bridge (--features zenoh)");
        return Ok((links, missing));
    }
    let endpoint = format!("tcp/127.0.0.1:{}", port + 1);
    let router = zenoh_router(&endpoint)?;
    let client = |robot: &str| {
        bus::open(&format!(
            "zenoh://{}?robot={robot}",
            endpoint.trim_start_matches("tcp/")
        ))
    };
    links.push(Link {
        name: "zenoh (2 clients, router)",
        publisher: client("bench")?,
        subscriber: client("bench")?,
        _keep: vec![router],
    });
    let peer = format!("tcp/127.0.0.1:{}", port + 3);
    links.push(Link {
        name: "zenoh (2 peers, direct)",
        publisher: bus::open(&format!("zenoh://?listen={peer}&robot=bench-peer"))?,
        subscriber: bus::open(&format!(
            "zenoh://?mode=peer&connect={peer}&robot=bench-peer"
        ))?,
        _keep: Vec::new(),
    });
    if cfg!(feature = "lcm") {
        let url = udpm(port + 2);
        let (lcm_pub, lcm_bridge) = (bus::open(&url)?, bus::open(&url)?);
        let (zenoh_bridge, zenoh_sub) = (client("bench-bridge")?, client("bench-bridge")?);
        let bridge = bus::bridge::Bridge::start(lcm_bridge, zenoh_bridge, ".*")?;
        links.push(Link {
            name: "udpm -> bridge -> zenoh",
            publisher: lcm_pub,
            subscriber: zenoh_sub,
            _keep: vec![Box::new(bridge)],
        });
    }
    Ok((links, missing))
}

#[cfg(feature = "zenoh")]
fn zenoh_router(endpoint: &str) -> anyhow::Result<Box<dyn Any>> {
    use anyhow::Context;

    let router = bus::zenoh::Router::start(&[endpoint.to_owned()], None)
        .with_context(|| format!("starting a Zenoh router on {endpoint}"))?;
    Ok(Box::new(router))
}

#[cfg(not(feature = "zenoh"))]
fn zenoh_router(_: &str) -> anyhow::Result<Box<dyn Any>> {
    bail!("built without the zenoh feature")
}

fn us(samples: &[u64], q: f64) -> f64 {
    quantile(samples, q).map_or(f64::NAN, |ns| ns as f64 / 1000.0)
}

fn row(transport: &str, payload: &str, l: &Latency) -> String {
    format!(
        "{transport:<26} {payload:<22} {:>10.1} {:>10.1} {:>6}",
        us(&l.samples_ns, 0.5),
        us(&l.samples_ns, 0.99),
        l.lost
    )
}

fn rate(t: &Throughput) -> (f64, f64) {
    let secs = t.elapsed_ns as f64 / 1e9;
    let per_s = if secs > 0.0 {
        t.received as f64 / secs
    } else {
        f64::NAN
    };
    (per_s, per_s * FRAME as f64 / 1e6)
}

fn p50(l: &Latency) -> f64 {
    us(&l.samples_ns, 0.5)
}

fn verdict(met: bool) -> &'static str {
    if met {
        "met"
    } else {
        "NOT met"
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let messages = args.messages.unwrap_or(if args.quick { 200 } else { 1000 });
    if messages == 0 {
        bail!("--messages must be at least 1");
    }
    if args.port > u16::MAX - 3 {
        bail!("--port must leave room for three more ports");
    }
    let frames_paced = if args.quick { 90 } else { 300 };
    let small = joint_state_size()?;
    let (links, missing) = links(args.port)?;
    let mut measured = Vec::new();
    for link in &links {
        tracing::info!("measuring {}", link.name);
        let (p, s) = (&*link.publisher, &*link.subscriber);
        measured.push(Measured {
            name: link.name,
            small: transport::latency(p, s, small, messages, 20)?,
            frame: transport::latency(p, s, FRAME, messages / 4 + 1, 5)?,
            throughput: transport::throughput(p, s, FRAME, messages / 2 + 1, FRAME_WINDOW)?,
            paced: transport::paced(p, s, FRAME, CAMERA_HZ, frames_paced)?,
        });
    }

    println!(
        "selfother bench buses: {messages} latency samples ({} for frames), loopback, ports {}-{}",
        messages / 4 + 1,
        args.port,
        args.port + 3
    );
    println!(
        "{:<26} {:<22} {:>10} {:>10} {:>6}",
        "bus", "payload", "p50 (µs)", "p99 (µs)", "lost"
    );
    let small_label = format!("JOINT_STATE ({small} B)");
    for m in &measured {
        println!("{}", row(m.name, &small_label, &m.small));
        println!("{}", row(m.name, "CAMERA_RGB (921,600 B)", &m.frame));
    }
    println!();
    println!(
        "{:<26} {:>12} {:>10} {:>22}",
        "bus", "frames/s", "MB/s", "30 Hz frames arrived"
    );
    for m in &measured {
        let (fps, mbs) = rate(&m.throughput);
        println!(
            "{:<26} {fps:>12.1} {mbs:>10.1} {:>22}",
            m.name,
            format!("{} of {}", m.paced.received, m.paced.sent)
        );
    }
    let find = |name: &str| measured.iter().find(|m| m.name.starts_with(name));
    println!();
    for zenoh in ["zenoh (2 clients", "zenoh (2 peers"] {
        if let (Some(z), Some(u)) = (find(zenoh), find("lcm udpm")) {
            let r = p50(&z.small) / p50(&u.small);
            println!(
                "goal: {} within 2x of LCM udpm latency for small messages: p50 {:.1} / {:.1} µs = {r:.2}x — {}",
                z.name,
                p50(&z.small),
                p50(&u.small),
                verdict(r <= 2.0)
            );
        }
    }
    if let Some(z) = find("zenoh") {
        println!(
            "goal: 30 Hz frames with zero loss over Zenoh: {} of {} — {}",
            z.paced.received,
            z.paced.sent,
            verdict(z.paced.received == z.paced.sent)
        );
    }
    if let (Some(b), Some(z), Some(u)) = (find("udpm -> bridge"), find("zenoh"), find("lcm udpm")) {
        // The bridge's path is udpm then Zenoh: what it adds is the rest.
        let added = p50(&b.small) - p50(&z.small) - p50(&u.small);
        println!(
            "goal: the bridge adds < 1 ms p50: {:.1} - {:.1} (zenoh) - {:.1} (udpm) = {added:.1} µs — {}",
            p50(&b.small),
            p50(&z.small),
            p50(&u.small),
            verdict(added < 1000.0)
        );
    }
    for m in missing {
        println!("not measured: {m}");
    }
    Ok(())
}

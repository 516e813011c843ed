//! The Zenoh backend against real Zenoh sessions on loopback: a router of our own, clients that
//! reach each other only through it, peers linked directly, and the errors bad input gets.
//!
//! Every test starts its own router on an ephemeral port (`tcp/127.0.0.1:0`) and uses its own
//! robot name, so tests running in parallel cannot hear each other. Waits are generous and
//! never assert on timing.

#![cfg(feature = "zenoh")]

use std::sync::mpsc;
use std::time::Duration;

use bus::conformance::{self, collect, WAIT};
use bus::zenoh::Router;
use bus::{Bus, BusError, ZenohBus};

/// A loopback endpoint on a port that was free a moment ago.
fn free_endpoint() -> String {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    format!("tcp/127.0.0.1:{port}")
}

/// A router on a free loopback port, and the endpoint clients connect to.
fn router() -> (Router, String) {
    let endpoint = free_endpoint();
    let router = Router::start(std::slice::from_ref(&endpoint), None).expect("router");
    assert_eq!(router.listen(), std::slice::from_ref(&endpoint));
    (router, endpoint)
}

fn client(endpoint: &str, robot: &str) -> ZenohBus {
    ZenohBus::open(&format!(
        "zenoh://?mode=client&connect={endpoint}&robot={robot}"
    ))
    .expect("client")
}

#[test]
fn two_clients_through_a_router_conform() {
    let (_router, endpoint) = router();
    let (a, b) = (client(&endpoint, "conf-a"), client(&endpoint, "conf-a"));
    conformance::all(&a, &b, "ZC_");
}

#[test]
fn one_session_hears_itself_and_conforms() {
    let (_router, endpoint) = router();
    let bus = client(&endpoint, "conf-self");
    conformance::all(&bus, &bus, "");
}

#[test]
fn two_peers_linked_directly_conform() {
    let endpoint = free_endpoint();
    let a = ZenohBus::open(&format!("zenoh://?listen={endpoint}&robot=conf-peers")).unwrap();
    let b = ZenohBus::open(&format!(
        "zenoh://?mode=peer&connect={endpoint}&robot=conf-peers"
    ))
    .unwrap();
    // A peer links in the background: until then, what a publishes reaches nobody.
    linked(&a, &b);
    conformance::all(&a, &b, "ZP_");
}

#[test]
fn a_subscription_is_routed_once_subscribe_returns() {
    // Subscriptions come and go (a wide one dropped, a new one made); the router's view must
    // have caught up with both by the time subscribe returns, or the publish below is lost.
    let (_router, endpoint) = router();
    let (a, b) = (client(&endpoint, "churn"), client(&endpoint, "churn"));
    for i in 0..200 {
        let (wide, _) = collect(&b, "WIDE_.*");
        assert!(a.wait_for_subscribers("WIDE_X", WAIT).unwrap());
        drop(wide);
        let channel = format!("C{i}");
        let (_sub, rx) = collect(&b, &channel);
        assert!(a.wait_for_subscribers(&channel, WAIT).unwrap());
        a.publish(&channel, b"x").unwrap();
        assert!(rx.recv_timeout(WAIT).is_ok(), "message {i} lost");
    }
}

#[test]
fn robots_do_not_hear_each_other() {
    let (_router, endpoint) = router();
    let (tiago, other) = (client(&endpoint, "r1"), client(&endpoint, "r2"));
    let listener = client(&endpoint, "r1");
    let (_sub, rx) = collect(&listener, ".*");
    assert!(tiago.wait_for_subscribers("BELIEF", WAIT).unwrap());
    assert!(!other
        .wait_for_subscribers("BELIEF", Duration::from_millis(300))
        .unwrap());
    other.publish("BELIEF", b"other robot").unwrap();
    tiago.publish("BELIEF", b"mine").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"mine");
    assert!(rx.recv_timeout(Duration::from_millis(500)).is_err());
}

#[test]
fn commands_are_never_dropped_and_frames_stay_in_order_under_load() {
    let (_router, endpoint) = router();
    let (a, b) = (client(&endpoint, "qos"), client(&endpoint, "qos"));
    let (tx, rx) = mpsc::channel();
    let slow = tx.clone();
    let _frames = b
        .subscribe(
            "CAMERA_RGB",
            Box::new(move |m: &bus::Received| {
                // A slow consumer of frames: the queue behind it grows.
                std::thread::sleep(Duration::from_millis(2));
                let _ = slow.send(("CAMERA_RGB", m.data[0]));
            }),
        )
        .unwrap();
    let _cmds = b
        .subscribe(
            "ARM_VELOCITY_CMD",
            Box::new(move |m: &bus::Received| {
                let _ = tx.send(("ARM_VELOCITY_CMD", m.data[0]));
            }),
        )
        .unwrap();
    for channel in ["CAMERA_RGB", "ARM_VELOCITY_CMD"] {
        assert!(a.wait_for_subscribers(channel, WAIT).unwrap());
    }
    let mut frame = vec![0u8; 921_600];
    for i in 0..100u8 {
        frame[0] = i;
        a.publish("CAMERA_RGB", &frame).unwrap();
        a.publish("ARM_VELOCITY_CMD", &[i]).unwrap();
    }
    let (mut cmds, mut frames) = (Vec::new(), Vec::new());
    while cmds.len() < 100 {
        match rx.recv_timeout(WAIT) {
            Ok(("ARM_VELOCITY_CMD", i)) => cmds.push(i),
            Ok((_, i)) => frames.push(i),
            Err(e) => panic!("commands lost: {} of 100 arrived ({e})", cmds.len()),
        }
    }
    while let Ok((_, i)) = rx.recv_timeout(Duration::from_secs(2)) {
        frames.push(i);
    }
    assert_eq!(
        cmds,
        (0..100).collect::<Vec<u8>>(),
        "commands in order, all"
    );
    assert!(
        frames.windows(2).all(|w| w[0] < w[1]),
        "frames in order, none twice: {frames:?}"
    );
    eprintln!(
        "{} of 100 frames arrived beside 100 of 100 commands",
        frames.len()
    );
}

#[test]
fn a_client_started_before_its_router_finds_it() {
    // The client first, then the router on the port it waits for.
    let endpoint = free_endpoint();
    let early = std::thread::spawn({
        let endpoint = endpoint.clone();
        move || client(&endpoint, "early")
    });
    std::thread::sleep(Duration::from_millis(1500));
    let _router = Router::start(std::slice::from_ref(&endpoint), None).unwrap();
    let early = early.join().unwrap();
    let late = client(&endpoint, "early");
    let (_sub, rx) = collect(&early, "HELLO");
    assert!(late.wait_for_subscribers("HELLO", WAIT).unwrap());
    late.publish("HELLO", b"x").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"x");
}

#[test]
fn clients_find_their_router_again_after_it_restarts() {
    let (router, endpoint) = router();
    let (a, b) = (client(&endpoint, "restart"), client(&endpoint, "restart"));
    let (_sub, rx) = collect(&b, "AFTER");
    assert!(a.wait_for_subscribers("AFTER", WAIT).unwrap());
    a.publish("AFTER", b"before").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"before");
    drop(router);
    // While it is away, publishing is not an error (the message goes nowhere).
    a.publish("AFTER", b"lost").unwrap();
    let _router = Router::start(std::slice::from_ref(&endpoint), None).unwrap();
    // Both clients reconnect, b's subscription is declared again, a's messages reach it.
    assert!(
        a.wait_for_subscribers("AFTER", Duration::from_secs(60))
            .unwrap(),
        "the subscription never came back"
    );
    a.publish("AFTER", b"again").unwrap();
    loop {
        match rx
            .recv_timeout(WAIT)
            .expect("nothing after the restart")
            .1
            .as_slice()
        {
            b"again" => break,
            other => assert_eq!(other, b"lost"),
        }
    }
}

#[test]
fn everything_works_inside_an_actix_arbiter() {
    // actix runs each arbiter on a tokio current-thread runtime, where Zenoh's blocking calls
    // panic unless the bus keeps them off it: open, subscribe, wait, publish, drop, close.
    let (_router, endpoint) = router();
    actix::System::new().block_on(async move {
        let (a, b) = (client(&endpoint, "actix"), client(&endpoint, "actix"));
        let (sub, rx) = collect(&b, "IN_ACTIX");
        assert!(a.wait_for_subscribers("IN_ACTIX", WAIT).unwrap());
        a.publish("IN_ACTIX", b"x").unwrap();
        assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"x");
        drop(sub);
        drop((a, b));
    });
}

#[test]
fn bad_urls_and_channels_are_clear_errors() {
    for (url, needle) in [
        ("zenoh://?mode=boss", "mode must be"),
        (
            "zenoh://?config=/nonexistent/z.json5",
            "/nonexistent/z.json5",
        ),
        ("zenoh://?connect=udp/1.2.3.4:7447", "not tcp/HOST:PORT"),
    ] {
        let e = ZenohBus::open(url).err().expect(url).to_string();
        assert!(e.contains(needle), "{url}: {e}");
    }
    let (_router, endpoint) = router();
    let bus = client(&endpoint, "bad");
    for channel in ["", "A*", "a//b"] {
        assert!(
            matches!(bus.publish(channel, b"x"), Err(BusError::BadChannel { .. })),
            "{channel:?}"
        );
    }
    assert!(matches!(
        bus.subscribe("(", Box::new(|_| {})),
        Err(BusError::BadPattern { .. })
    ));
}

/// Waits until what `a` publishes reaches `b` (a peer's links come up in the background).
fn linked(a: &dyn Bus, b: &dyn Bus) {
    let (_probe, rx) = collect(b, "LINK_PROBE");
    for _ in 0..100 {
        a.publish("LINK_PROBE", b"?").unwrap();
        if rx.recv_timeout(Duration::from_millis(100)).is_ok() {
            return;
        }
    }
    panic!("the two sessions never linked");
}

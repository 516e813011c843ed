//! `selfother monitor --headless` watching real processes: a mirror trial over LCM udpm (every
//! actor, the phases, p_self and the verdict as they come, garbage counted, then every actor
//! stale once the processes are killed without a word), and an actor over Zenoh through a
//! router (seen, then stale when killed). What is checked is the text of the screen it prints.

mod support;

use std::time::Duration;

#[cfg(any(feature = "lcm", feature = "zenoh"))]
use support::Proc;

/// The newest screen a headless monitor printed.
#[cfg(any(feature = "lcm", feature = "zenoh"))]
fn last_screen(monitor: &Proc) -> String {
    let text = monitor.text();
    let at = text.rfind("selfother monitor  ").unwrap_or(0);
    text[at..].to_owned()
}

/// The screen's row for `actor` in the actors table.
#[cfg(any(feature = "lcm", feature = "zenoh"))]
fn actor_row(screen: &str, actor: &str) -> String {
    screen
        .lines()
        .find(|l| l.starts_with(&format!("│{actor} ")))
        .unwrap_or_else(|| panic!("no row for {actor} in\n{screen}"))
        .to_owned()
}

#[cfg(any(feature = "lcm", feature = "zenoh"))]
fn monitor(bus: &str) -> Proc {
    Proc::selfother(
        "monitor",
        &[
            "monitor",
            "--bus",
            bus,
            "--headless",
            "--every",
            "0.25",
            "--stale",
            "1.5",
        ],
        &[],
    )
}

#[cfg(feature = "lcm")]
#[test]
fn a_trial_over_udpm_its_verdict_and_its_actors_going_silent() {
    use support::ACTORS;

    let url = support::lcm_url(support::port());
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("monitor_udpm");
    std::fs::create_dir_all(&d).unwrap();
    let launch = d.join("trial.toml");
    // The simulator goes on after the verdict: the test ends the run by killing it all.
    let text = support::mirror_trial_launch(&url, false, &["--duration", "120"]);
    std::fs::write(&launch, text).unwrap();

    let mut monitor = monitor(&url);
    assert!(
        monitor.until("no SELF_EVIDENCE heard yet", Duration::from_secs(30)),
        "{}",
        monitor.text()
    );
    let mut launcher = Proc::selfother("launch", &["launch", launch.to_str().unwrap()], &[]);
    assert!(
        monitor.until("evidence: phase accumulating", Duration::from_secs(300)),
        "{}\n{}",
        monitor.text(),
        launcher.text()
    );
    let lcm = bus::open(&url).unwrap();
    lcm.publish("ACTOR_STATUS", b"\x00garbage, not an LCM message")
        .unwrap();
    assert!(
        monitor.until("evidence: verdict self", Duration::from_secs(300)),
        "{}\n{}",
        monitor.text(),
        launcher.text()
    );
    std::thread::sleep(Duration::from_millis(600));
    let running = last_screen(&monitor);
    assert!(running.contains("verdict self after "), "{running}");
    assert!(running.contains("p_self 0.9"), "{running}");
    assert!(running.contains("1 undecodable"), "{running}");
    for a in ACTORS.iter().chain(&["sim"]) {
        let row = actor_row(&running, a);
        assert!(
            row.contains("running") || row.contains("degraded"),
            "{a}: {row}\n{running}"
        );
        // Counters and their rates while heard.
        assert!(row.contains("/s"), "{a}: {row}\n{running}");
    }
    for channel in ["CAMERA_RGB", "JOINT_STATE", "BELIEF", "SELF_EVIDENCE"] {
        assert!(
            running
                .lines()
                .any(|l| l.starts_with(&format!("│{channel} "))),
            "{channel}\n{running}"
        );
    }

    // Killed without a word: every actor goes stale.
    launcher.kill();
    assert!(
        monitor.until("perception@", Duration::from_secs(1))
            && monitor.until("went silent (stale)", Duration::from_secs(10)),
        "{}",
        monitor.text()
    );
    std::thread::sleep(Duration::from_secs(1));
    let silent = last_screen(&monitor);
    for a in ACTORS.iter().chain(&["sim"]) {
        let row = actor_row(&silent, a);
        assert!(row.contains("STALE"), "{a}: {row}\n{silent}");
    }
    assert!(monitor.interrupt().success(), "{}", monitor.text());
}

#[cfg(feature = "zenoh")]
#[test]
fn an_actor_over_zenoh_seen_through_a_router_then_stale() {
    let endpoint = format!("127.0.0.1:{}", support::port());
    let url = format!("zenoh://{endpoint}");
    let _router = Proc::selfother(
        "router",
        &["router", "--listen", &format!("tcp/{endpoint}")],
        &[],
    );
    let mut monitor = monitor(&url);
    let mut actor = Proc::selfother(
        "perception",
        &[
            "actor",
            "perception",
            "--bus",
            &url,
            "--heartbeat-ms",
            "200",
        ],
        &[],
    );
    assert!(
        monitor.until("perception@", Duration::from_secs(60))
            && monitor.until(" is up", Duration::from_secs(1)),
        "{}\n{}",
        monitor.text(),
        actor.text()
    );
    std::thread::sleep(Duration::from_millis(800));
    let up = last_screen(&monitor);
    assert!(actor_row(&up, "perception").contains("running"), "{up}");
    assert!(up.lines().next().unwrap().ends_with(&url), "{up}");
    actor.kill();
    assert!(
        monitor.until("perception@", Duration::from_secs(1))
            && monitor.until("went silent (stale)", Duration::from_secs(10)),
        "{}",
        monitor.text()
    );
    std::thread::sleep(Duration::from_millis(500));
    let silent = last_screen(&monitor);
    assert!(
        actor_row(&silent, "perception").contains("STALE"),
        "{silent}"
    );
    assert!(monitor.interrupt().success(), "{}", monitor.text());
}

/// A tmux server of this test's own (its socket named after the test process), killed when
/// dropped.
struct Tmux(String);

impl Tmux {
    fn run(&self, args: &[&str]) -> std::process::Output {
        std::process::Command::new("tmux")
            .args(["-L", &self.0])
            .args(args)
            .output()
            .expect("tmux runs")
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

#[test]
fn on_a_terminal_it_draws_and_q_quits() {
    if std::process::Command::new("tmux")
        .arg("-V")
        .output()
        .is_err()
    {
        println!("SKIPPED: no tmux on this machine to give the monitor a terminal");
        return;
    }
    let tmux = Tmux(format!("selfother-monitor-{}", std::process::id()));
    let command = format!("{} monitor --bus inproc", env!("CARGO_BIN_EXE_selfother"));
    let started = tmux.run(&[
        "new-session",
        "-d",
        "-s",
        "m",
        "-x",
        "100",
        "-y",
        "30",
        &command,
    ]);
    assert!(started.status.success(), "{started:?}");
    let screen = || {
        String::from_utf8_lossy(&tmux.run(&["capture-pane", "-p", "-t", "m"]).stdout).into_owned()
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    while !screen().contains("no SELF_EVIDENCE heard yet") {
        assert!(
            std::time::Instant::now() < deadline,
            "never drawn:\n{}",
            screen()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(screen().starts_with("selfother monitor  "), "{}", screen());
    assert!(tmux.run(&["send-keys", "-t", "m", "q"]).status.success());
    // q ends the monitor, and with it the session (has-session fails).
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while tmux.run(&["has-session", "-t", "m"]).status.success() {
        assert!(
            std::time::Instant::now() < deadline,
            "q did not quit:\n{}",
            screen()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

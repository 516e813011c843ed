//! `selfother router [--listen ENDPOINT]... [--config FILE]`: a Zenoh router in this process
//! (a session in router mode; no zenohd needed). Clients that can reach only the router reach
//! each other through it. TLS and access control come from the Zenoh JSON5 file `--config`
//! (see `docs/zenoh/`). Runs until SIGINT or SIGTERM.

use std::path::PathBuf;

/// Where the router listens unless told otherwise: every interface, Zenoh's usual port.
#[cfg(feature = "zenoh")]
pub const DEFAULT_LISTEN: &str = "tcp/0.0.0.0:7447";

#[derive(clap::Args)]
pub struct Args {
    /// A Zenoh endpoint to listen on (`tcp/0.0.0.0:7447`, `tls/198.18.0.1:7447`); repeatable.
    /// Without it: tcp/0.0.0.0:7447, unless the config file lists endpoints.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// A Zenoh JSON5 configuration file (TLS certificates, access control, …); multicast
    /// scouting stays off, as for a bus URL.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

#[cfg(feature = "zenoh")]
pub fn run(a: Args) -> anyhow::Result<()> {
    use std::sync::atomic::Ordering;
    use std::time::Duration;

    use anyhow::Context;

    let listen = match (a.listen.is_empty(), &a.config) {
        (true, None) => vec![DEFAULT_LISTEN.to_owned()],
        _ => a.listen,
    };
    let stop = super::stop_on_signals()?;
    let router = bus::zenoh::Router::start(&listen, a.config.as_deref())
        .context("starting the Zenoh router")?;
    let config = a
        .config
        .map(|c| format!(" (config {})", c.display()))
        .unwrap_or_default();
    eprintln!(
        "[router] Zenoh router {} listening on {}{config}; SIGINT or SIGTERM stops it",
        router.zid(),
        if listen.is_empty() {
            "the config file's endpoints".to_owned()
        } else {
            listen.join(", ")
        },
    );
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(100));
    }
    drop(router);
    eprintln!("[router] stopped");
    Ok(())
}

#[cfg(not(feature = "zenoh"))]
pub fn run(_: Args) -> anyhow::Result<()> {
    anyhow::bail!("`selfother router` needs the 'zenoh' backend, but this binary was built without it (rebuild with `--features zenoh`)")
}

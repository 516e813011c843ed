//! `selfother launch FILE [--host NAME]`: start the launch file's nodes as child processes and
//! supervise them (see `launch::supervisor`).

use std::path::PathBuf;

use anyhow::{bail, Context};

use crate::launch::{supervise, LaunchFile, Outcome};

#[derive(clap::Args)]
pub struct Args {
    /// The launch file (`launch/*.toml`).
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Start the nodes of this host (without it: the nodes that name no host).
    #[arg(long)]
    host: Option<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let file = LaunchFile::load(&a.file)?;
    let nodes = file.nodes_for(a.host.as_deref());
    if nodes.is_empty() {
        bail!(
            "{} has no nodes for {}",
            a.file.display(),
            a.host
                .as_deref()
                .map_or("this launch (no --host)".to_owned(), |h| format!(
                    "host '{h}'"
                ))
        );
    }
    let exe = std::env::current_exe().context("finding the selfother binary")?;
    let stop = super::stop_on_signals()?;
    match supervise(&file, &nodes, &exe.to_string_lossy(), &stop) {
        Outcome::Finished | Outcome::Stopped => Ok(()),
        Outcome::RequiredEnded { node, status } if status == "exit status: 0" => {
            eprintln!("[launch] required node {node} finished; stopped the others");
            Ok(())
        }
        Outcome::RequiredEnded { node, status } => {
            bail!("required node {node} ended ({status}); stopped the others")
        }
        Outcome::Failed(nodes) => bail!("nodes failed: {}", nodes.join(", ")),
    }
}

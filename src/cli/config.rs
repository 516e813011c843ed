//! `selfother config [FILE]`: print every algorithm parameter with its default, or check a
//! configuration file and print it with the defaults filled in.

use std::path::PathBuf;

use actors::config::Config;
use anyhow::Context;

#[derive(clap::Args)]
pub struct Args {
    /// A TOML configuration to check (without it: print the defaults).
    #[arg(value_name = "FILE")]
    file: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let config = match &a.file {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Config::from_toml(&text).with_context(|| format!("in {}", path.display()))?
        }
        None => Config::default(),
    };
    use std::io::Write;
    // Written, not printed: a closed pipe (`| head`) is an error, not a panic.
    write!(std::io::stdout().lock(), "{}", config.to_toml())?;
    Ok(())
}

//! `selfother config [FILE]`: print every algorithm parameter with its default, or check a
//! configuration file and print it with the defaults filled in.

use std::path::{Path, PathBuf};

use actors::config::Config;
use anyhow::Context;

#[derive(clap::Args)]
pub struct Args {
    /// A TOML configuration to check (without it: print the defaults).
    #[arg(value_name = "FILE")]
    file: Option<PathBuf>,
}

/// The configuration in `file`, checked, or the defaults.
pub fn load(file: Option<&Path>) -> anyhow::Result<Config> {
    Ok(match file {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Config::from_toml(&text).with_context(|| format!("in {}", path.display()))?
        }
        None => Config::default(),
    })
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let config = load(a.file.as_deref())?;
    use std::io::Write;
    // Written, not printed: a closed pipe (`| head`) is an error, not a panic.
    write!(std::io::stdout().lock(), "{}", config.to_toml())?;
    Ok(())
}

/// The contingency classifier: the weights in `file`, or the shipped ones
/// (`actors/data/contingency.json`, built into the binary; `selfother train-contingency`
/// regenerates them).
pub fn load_contingency(
    file: Option<&Path>,
) -> anyhow::Result<actors::contingency::ContingencyModel> {
    use actors::contingency::ContingencyModel;
    match file {
        Some(path) => {
            let f =
                std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
            ContingencyModel::load(std::io::BufReader::new(f))
                .with_context(|| format!("reading the classifier in {}", path.display()))
        }
        None => Ok(ContingencyModel::shipped()?),
    }
}

/// The algorithms' parameters and the classifier, as every command that runs actors takes them.
#[derive(clap::Args)]
pub struct AlgorithmArgs {
    /// Algorithm parameters (TOML, as `selfother config` prints).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Contingency classifier weights (default: the shipped ones).
    #[arg(long, value_name = "FILE")]
    pub contingency: Option<PathBuf>,
}

impl AlgorithmArgs {
    /// The configuration and the classifier these arguments name.
    pub fn load(&self) -> anyhow::Result<(Config, actors::contingency::ContingencyModel)> {
        Ok((
            load(self.config.as_deref())?,
            load_contingency(self.contingency.as_deref())?,
        ))
    }
}

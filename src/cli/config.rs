//! `selfother config [FILE]`: print every algorithm parameter with its default, or check a
//! configuration file and print it with the defaults filled in.

use std::path::{Path, PathBuf};

use actors::config::Config;
use anyhow::Context;

#[derive(clap::Args)]
pub struct Args {
    /// A TOML configuration to check (without it: print the defaults of `--rules`).
    #[arg(value_name = "FILE", conflicts_with = "rules")]
    file: Option<PathBuf>,
    /// Whose rules: ours (the defaults) or the paper's (every departure of the README's table
    /// that is a parameter set back).
    #[arg(long, value_enum, default_value = "ours")]
    rules: Rules,
}

/// Which rules a run follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Rules {
    /// Our defaults (README, "Where we depart from the paper").
    Ours,
    /// The paper's rules: `actors::config::Config::paper`.
    Paper,
}

impl Rules {
    pub fn config(self) -> Config {
        match self {
            Rules::Ours => Config::default(),
            Rules::Paper => Config::paper(),
        }
    }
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
    let config = match a.file {
        Some(f) => load(Some(&f))?,
        None => a.rules.config(),
    };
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
    /// Algorithm parameters (TOML, as `selfother config` prints; missing fields take our
    /// defaults).
    #[arg(long, value_name = "FILE", conflicts_with = "rules")]
    pub config: Option<PathBuf>,
    /// Our rules (the defaults) or the paper's, without a file (`selfother config --rules
    /// paper` prints them).
    #[arg(long, value_enum, default_value = "ours")]
    pub rules: Rules,
    /// Contingency classifier weights (default: the shipped ones).
    #[arg(long, value_name = "FILE")]
    pub contingency: Option<PathBuf>,
}

impl AlgorithmArgs {
    /// The configuration and the classifier these arguments name.
    pub fn load(&self) -> anyhow::Result<(Config, actors::contingency::ContingencyModel)> {
        let config = match &self.config {
            Some(f) => load(Some(f))?,
            None => self.rules.config(),
        };
        Ok((config, load_contingency(self.contingency.as_deref())?))
    }
}

#[derive(clap::Subcommand)]
pub enum Bench {}

pub fn run(b: Bench) -> anyhow::Result<()> {
    match b {}
}

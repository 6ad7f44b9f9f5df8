//! `gaitgap bench bridge`: lockstep ticks per second through the bridge, per wait strategy, against a pure-Python
//! in-process loop that steps the same model with the same PD law.

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Bridge round trips against an in-process Python loop.
    Bridge,
}

pub fn run(_which: &BenchCommand) -> anyhow::Result<()> {
    anyhow::bail!("not yet")
}

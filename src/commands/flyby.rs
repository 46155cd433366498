//! `erasure flyby`, `flyby-grid`, `flyby-map`, `ferrers-fit`. Owned by the flyby work (H4).

use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct FlybyArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct GridArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct FerrersFitArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn execute_flyby(args: FlybyArgs) -> anyhow::Result<()> {
    anyhow::bail!("`flyby` is not implemented yet ({args:?})")
}

pub fn execute_grid(args: GridArgs) -> anyhow::Result<()> {
    anyhow::bail!("`flyby-grid` is not implemented yet ({args:?})")
}

pub fn execute_map(args: MapArgs) -> anyhow::Result<()> {
    anyhow::bail!("`flyby-map` is not implemented yet ({args:?})")
}

pub fn execute_ferrers_fit(args: FerrersFitArgs) -> anyhow::Result<()> {
    anyhow::bail!("`ferrers-fit` is not implemented yet ({args:?})")
}

//! `appeal projection serve`: plan projection for an execution layer in another process.
//!
//! Loads the map, the execution layer's configuration and the model once and answers projection
//! requests on zenoh (appeal-zenoh's `projection` module: a queryable at `appeal/projection`
//! under the namespace, JSON requests) until Ctrl-C. `appeal run --projection remote` sends them.

use super::common::{load_agent, load_sim};
use super::zenoh_args::{PROJECTION_ENDPOINT, ZenohArgs, interrupt_flag};
use anyhow::Context;
use appeal_agent::World;
use appeal_lab::Scenario;
use appeal_zenoh::projection::fingerprint;
use appeal_zenoh::{ProjectionService, serve_projection};
use std::path::PathBuf;
use std::sync::Arc;

/// Plan projection as a service on zenoh.
#[derive(Debug, clap::Args)]
pub struct ProjectionArgs {
    #[command(subcommand)]
    pub command: ProjectionCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum ProjectionCommand {
    /// Answer projection requests of `appeal run --projection remote` on zenoh. Listens on
    /// tcp/127.0.0.1:7448 unless told otherwise.
    Serve(ProjectionServeArgs),
}

#[derive(Debug, clap::Args)]
pub struct ProjectionServeArgs {
    /// The learned cost model the runs project with (the file they pass as --model).
    #[arg(long, value_name = "MODEL.json")]
    pub model: PathBuf,
    /// The map the runs drive on (ROS map_server YAML). Without it: the bundled generated office.
    #[arg(long, value_name = "MAP.yaml")]
    pub map: Option<PathBuf>,
    /// Seed of the generated office (without --map).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub office_seed: u64,
    /// The runs' robot (SIM.toml): its limits shape the execution layer's configuration.
    #[arg(long, value_name = "SIM.toml")]
    pub sim: Option<PathBuf>,
    /// The runs' execution-layer configuration (AGENT.toml).
    #[arg(long, value_name = "AGENT.toml")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

pub fn run(args: ProjectionArgs) -> anyhow::Result<()> {
    match args.command {
        ProjectionCommand::Serve(a) => serve(a),
    }
}

fn serve(args: ProjectionServeArgs) -> anyhow::Result<()> {
    let bytes = std::fs::read(&args.model)
        .with_context(|| format!("cannot read {}", args.model.display()))?;
    let model = super::policy::load_model(&args.model)?;
    let sim = load_sim(args.sim.as_deref(), None)?;
    let agent = load_agent(args.config.as_deref())?;
    // The world as `appeal run` builds it for the same map, robot and configuration.
    let world = match &args.map {
        Some(map) => {
            let grid = appeal_map::load_map(map)?.grid;
            super::common::warn_about_map(map, &grid);
            Arc::new(
                World::new(grid, agent.for_robot(sim.robot.limits()))
                    .with_context(|| format!("cannot set up the world of {}", map.display()))?,
            )
        }
        None => {
            Scenario::generated(args.office_seed, sim, agent)
                .context("cannot generate the default office")?
                .world
        }
    };
    let service = ProjectionService::new(world, model, fingerprint(&bytes));
    let session = args.zenoh.session(Some(PROJECTION_ENDPOINT), None).open()?;
    let keys = args.zenoh.keys()?;
    let stop = interrupt_flag("the projection server")?;
    eprintln!(
        "serving projection on `{}` with {} (Ctrl-C stops)",
        keys.projection(),
        args.model.display()
    );
    let report = serve_projection(&session, &keys, &service, &stop, |answer, took| {
        if let Err(e) = answer {
            eprintln!("refused a request ({} µs): {e}", took.as_micros());
        }
    })?;
    eprintln!(
        "projection server: {} requests answered, {} refused",
        report.answered, report.refused
    );
    Ok(())
}

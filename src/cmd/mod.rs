//! One module per verb. Each defines its clap `Args` and a `run` function.

use clap::{Parser, Subcommand};

mod collect;
mod common;
mod drive;
mod errands;
mod experiment;
mod experiment_robot;
mod learn;
mod learning_curve;
mod log;
mod map;
mod map_build;
mod map_generate;
mod map_goals;
mod map_variant;
mod model;
mod online;
mod plan;
mod policy;
mod projection;
mod record;
mod replay;
mod robot;
mod run;
mod serve;
mod stress;
mod stress_faults;
mod zenoh_args;

/// APPEAL: a mobile robot that navigates faster because it projects its own plans.
///
/// A three-layer robot controller (behaviour, execution, deliberation) after Belker, Hammel and
/// Hertzberg, "Plan Projection under the APPEAL Robot Control Architecture". It runs a simulated
/// Pioneer-class robot on real building maps, learns how long its navigation actions take, and uses
/// those models to pick better intermediate target points while it drives.
#[derive(Debug, Parser)]
#[command(name = "appeal", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The bundled demo: the paper's Experiment 2 on the generated office, start to finish.
    Demo(experiment::DemoArgs),
    /// Run an experiment file (experiments/*.toml): collect, learn, evaluate the methods, test.
    Experiment(experiment::ExperimentArgs),
    /// Execute navigation tasks through the full execution layer: summary, execution log, plan
    /// trees and a trajectory picture.
    Run(run::RunArgs),
    /// Collect training data: random goals and random expansions, one CSV row per ApproachPoint.
    Collect(collect::CollectArgs),
    /// PROJ's gain over DEFAULT by the examples learned from: offline (RANDOM collection)
    /// against online (learning while working), with p-values, a CSV and a plot.
    LearningCurve(learning_curve::LearningCurveArgs),
    /// Learn a model tree from a data set and print it as rules.
    Learn(learn::LearnArgs),
    /// Show or evaluate a saved model tree.
    Model(model::ModelArgs),
    /// Look at a map: sizes, main axes, passage segmentation (info), pictures (render); make one
    /// (generate, build), goals for one (goals) and variants of one (variant).
    Map(map::MapArgs),
    /// Plan an optimal path with the MDP planner (MDPgoto's policy), or check the planner
    /// against MovingAI grid benchmarks.
    Plan(plan::PlanArgs),
    /// Drive the simulated robot with SetTarget (the behaviour layer alone): time, outcome,
    /// trace.jsonl and trajectory.png.
    Drive(drive::DriveArgs),
    /// Serve the simulated robot on a web page (the deliberation layer): add navigation tasks by
    /// clicking the map, watch the plan, the projection and the robot live.
    ///
    /// With --learn online --data DATA.csv the robot learns while it works, as `appeal run
    /// --learn online` does: its data set is read at the start (created when missing), its new
    /// examples are appended after every task and when the server stops (never overwritten),
    /// the model is refitted as it goes, and the page shows how far it got.
    Serve(serve::ServeArgs),
    /// Order delivery rounds as given, by nearest neighbour or by projected time; drive each
    /// order on the simulator and test the differences.
    Errands(errands::ErrandsArgs),
    /// The simulated robot as a ROS 2 robot on zenoh (`robot serve`), for `run --robot zenoh`
    /// and ROS 2 tools.
    Robot(robot::RobotArgs),
    /// Plan projection as a service on zenoh (`projection serve`), for `run --projection remote`
    /// on another machine.
    Projection(projection::ProjectionArgs),
    /// Measure reliability: many random navigation tasks on generated offices with boxes and
    /// people; failures by reason, each with a command that reproduces it.
    Stress(stress::StressArgs),
    /// Look at an MCAP recording: channels, counts, duration, tasks and outcomes (`log info`).
    Log(log::LogArgs),
    /// Re-simulate a recording from its seed and world and check that the decisions agree.
    Replay(replay::ReplayArgs),
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Learn(args) => learn::run(args),
        Command::LearningCurve(args) => learning_curve::run(args),
        Command::Model(args) => model::run(args),
        Command::Map(args) => map::run(args),
        Command::Drive(args) => drive::run(args),
        Command::Run(args) => run::run(args),
        Command::Collect(args) => collect::run(args),
        Command::Demo(args) => experiment::demo(args),
        Command::Experiment(args) => experiment::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Stress(args) => stress::run(args),
        Command::Log(args) => log::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Errands(args) => errands::run(args),
        Command::Robot(args) => robot::run(args),
        Command::Projection(args) => projection::run(args),
    }
}

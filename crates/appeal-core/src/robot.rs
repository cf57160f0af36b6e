//! The seam between appeal's controller and the world.

use crate::{LaserScan, Pose2, Twist};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Something that happened to the robot since the previous observation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum RobotEvent {
    /// The robot's footprint touched an obstacle (bumper). The robot has stopped.
    Collision,
}

/// What the robot reports at one instant: its own clock, odometry and the latest scan.
///
/// Ground truth (the simulator's true pose) is deliberately *not* here: a real robot does not know
/// it, so no decision may depend on it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Robot time since the robot started.
    pub stamp: Duration,
    /// The odometry pose: dead reckoning in the odometry frame; drifts.
    pub odometry: Pose2,
    /// The velocity measured by the wheel encoders.
    pub velocity: Twist,
    /// The latest laser scan.
    pub scan: LaserScan,
    /// Events since the previous observation.
    pub events: Vec<RobotEvent>,
}

/// The most the robot can do; the controller never commands more. Known from the robot's
/// configuration before it is built, because the execution layer's world model is set up for it
/// once and shared by every run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotLimits {
    /// Forward speed, m/s.
    pub max_speed: f64,
    /// Turn rate, rad/s.
    pub max_turn_rate: f64,
}

/// The robot as the controller sees it, simulated or real.
///
/// # Protocol
/// The controller calls, in a loop: [`observe`](Robot::observe) → [`command`](Robot::command) →
/// [`advance`](Robot::advance). A command holds until the next one. `advance` lets `dt` of robot
/// time pass: a simulator integrates its physics, a real robot waits. Time is the robot's: the
/// controller reads it from [`Observation::stamp`] and never from the wall clock, which is what makes a
/// simulated run reproducible from its seed.
pub trait Robot {
    type Error: std::error::Error + Send + Sync + 'static;

    /// The robot's state now.
    fn observe(&mut self) -> Result<Observation, Self::Error>;

    /// Sets the velocity to drive at until the next command. The robot enforces its own limits.
    fn command(&mut self, cmd: Twist) -> Result<(), Self::Error>;

    /// Lets `dt` of robot time pass.
    fn advance(&mut self, dt: Duration) -> Result<(), Self::Error>;
}

impl<R: Robot + ?Sized> Robot for &mut R {
    type Error = R::Error;
    fn observe(&mut self) -> Result<Observation, Self::Error> {
        (**self).observe()
    }
    fn command(&mut self, cmd: Twist) -> Result<(), Self::Error> {
        (**self).command(cmd)
    }
    fn advance(&mut self, dt: Duration) -> Result<(), Self::Error> {
        (**self).advance(dt)
    }
}

//! Wait(t): stand still for t seconds.
//!
//! Not one of the paper's elementary tasks: the execution layer waits with it when the way to
//! the goal is shut by something the laser saw that the map does not have — a person standing in
//! a corridor too narrow to pass them — and plans again after it (see `appeal_agent::domain`).
//! The robot brakes at its accelerations (the motor controller ramps towards the stop) and
//! stands; it keeps sensing, so the world model forgets what it sees gone.

use crate::context::BehaviourContext;
use crate::task::{ElementaryTask, Perception, TaskStatus};
use appeal_core::Twist;
use std::time::Duration;

/// The elementary task Wait.
#[derive(Clone, Debug)]
pub struct Wait {
    seconds: f64,
    started: Option<Duration>,
}

impl Wait {
    /// Stand still for `seconds` (robot time; negative counts as 0).
    pub fn new(seconds: f64) -> Self {
        Wait {
            seconds: seconds.max(0.0),
            started: None,
        }
    }

    pub fn seconds(&self) -> f64 {
        self.seconds
    }
}

impl ElementaryTask for Wait {
    /// Running with a stop command until `seconds` have passed since the first tick, then Done.
    /// A bump while standing is not the robot's doing and does not end the wait.
    fn tick(&mut self, _: &BehaviourContext, p: &Perception<'_>) -> TaskStatus {
        let started = *self.started.get_or_insert(p.stamp);
        if p.stamp.saturating_sub(started).as_secs_f64() >= self.seconds {
            return TaskStatus::Done;
        }
        TaskStatus::Running(Twist::STOP)
    }

    fn name(&self) -> &'static str {
        "Wait"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BehaviourConfig;
    use appeal_core::{LaserScan, Pose2};
    use appeal_map::{Occupancy, OccupancyGrid};

    #[test]
    fn stands_still_for_its_time_then_is_done() {
        let map = OccupancyGrid::filled(20, 20, 0.1, Pose2::IDENTITY, Occupancy::Free);
        let ctx = BehaviourContext::new(&map, BehaviourConfig::default()).unwrap();
        let scan = LaserScan {
            angle_min: 0.0,
            angle_increment: 0.1,
            range_max: 8.0,
            ranges: vec![8.0; 10],
        };
        let mut task = Wait::new(1.0);
        let at = |t: f64| Perception {
            stamp: Duration::from_secs_f64(5.0 + t),
            pose: Pose2::new(1.0, 1.0, 0.0),
            velocity: Twist::new(0.4, 0.0),
            scan: &scan,
            events: &[],
        };
        for k in 0..10 {
            let s = task.tick(&ctx, &at(0.1 * k as f64));
            assert_eq!(s, TaskStatus::Running(Twist::STOP), "at {k}");
        }
        assert_eq!(task.tick(&ctx, &at(1.0)), TaskStatus::Done);
        assert_eq!(Wait::new(-2.0).seconds(), 0.0);
        assert_eq!(Wait::new(0.0).tick(&ctx, &at(0.0)), TaskStatus::Done);
    }
}

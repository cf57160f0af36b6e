//! Injected faults: what goes wrong with a real robot's sensing and actuation, on a schedule.
//!
//! A fault campaign asks whether the execution layer copes when the robot itself misbehaves, not
//! only when the world differs from the map. Every fault acts where it would on a real robot —
//! on the scan the laser delivers, on what the wheels do with a command, on what the encoders
//! count, on the true pose — so the execution layer learns of it only through what it senses.
//! The schedule is plain data (drawn from a seed by the caller); what a fault needs at random
//! while it acts (which beams are dead, where spurious returns appear, where a kidnapped robot is
//! put down) comes from the simulator's own fault stream of the seed, so the other streams stay
//! as they are without faults.

use crate::gauss::Gauss;
use appeal_core::{LaserScan, Pose2, Vec2};
use serde::{Deserialize, Serialize};

/// Track width of a Pioneer II's wheels (m): turns a body motion into wheel travel.
pub const WHEEL_TRACK: f64 = 0.33;

/// A kidnap puts the robot down on a free pose reachable by a straight line; it tries this many
/// directions before giving up (and leaves the robot where it was).
const KIDNAP_TRIES: usize = 64;

/// What one fault does while it acts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "effect", rename_all = "snake_case")]
pub enum FaultEffect {
    /// The laser delivers no scan (an empty one) or, with `max_range`, every beam at its maximum.
    LaserDropout { max_range: bool },
    /// A contiguous `fraction` of the beams (where: from the fault stream) read maximum range.
    DeadBeams { fraction: f64 },
    /// Each beam with probability `fraction` reads a short range in `[min, max]` m (dust, glare).
    SpuriousReturns { fraction: f64, min: f64, max: f64 },
    /// One wheel slips: the robot moves as if it turned `traction` of what it did, while its
    /// encoder counts the full turn.
    WheelSlip { left: bool, traction: f64 },
    /// One wheel is stuck: it does not turn, and its encoder counts nothing.
    WheelStuck { left: bool },
    /// The encoder increments are off by the factor `1 + scale` (a worn tyre, a wrong radius).
    OdometryBias { scale: f64 },
    /// The robot is picked up and put down `distance` m away (direction from the fault stream);
    /// the odometry reports nothing of it.
    Kidnap { distance: f64 },
    /// Discs `(centre, radius)` that block like people standing still (a closed door, a crowd).
    Obstacle { discs: Vec<(Vec2, f64)> },
    /// The execution layer's commands do not reach the motors (its CPU is starved): the motor
    /// controller keeps ramping towards the last command it got.
    CommandsLost,
}

impl FaultEffect {
    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            FaultEffect::LaserDropout { .. } => "laser_dropout",
            FaultEffect::DeadBeams { .. } => "dead_beams",
            FaultEffect::SpuriousReturns { .. } => "spurious_returns",
            FaultEffect::WheelSlip { .. } => "wheel_slip",
            FaultEffect::WheelStuck { .. } => "wheel_stuck",
            FaultEffect::OdometryBias { .. } => "odometry_bias",
            FaultEffect::Kidnap { .. } => "kidnap",
            FaultEffect::Obstacle { .. } => "obstacle",
            FaultEffect::CommandsLost => "commands_lost",
        }
    }
}

/// One scheduled fault.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// The caller's name for it (`door`, `crowd`, …), for reports.
    pub label: String,
    pub effect: FaultEffect,
    /// Robot time (s) from which it may start.
    pub start: f64,
    /// How long it acts (s); a kidnap is instantaneous.
    pub duration: f64,
    /// If set, it starts only once the robot is within `.1` m of `.0` (a door closes as the robot
    /// comes to it).
    pub near: Option<(Vec2, f64)>,
}

/// Ground truth of a fault that started: when, and when it ended (`None`: still acting).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FaultRecord {
    pub label: String,
    pub effect: &'static str,
    pub started: f64,
    pub ended: Option<f64>,
    /// For a kidnap: how far the robot was carried (0 when no free pose was found).
    pub moved: Option<f64>,
}

#[derive(Clone, Debug)]
enum Phase {
    Pending,
    Active { until: u64 },
    Over,
}

#[derive(Clone, Debug)]
struct Slot {
    fault: Fault,
    start_step: u64,
    phase: Phase,
    /// Dead beams: the first dead beam (chosen at the start).
    first_dead: usize,
    record: Option<usize>,
}

/// The faults of one robot and their state.
#[derive(Clone, Debug)]
pub(crate) struct Faults {
    slots: Vec<Slot>,
    rng: Gauss,
    pub(crate) log: Vec<FaultRecord>,
    /// Obstacle discs acting now.
    pub(crate) discs: Vec<(Vec2, f64)>,
}

/// What the physics step must do about the faults acting now.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Actuation {
    /// Wheel factors for the true motion and for the encoders, (left, right).
    pub(crate) truth: (f64, f64),
    pub(crate) encoder: (f64, f64),
    pub(crate) commands_lost: bool,
}

impl Faults {
    pub(crate) fn new(schedule: Vec<Fault>, dt: f64, rng: Gauss) -> Self {
        let slots = schedule
            .into_iter()
            .map(|fault| Slot {
                start_step: (fault.start.max(0.0) / dt).ceil() as u64,
                fault,
                phase: Phase::Pending,
                first_dead: 0,
                record: None,
            })
            .collect();
        Faults {
            slots,
            rng,
            log: Vec::new(),
            discs: Vec::new(),
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Starts and ends faults at physics step `step`. `free(p, r)` says whether a disc fits in the
    /// true world; `pose` is the true pose, moved by a kidnap.
    pub(crate) fn update(
        &mut self,
        step: u64,
        dt: f64,
        beams: usize,
        pose: &mut Pose2,
        radius: f64,
        free: impl Fn(Vec2, f64) -> bool,
    ) {
        let mut discs_changed = false;
        for k in 0..self.slots.len() {
            let slot = &mut self.slots[k];
            match slot.phase {
                Phase::Pending => {
                    if step < slot.start_step {
                        continue;
                    }
                    if let Some((p, r)) = slot.fault.near
                        && pose.position().distance(p) > r
                    {
                        continue;
                    }
                    // An obstacle never appears on the robot: it waits until the robot is clear.
                    if let FaultEffect::Obstacle { discs } = &slot.fault.effect
                        && discs
                            .iter()
                            .any(|(c, r)| c.distance(pose.position()) < r + radius)
                    {
                        continue;
                    }
                    let until = step + (slot.fault.duration.max(0.0) / dt).round() as u64;
                    let mut moved = None;
                    match &slot.fault.effect {
                        FaultEffect::DeadBeams { fraction } => {
                            let dead = ((beams as f64) * fraction).round() as usize;
                            let span = beams.saturating_sub(dead) + 1;
                            slot.first_dead = (self.rng.uniform() * span as f64) as usize;
                        }
                        FaultEffect::Kidnap { distance } => {
                            let d = kidnap(*pose, *distance, radius, &mut self.rng, &free);
                            moved = Some(d.map_or(0.0, |q| q.position().distance(pose.position())));
                            if let Some(q) = d {
                                *pose = q;
                            }
                        }
                        FaultEffect::Obstacle { .. } => discs_changed = true,
                        _ => {}
                    }
                    let instant = matches!(slot.fault.effect, FaultEffect::Kidnap { .. });
                    slot.phase = if instant {
                        Phase::Over
                    } else {
                        Phase::Active { until }
                    };
                    let t = step as f64 * dt;
                    slot.record = Some(self.log.len());
                    self.log.push(FaultRecord {
                        label: slot.fault.label.clone(),
                        effect: slot.fault.effect.name(),
                        started: t,
                        ended: instant.then_some(t),
                        moved,
                    });
                }
                Phase::Active { until } if step >= until => {
                    slot.phase = Phase::Over;
                    if let Some(i) = slot.record {
                        self.log[i].ended = Some(step as f64 * dt);
                    }
                    discs_changed |= matches!(slot.fault.effect, FaultEffect::Obstacle { .. });
                }
                _ => {}
            }
        }
        if discs_changed {
            self.discs.clear();
            for s in &self.slots {
                if let (Phase::Active { .. }, FaultEffect::Obstacle { discs }) =
                    (&s.phase, &s.fault.effect)
                {
                    self.discs.extend_from_slice(discs);
                }
            }
        }
    }

    fn active(&self) -> impl Iterator<Item = &Slot> {
        self.slots
            .iter()
            .filter(|s| matches!(s.phase, Phase::Active { .. }))
    }

    /// The wheel factors of the faults acting now.
    pub(crate) fn actuation(&self) -> Actuation {
        let mut a = Actuation {
            truth: (1.0, 1.0),
            encoder: (1.0, 1.0),
            commands_lost: false,
        };
        for s in self.active() {
            match s.fault.effect {
                FaultEffect::WheelSlip { left, traction } => {
                    let w = if left { &mut a.truth.0 } else { &mut a.truth.1 };
                    *w *= traction;
                }
                FaultEffect::WheelStuck { left } => {
                    if left {
                        (a.truth.0, a.encoder.0) = (0.0, 0.0);
                    } else {
                        (a.truth.1, a.encoder.1) = (0.0, 0.0);
                    }
                }
                FaultEffect::OdometryBias { scale } => {
                    a.encoder.0 *= 1.0 + scale;
                    a.encoder.1 *= 1.0 + scale;
                }
                FaultEffect::CommandsLost => a.commands_lost = true,
                _ => {}
            }
        }
        a
    }

    /// Applies the laser faults acting now to a fresh scan.
    pub(crate) fn corrupt_scan(&mut self, scan: &mut LaserScan) {
        let n = scan.ranges.len();
        let max = scan.range_max;
        for k in 0..self.slots.len() {
            let s = &self.slots[k];
            if !matches!(s.phase, Phase::Active { .. }) {
                continue;
            }
            match s.fault.effect {
                FaultEffect::LaserDropout { max_range: false } => scan.ranges.clear(),
                FaultEffect::LaserDropout { max_range: true } => scan.ranges.fill(max),
                FaultEffect::DeadBeams { fraction } => {
                    let dead = ((n as f64) * fraction).round() as usize;
                    let from = s.first_dead.min(n);
                    for r in &mut scan.ranges[from..(from + dead).min(n)] {
                        *r = max;
                    }
                }
                FaultEffect::SpuriousReturns { fraction, min, max } => {
                    for r in scan.ranges.iter_mut() {
                        if self.rng.uniform() < fraction {
                            let short = min + (max - min) * self.rng.uniform();
                            *r = r.min(short);
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

/// Body motion `(ds, dθ)` → wheel travel (left, right) → scaled → body motion.
pub(crate) fn scale_wheels(ds: f64, dth: f64, (l, r): (f64, f64)) -> (f64, f64) {
    if l == 1.0 && r == 1.0 {
        return (ds, dth);
    }
    let half = 0.5 * WHEEL_TRACK;
    let (wl, wr) = ((ds - dth * half) * l, (ds + dth * half) * r);
    (0.5 * (wl + wr), (wr - wl) / WHEEL_TRACK)
}

/// A free pose `distance` m from `pose`, reachable along a straight line, with a random heading.
fn kidnap(
    pose: Pose2,
    distance: f64,
    radius: f64,
    rng: &mut Gauss,
    free: &impl Fn(Vec2, f64) -> bool,
) -> Option<Pose2> {
    let from = pose.position();
    for _ in 0..KIDNAP_TRIES {
        let angle = std::f64::consts::TAU * rng.uniform();
        let heading = std::f64::consts::TAU * rng.uniform() - std::f64::consts::PI;
        let dir = Vec2::from_angle(angle);
        let steps = (distance / 0.05).ceil().max(1.0) as usize;
        let clear =
            (1..=steps).all(|i| free(from + dir * (distance * i as f64 / steps as f64), radius));
        if clear {
            let to = from + dir * distance;
            return Some(Pose2::new(to.x, to.y, heading));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SimConfig, SimRobot, scenario};
    use appeal_core::{Robot, Twist};
    use std::time::Duration;

    /// Two robots on the same seed, the first with `fault` from 1 s to 1 s + `duration`.
    fn twins(effect: FaultEffect, duration: f64) -> (SimRobot, SimRobot) {
        let map = scenario::peer_office(0.1, 1);
        let config = SimConfig::default();
        let build = || {
            SimRobot::builder(&map, &config)
                .start(scenario::PEER_START)
                .seed(5)
                .build()
                .unwrap()
        };
        let mut faulty = build();
        faulty.set_faults(vec![Fault {
            label: "test".into(),
            effect,
            start: 1.0,
            duration,
            near: None,
        }]);
        (faulty, build())
    }

    /// Drives both for `seconds` with `cmd`, 10 Hz; the scans of the last period.
    fn drive(
        a: &mut SimRobot,
        b: &mut SimRobot,
        seconds: f64,
        cmd: Twist,
    ) -> (LaserScan, LaserScan) {
        let mut out = None;
        for _ in 0..(seconds * 10.0).round() as usize {
            let (oa, ob) = (a.observe().unwrap(), b.observe().unwrap());
            for r in [&mut *a, &mut *b] {
                r.command(cmd).unwrap();
                r.advance(Duration::from_millis(100)).unwrap();
            }
            out = Some((oa.scan, ob.scan));
        }
        out.unwrap()
    }

    const STILL: Twist = Twist { v: 0.0, omega: 0.0 };
    const AHEAD: Twist = Twist { v: 0.3, omega: 0.0 };

    #[test]
    fn laser_dropout_acts_only_while_scheduled() {
        for max_range in [false, true] {
            let (mut a, mut b) = twins(FaultEffect::LaserDropout { max_range }, 1.0);
            let (sa, sb) = drive(&mut a, &mut b, 0.9, STILL);
            assert_eq!(sa, sb);
            let (sa, _) = drive(&mut a, &mut b, 0.5, STILL);
            if max_range {
                assert!(sa.ranges.iter().all(|&r| r == sa.range_max));
            } else {
                assert!(sa.ranges.is_empty());
            }
            let (sa, sb) = drive(&mut a, &mut b, 1.0, STILL);
            assert_eq!(sa, sb);
            assert_eq!(a.fault_log().len(), 1);
            assert!(a.fault_log()[0].ended.is_some());
        }
    }

    #[test]
    fn dead_beams_read_max_range_only_while_scheduled() {
        let (mut a, mut b) = twins(FaultEffect::DeadBeams { fraction: 0.5 }, 1.0);
        drive(&mut a, &mut b, 1.1, STILL);
        let (sa, sb) = drive(&mut a, &mut b, 0.2, STILL);
        let maxed = |s: &LaserScan| s.ranges.iter().filter(|&&r| r == s.range_max).count();
        assert!(maxed(&sa) >= 90, "{} of 181", maxed(&sa));
        assert!(maxed(&sa) > maxed(&sb) + 30);
        let (sa, sb) = drive(&mut a, &mut b, 1.0, STILL);
        assert_eq!(sa, sb);
    }

    #[test]
    fn spurious_returns_are_short_and_only_while_scheduled() {
        let effect = FaultEffect::SpuriousReturns {
            fraction: 0.2,
            min: 0.1,
            max: 0.5,
        };
        let (mut a, mut b) = twins(effect, 1.0);
        drive(&mut a, &mut b, 1.1, STILL);
        let (sa, sb) = drive(&mut a, &mut b, 0.2, STILL);
        let short: Vec<f64> = sa
            .ranges
            .iter()
            .zip(&sb.ranges)
            .filter(|(x, y)| x != y)
            .map(|(x, _)| *x)
            .collect();
        assert!(short.len() > 10 && short.iter().all(|&r| (0.1..=0.5).contains(&r)));
        let (sa, sb) = drive(&mut a, &mut b, 1.0, STILL);
        assert_eq!(sa, sb);
    }

    #[test]
    fn a_slipping_wheel_moves_the_robot_less_than_its_encoder_counts() {
        let effect = FaultEffect::WheelSlip {
            left: true,
            traction: 0.3,
        };
        let (mut a, mut b) = twins(effect, 1.0);
        drive(&mut a, &mut b, 1.0, AHEAD);
        assert_eq!(a.true_pose(), b.true_pose());
        drive(&mut a, &mut b, 1.0, AHEAD);
        // The encoders count what the wheels turned: odometry as without the fault.
        assert_eq!(a.odometry(), b.odometry());
        let turned = a.true_pose().theta - b.true_pose().theta;
        assert!(
            turned > 0.1,
            "a slipping left wheel turns the robot left: {turned}"
        );
        let (pa, pb) = (a.true_pose(), b.true_pose());
        drive(&mut a, &mut b, 1.0, AHEAD);
        // Afterwards both wheels grip again: the same motion relative to where each was.
        let (ra, rb) = (a.true_pose().relative_to(pa), b.true_pose().relative_to(pb));
        assert!((ra.x - rb.x).abs() < 1e-3 && (ra.theta - rb.theta).abs() < 1e-3);
    }

    #[test]
    fn a_stuck_wheel_turns_the_robot_and_its_encoder_sees_it() {
        let (mut a, mut b) = twins(FaultEffect::WheelStuck { left: false }, 1.0);
        drive(&mut a, &mut b, 1.0, AHEAD);
        assert_eq!(a.true_pose(), b.true_pose());
        drive(&mut a, &mut b, 1.0, AHEAD);
        let turned = a.true_pose().theta - b.true_pose().theta;
        assert!(
            turned < -0.3,
            "a stuck right wheel pivots it right: {turned}"
        );
        let odo_turned = a.odometry().theta - b.odometry().theta;
        assert!((odo_turned - turned).abs() < 0.05);
    }

    #[test]
    fn odometry_bias_scales_the_encoders_not_the_motion() {
        let (mut a, mut b) = twins(FaultEffect::OdometryBias { scale: 0.03 }, 3.0);
        drive(&mut a, &mut b, 1.0, AHEAD);
        assert_eq!(a.odometry(), b.odometry());
        drive(&mut a, &mut b, 3.0, AHEAD);
        assert_eq!(a.true_pose(), b.true_pose());
        let start = scenario::PEER_START.position();
        let (da, db) = (
            a.odometry().position().distance(start),
            b.odometry().position().distance(start),
        );
        // About 0.9 m driven under the fault: 3 % of it, ≈ 2.7 cm.
        assert!((da - db - 0.027).abs() < 0.01, "{da} vs {db}");
    }

    #[test]
    fn a_kidnap_moves_the_true_pose_but_not_the_odometry() {
        let (mut a, mut b) = twins(FaultEffect::Kidnap { distance: 3.0 }, 0.0);
        drive(&mut a, &mut b, 0.9, STILL);
        assert_eq!(a.true_pose(), b.true_pose());
        drive(&mut a, &mut b, 0.5, STILL);
        let jump = a.true_pose().position().distance(b.true_pose().position());
        assert!((jump - 3.0).abs() < 1e-9, "{jump}");
        assert_eq!(a.odometry(), b.odometry());
        assert_eq!(a.fault_log()[0].moved, Some(3.0));
        assert!(!a.disc_collides(a.true_pose().position(), 0.25));
    }

    #[test]
    fn an_obstacle_blocks_and_is_seen_only_while_scheduled() {
        let ahead = scenario::PEER_START.transform_point(Vec2::new(1.0, 0.0));
        let effect = FaultEffect::Obstacle {
            discs: vec![(ahead, 0.3)],
        };
        let (mut a, mut b) = twins(effect, 2.0);
        let front = |s: &LaserScan| s.ranges[s.ranges.len() / 2];
        let (sa, sb) = drive(&mut a, &mut b, 0.9, STILL);
        assert_eq!(sa, sb);
        let (sa, sb) = drive(&mut a, &mut b, 0.5, STILL);
        assert!(front(&sa) < 0.75 && front(&sb) > 1.0);
        assert_eq!(a.fault_discs().len(), 1);
        // Driving into it: the robot stops at it.
        drive(&mut a, &mut b, 1.5, AHEAD);
        let gone = a
            .true_pose()
            .position()
            .distance(scenario::PEER_START.position());
        assert!(gone < 0.5, "{gone}");
        let (sa, _) = drive(&mut a, &mut b, 1.0, STILL);
        assert!(a.fault_discs().is_empty() && front(&sa) > 1.0);
    }

    #[test]
    fn lost_commands_leave_the_last_set_point_only_while_scheduled() {
        let (mut a, mut b) = twins(FaultEffect::CommandsLost, 1.0);
        drive(&mut a, &mut b, 1.1, AHEAD);
        drive(&mut a, &mut b, 0.5, STILL);
        assert!(a.set_point().v > 0.2);
        assert_eq!(b.set_point(), STILL);
        drive(&mut a, &mut b, 1.0, STILL);
        assert_eq!(a.set_point(), STILL);
    }
}

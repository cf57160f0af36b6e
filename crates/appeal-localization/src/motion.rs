//! The odometry motion model of a differential drive (*Probabilistic Robotics*, §5.4, Table 5.6).
//!
//! Odometry is not a control but a measurement of the motion; the model takes the relative motion
//! between two odometry poses as rotation δrot1 towards the direction of travel, translation
//! δtrans and a final rotation δrot2, and perturbs each of the three with its own noise. It is
//! independent of the odometry frame's drift, which is why every real MCL (AMCL, CARMEN) uses it
//! instead of a velocity model.

use crate::params::MotionConfig;
use appeal_core::{Pose2, normalize_angle};
use rand::Rng;
use rand::RngExt;
use rand_distr::StandardNormal;

/// Below this translation (m) the direction of travel is meaningless: δrot1 is taken as zero,
/// so a turn on the spot is all δrot2 (as in AMCL).
const MIN_TRANS_FOR_ROT1: f64 = 0.01;

/// A relative motion between two odometry poses, decomposed rot1 → trans → rot2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryMotion {
    pub rot1: f64,
    pub trans: f64,
    pub rot2: f64,
    /// σ of the three components for the model's α (computed once per update, not per particle).
    sigma: [f64; 3],
}

impl OdometryMotion {
    /// The motion from odometry pose `from` to `to`, with the noise of `alpha`.
    pub fn new(from: Pose2, to: Pose2, alpha: &MotionConfig) -> Self {
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let trans = dx.hypot(dy);
        let rot1 = if trans < MIN_TRANS_FOR_ROT1 {
            0.0
        } else {
            normalize_angle(dy.atan2(dx) - from.theta)
        };
        let rot2 = normalize_angle(to.theta - from.theta - rot1);
        // Driving backwards makes rot1 ≈ ±π; that is not a half turn of noise: measure the rotations
        // against the nearer of forward and backward (AMCL does the same).
        let fold = |a: f64| a.abs().min((std::f64::consts::PI - a.abs()).abs());
        let (r1, r2) = (fold(rot1), fold(rot2));
        let t2 = trans * trans;
        let sigma = [
            (alpha.alpha1 * r1 * r1 + alpha.alpha2 * t2).sqrt(),
            (alpha.alpha3 * t2 + alpha.alpha4 * (r1 * r1 + r2 * r2)).sqrt(),
            (alpha.alpha1 * r2 * r2 + alpha.alpha2 * t2).sqrt(),
        ];
        OdometryMotion {
            rot1,
            trans,
            rot2,
            sigma,
        }
    }

    /// The pose `pose` would reach by this motion without noise.
    pub fn apply(&self, pose: Pose2) -> Pose2 {
        Self::drive(pose, self.rot1, self.trans, self.rot2)
    }

    /// `sample_motion_model_odometry`: a sample of the pose reached from `pose`.
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, pose: Pose2, rng: &mut R) -> Pose2 {
        let n: [f64; 3] = [
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        ];
        Self::drive(
            pose,
            self.rot1 - n[0] * self.sigma[0],
            self.trans - n[1] * self.sigma[1],
            self.rot2 - n[2] * self.sigma[2],
        )
    }

    /// The σ of rot1, trans and rot2.
    pub fn sigma(&self) -> [f64; 3] {
        self.sigma
    }

    #[inline]
    fn drive(pose: Pose2, rot1: f64, trans: f64, rot2: f64) -> Pose2 {
        let heading = pose.theta + rot1;
        let (s, c) = heading.sin_cos();
        Pose2 {
            x: pose.x + trans * c,
            y: pose.y + trans * s,
            theta: normalize_angle(heading + rot2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn noiseless_motion_reproduces_the_odometry_step_in_any_frame() {
        let none = MotionConfig {
            alpha1: 0.0,
            alpha2: 0.0,
            alpha3: 0.0,
            alpha4: 0.0,
        };
        let (a, b) = (Pose2::new(1.0, 2.0, 0.3), Pose2::new(1.5, 2.4, 1.1));
        let m = OdometryMotion::new(a, b, &none);
        let p = m.apply(a);
        assert!((p.x - b.x).abs() < 1e-12 && (p.y - b.y).abs() < 1e-12);
        assert!(normalize_angle(p.theta - b.theta).abs() < 1e-12);
        // The same relative motion from another pose (a drifted odometry frame).
        let start = Pose2::new(-3.0, 7.0, -2.0);
        let expect = start.compose(b.relative_to(a));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let q = m.sample(start, &mut rng);
        assert!((q.x - expect.x).abs() < 1e-12 && (q.y - expect.y).abs() < 1e-12);
    }

    #[test]
    fn backward_motion_is_not_a_half_turn_of_noise() {
        let alpha = MotionConfig {
            alpha1: 0.1,
            alpha2: 0.0,
            alpha3: 0.0,
            alpha4: 0.0,
        };
        let m = OdometryMotion::new(Pose2::IDENTITY, Pose2::new(-0.5, 0.0, 0.0), &alpha);
        assert!(
            m.sigma()[0] < 1e-9 && m.sigma()[2] < 1e-9,
            "{:?}",
            m.sigma()
        );
    }

    #[test]
    fn sampled_spread_matches_the_model() {
        let alpha = MotionConfig {
            alpha1: 0.0,
            alpha2: 0.0,
            alpha3: 0.04,
            alpha4: 0.0,
        };
        let m = OdometryMotion::new(Pose2::IDENTITY, Pose2::new(1.0, 0.0, 0.0), &alpha);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 20_000;
        let var = (0..n)
            .map(|_| (m.sample(Pose2::IDENTITY, &mut rng).x - 1.0).powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((var / 0.04 - 1.0).abs() < 0.05, "variance {var}");
    }
}

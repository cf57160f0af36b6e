//! Wheel odometry with seeded drift.
//!
//! Each physics step the robot moves along an arc of length `ds` turning by `dθ`. The encoders
//! measure that increment with noise whose variance grows linearly with the motion (see
//! [`crate::NoiseConfig`]): σ²_θ = α1·|dθ| + α2·|ds| and σ²_s = α3·|ds| + α4·|dθ|. The measured
//! increment is integrated along its own exact arc. With all α zero no random numbers are drawn and
//! the odometry repeats the true motion bit for bit.
//!
//! The measured velocity comes from the same encoder increments, summed since it was last read and
//! divided by the time they cover, as a Pioneer's microcontroller reports it (`p2os`/ARIA): the
//! robot's senses never see the exact achieved velocity, only its noisy, period-averaged image.

use crate::NoiseConfig;
use crate::gauss::Gauss;
use crate::kinematics::drive_arc;
use appeal_core::{Pose2, Twist};
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Debug)]
pub(crate) struct Odometry {
    pub(crate) pose: Pose2,
    alpha: [f64; 4],
    noisy: bool,
    rng: Gauss,
    /// Measured arc length, turn and physics steps since the velocity was last read.
    window: (f64, f64, u64),
}

impl Odometry {
    pub(crate) fn new(start: Pose2, noise: &NoiseConfig, rng: ChaCha8Rng) -> Self {
        Odometry {
            pose: start,
            alpha: [noise.alpha1, noise.alpha2, noise.alpha3, noise.alpha4],
            noisy: noise.odometry_is_noisy(),
            rng: Gauss::new(rng),
            window: (0.0, 0.0, 0),
        }
    }

    /// Integrates one measured increment of the true motion `(ds, dtheta)`.
    #[inline]
    pub(crate) fn integrate(&mut self, ds: f64, dtheta: f64) {
        let (mut ms, mut mt) = (ds, dtheta);
        if self.noisy {
            // Always two draws per step, moving or not, so the sequence does not depend on motion.
            let n_t = self.rng.normal();
            let n_s = self.rng.normal();
            let [a1, a2, a3, a4] = self.alpha;
            let (s, t) = (ds.abs(), dtheta.abs());
            mt += n_t * (a1 * t + a2 * s).sqrt();
            ms += n_s * (a3 * s + a4 * t).sqrt();
        }
        self.pose = drive_arc(self.pose, ms, mt);
        self.window.0 += ms;
        self.window.1 += mt;
        self.window.2 += 1;
    }

    /// The encoder velocity over the steps since the last read (`dt` each), and restarts the
    /// window; `None` when no step was taken since.
    pub(crate) fn take_velocity(&mut self, dt: f64) -> Option<Twist> {
        let (s, t, n) = std::mem::replace(&mut self.window, (0.0, 0.0, 0));
        (n > 0).then(|| {
            let period = n as f64 * dt;
            Twist::new(s / period, t / period)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, stream};

    #[test]
    fn drift_grows_like_a_random_walk_independent_of_step() {
        // Drive 4 m straight in 400 or 4000 steps, many times: the distance error's variance is
        // α3 · 4 m either way.
        let noise = NoiseConfig {
            alpha3: 1e-4,
            ..NoiseConfig::none()
        };
        for steps in [400usize, 4000] {
            let mut sum2 = 0.0;
            let runs = 400;
            for seed in 0..runs {
                let mut o = Odometry::new(Pose2::IDENTITY, &noise, stream(seed, Stream::Odometry));
                for _ in 0..steps {
                    o.integrate(4.0 / steps as f64, 0.0);
                }
                sum2 += (o.pose.x - 4.0).powi(2);
            }
            let var = sum2 / runs as f64;
            assert!(
                (var / 4e-4 - 1.0).abs() < 0.25,
                "steps {steps}: variance {var}"
            );
        }
    }

    #[test]
    fn noiseless_odometry_is_the_true_arc() {
        let mut o = Odometry::new(
            Pose2::new(1.0, 2.0, 0.3),
            &NoiseConfig::none(),
            stream(1, Stream::Odometry),
        );
        let mut truth = Pose2::new(1.0, 2.0, 0.3);
        for i in 0..100 {
            let (ds, dt) = (0.007 * (i % 3) as f64, 0.01 * (i % 5) as f64 - 0.02);
            o.integrate(ds, dt);
            truth = drive_arc(truth, ds, dt);
        }
        assert_eq!(o.pose, truth);
    }
}

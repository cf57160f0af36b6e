//! Seeded random streams, one per source of randomness.
//!
//! Every source draws from its own ChaCha8 stream of the run's seed, so switching one source off
//! (or changing how often it draws) leaves the others' sequences unchanged: with laser noise off,
//! the boxes, the people and the odometry drift of a seed are exactly what they were.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The sources of randomness in a simulated run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stream {
    /// Box placement.
    World = 1,
    /// People: where they start, where they go, how fast, how long they pause.
    People = 2,
    /// Laser range noise and dropouts.
    Laser = 3,
    /// Odometry drift.
    Odometry = 4,
    /// Actuation noise.
    Actuation = 5,
    /// Injected faults: dead beams, spurious returns, kidnap destinations.
    Faults = 6,
}

/// The stream `which` of `seed`.
pub(crate) fn stream(seed: u64, which: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(which as u64);
    rng
}

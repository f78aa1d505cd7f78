//! Identification gives the same bits with any number of threads: the chunks of periods are
//! fixed by the data, each is reduced in an accumulator that may have served other chunks
//! before, and the factors are merged in chunk order. The log spans 12 chunks, so thread
//! pools of 1, 2 and 3 threads distribute (and reuse accumulators for) them differently.

use stewart_identify::synthetic::{excitation_body, excitation_log};
use stewart_identify::{IdentifyOptions, identify};
use stewart_kinematics::Geometry;

#[test]
fn identification_is_bitwise_independent_of_the_thread_count() {
    let geometry = Geometry::paper();
    let logs = [excitation_log(24_000, &geometry).unwrap()];
    let options = IdentifyOptions {
        friction: true,
        typical_mass: 1.8,
        ..IdentifyOptions::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| identify(&logs, &geometry, &options).unwrap())
    };
    let one = run(1);
    for threads in [2, 3] {
        let many = run(threads);
        assert_eq!(one, many, "{threads} threads");
    }
    // And it is the body that made the forces (the equations are exact only as dt → 0).
    let (mass, _) = excitation_body();
    assert!(
        (one.estimate[0] - mass).abs() < 1e-4 * mass,
        "{}",
        one.estimate[0]
    );
}

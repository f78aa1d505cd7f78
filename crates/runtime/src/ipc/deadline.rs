//! Absolute-deadline timing for the realtime plant: sleep until shortly before the deadline,
//! then spin, so that the period does not drift the way `sleep(dt)` in a loop does.

use std::time::{Duration, Instant};

/// How long before a deadline the clock stops sleeping and starts spinning.
pub const SPIN_MARGIN: Duration = Duration::from_micros(200);

/// A periodic clock whose tick k is due at `start + k·period` (never `previous + period`).
#[derive(Clone, Copy, Debug)]
pub struct PeriodicClock {
    start: Instant,
    period: Duration,
}

impl PeriodicClock {
    /// A clock with tick 0 at `start`.
    pub fn new(start: Instant, period: Duration) -> Self {
        Self { start, period }
    }

    /// The absolute due time of tick `k`.
    #[inline]
    pub fn deadline(&self, k: u64) -> Instant {
        // Duration * u32 would overflow after 2^32 ticks; go through nanoseconds.
        self.start + Duration::from_nanos((self.period.as_nanos() as u64).saturating_mul(k))
    }

    /// The period.
    pub fn period(&self) -> Duration {
        self.period
    }
}

/// Sleeps until `SPIN_MARGIN` before `deadline`, then spins until it; returns the wake-up
/// time (≥ `deadline`).
#[inline]
pub fn sleep_until(deadline: Instant) -> Instant {
    let now = Instant::now();
    if deadline > now + SPIN_MARGIN {
        std::thread::sleep(deadline - now - SPIN_MARGIN);
    }
    loop {
        let now = Instant::now();
        if now >= deadline {
            return now;
        }
        std::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_absolute_multiples_of_the_period() {
        let t0 = Instant::now();
        let clock = PeriodicClock::new(t0, Duration::from_micros(1000));
        assert_eq!(clock.deadline(0), t0);
        assert_eq!(clock.deadline(7) - t0, Duration::from_micros(7000));
        assert_eq!(
            clock.deadline(5_000_000) - t0,
            Duration::from_secs(5000),
            "no accumulated rounding"
        );
    }

    #[test]
    fn sleep_until_never_wakes_early() {
        let t0 = Instant::now();
        for k in 1..=20u64 {
            let due = t0 + Duration::from_micros(300 * k);
            let woke = sleep_until(due);
            assert!(woke >= due, "tick {k} woke before its deadline");
        }
        // A deadline in the past returns at once.
        let past = Instant::now() - Duration::from_millis(1);
        assert!(sleep_until(past) >= past);
    }
}

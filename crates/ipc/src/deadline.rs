//! Absolute-deadline timing shared by both processes: block until shortly before the moment
//! something is due, then spin until it. The plant's periodic clock and the hybrid wait of a
//! [`super::Link`] use this one mechanism: a [`WakeMargin`] learned from the measured wake-up
//! overshoot decides when blocking stops and spinning starts.
//!
//! The margin is `mean + 4 · mean absolute deviation` of the recent overshoots (the time a
//! blocked thread wakes after the moment it asked for), exponentially weighted with weight
//! 1/32, clamped to [[`MIN_MARGIN`], [`MAX_MARGIN`]]. On an idle VM a `nanosleep` or an event
//! wait overshoots by 50–80 µs (timer slack and the wake-up of an idle vCPU), so the margin
//! settles around 100 µs; a loaded machine pushes it up to its ceiling.

use std::time::{Duration, Instant};

/// Smallest margin: the spin starts at least this long before a deadline.
pub const MIN_MARGIN: Duration = Duration::from_micros(20);

/// Largest margin: the spin never starts earlier than this before a deadline.
pub const MAX_MARGIN: Duration = Duration::from_micros(500);

/// The margin before any wake-up was measured.
pub const INITIAL_MARGIN: Duration = Duration::from_micros(200);

/// Weight of the newest overshoot in the running mean and deviation.
const EWMA_WEIGHT: f64 = 1.0 / 32.0;

/// How long before a deadline blocking stops and spinning starts, learned from the measured
/// wake-up overshoot of this thread.
#[derive(Clone, Copy, Debug)]
pub struct WakeMargin {
    /// Running mean of the overshoot, ns.
    mean_ns: f64,
    /// Running mean absolute deviation of the overshoot, ns.
    dev_ns: f64,
    /// Overshoots measured.
    samples: u64,
}

impl Default for WakeMargin {
    fn default() -> Self {
        Self::new()
    }
}

impl WakeMargin {
    /// A margin of [`INITIAL_MARGIN`] until the first overshoot is recorded.
    pub const fn new() -> Self {
        Self {
            mean_ns: 0.0,
            dev_ns: 0.0,
            samples: 0,
        }
    }

    /// The current margin, within [[`MIN_MARGIN`], [`MAX_MARGIN`]].
    #[inline]
    pub fn margin(&self) -> Duration {
        if self.samples == 0 {
            return INITIAL_MARGIN;
        }
        let ns = (self.mean_ns + 4.0 * self.dev_ns)
            .clamp(MIN_MARGIN.as_nanos() as f64, MAX_MARGIN.as_nanos() as f64);
        Duration::from_nanos(ns as u64)
    }

    /// Records that a thread asked to wake at `target` woke at `woke` (an early wake-up,
    /// e.g. by an event, says nothing about the overshoot and is ignored).
    #[inline]
    pub fn record(&mut self, target: Instant, woke: Instant) {
        let Some(over) = woke.checked_duration_since(target) else {
            return;
        };
        // A wake-up many periods late (a stopped process, a suspended VM) is not a latency.
        let ns = over.min(MAX_MARGIN * 4).as_nanos() as f64;
        if self.samples == 0 {
            self.mean_ns = ns;
            self.dev_ns = ns / 4.0;
        } else {
            let err = ns - self.mean_ns;
            self.mean_ns += EWMA_WEIGHT * err;
            self.dev_ns += EWMA_WEIGHT * (err.abs() - self.dev_ns);
        }
        self.samples += 1;
    }

    /// Overshoots recorded so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}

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

/// How much of the gap a later arrival moves the phase estimate: 1/4096 (a phase that really
/// moved later is followed within a few thousand messages; a late wake-up hardly moves it).
const PHASE_CREEP: u32 = 4096;

/// The phase of a periodic sender seen from the receiver: the earliest arrival of message
/// `seq` minus `seq · period`, which tells when message `seq + 1` is due. A message that
/// arrived late (the receiver was slow to wake) does not move the estimate later at once; it
/// creeps later by 1/4096 of the difference per message so that a phase that really moved is
/// followed.
#[derive(Clone, Copy, Debug)]
pub struct Phase {
    period: Duration,
    base: Option<Instant>,
}

impl Phase {
    /// No phase known yet, for messages `period` apart.
    pub fn new(period: Duration) -> Self {
        Self { period, base: None }
    }

    #[inline]
    fn offset(&self, seq: u64) -> Duration {
        Duration::from_nanos((self.period.as_nanos() as u64).saturating_mul(seq))
    }

    /// Records that message `seq` arrived at `at`.
    #[inline]
    pub fn arrived(&mut self, seq: u64, at: Instant) {
        let Some(base) = at.checked_sub(self.offset(seq)) else {
            return;
        };
        self.base = Some(match self.base {
            Some(b) if base >= b => b + (base - b) / PHASE_CREEP,
            _ => base,
        });
    }

    /// When message `seq` is due, if the phase is known.
    #[inline]
    pub fn due(&self, seq: u64) -> Option<Instant> {
        self.base.map(|b| b + self.offset(seq))
    }
}

/// Sleeps (`nanosleep`, a high-resolution timer) until `margin` before `due` and records the
/// sleep's overshoot in `margin`; returns at once when `due` is closer than the margin.
#[inline]
pub fn sleep_before(due: Instant, margin: &mut WakeMargin) {
    let now = Instant::now();
    let lead = margin.margin();
    if due > now + lead {
        let target = due - lead;
        std::thread::sleep(target - now);
        margin.record(target, Instant::now());
    }
}

/// Sleeps until `margin` before `deadline` ([`sleep_before`]), then spins until it; returns
/// the wake-up time (≥ `deadline`).
#[inline]
pub fn sleep_until(deadline: Instant, margin: &mut WakeMargin) -> Instant {
    sleep_before(deadline, margin);
    loop {
        let now = Instant::now();
        if now >= deadline {
            return now;
        }
        std::hint::spin_loop();
    }
}

/// Polls between two `sched_yield`s of a spinning wait (the plant's clock and a
/// [`super::Link`] in spin mode): on a core shared with the peer, a pure spin would hold it
/// for a whole time slice.
pub const SPINS_PER_YIELD: u32 = 64;

/// Spins until `deadline` without ever sleeping, yielding the core every
/// [`SPINS_PER_YIELD`] polls; returns the wake-up time (≥ `deadline`).
///
/// The plant's clock with `clock = "spin"`: a thread that sleeps lets its vCPU halt, and on a
/// VM the halted vCPU is not always given back in time (a 1-kHz loop that sleeps until 200 µs
/// before each tick was more than 1 ms late at 0.47–0.87 % of its ticks on this 2-vCPU VM, a
/// spinning one never more than 64–476 µs; BENCHMARKS.md). A spinning clock keeps its vCPU.
#[inline]
pub fn spin_until(deadline: Instant) -> Instant {
    let mut spins = 0u32;
    loop {
        let now = Instant::now();
        if now >= deadline {
            return now;
        }
        spins = spins.wrapping_add(1);
        if spins % SPINS_PER_YIELD == 0 {
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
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
    fn spin_until_never_returns_early() {
        for us in [0u64, 1, 50, 700] {
            let due = Instant::now() + Duration::from_micros(us);
            let woke = spin_until(due);
            assert!(woke >= due && Instant::now() >= due, "{us} µs");
        }
    }

    #[test]
    fn sleep_until_never_wakes_early() {
        let t0 = Instant::now();
        let mut margin = WakeMargin::new();
        for k in 1..=20u64 {
            let due = t0 + Duration::from_micros(300 * k);
            let woke = sleep_until(due, &mut margin);
            assert!(woke >= due, "tick {k} woke before its deadline");
        }
        // A deadline in the past returns at once.
        let past = Instant::now() - Duration::from_millis(1);
        assert!(sleep_until(past, &mut margin) >= past);
    }

    #[test]
    fn the_margin_follows_the_overshoot_within_its_bounds() {
        let t0 = Instant::now();
        let us = Duration::from_micros;
        let mut m = WakeMargin::new();
        assert_eq!(m.margin(), INITIAL_MARGIN);
        // A constant overshoot of 40 µs: mean 40, deviation decays from 10 towards 0.
        m.record(t0, t0 + us(40));
        assert_eq!(m.margin(), us(80), "40 + 4 * 10");
        for _ in 0..2000 {
            m.record(t0, t0 + us(40));
        }
        let got = m.margin().as_secs_f64() * 1e6;
        assert!((got - 40.0).abs() < 0.01, "{got}");
        // Tiny overshoots hit the floor, huge ones the ceiling.
        for _ in 0..2000 {
            m.record(t0, t0 + Duration::from_nanos(100));
        }
        assert_eq!(m.margin(), MIN_MARGIN);
        for _ in 0..2000 {
            m.record(t0, t0 + Duration::from_secs(1));
        }
        assert_eq!(m.margin(), MAX_MARGIN);
        // An early wake-up (an event) is no overshoot.
        let n = m.samples();
        m.record(t0 + us(10), t0);
        assert_eq!(m.samples(), n);
    }

    #[test]
    fn the_phase_keeps_the_earliest_arrival_and_predicts_the_next() {
        let t0 = Instant::now();
        let us = Duration::from_micros;
        let mut p = Phase::new(us(1000));
        assert_eq!(p.due(1), None);
        p.arrived(3, t0 + us(3005));
        assert_eq!(p.due(4), Some(t0 + us(4005)));
        p.arrived(4, t0 + us(4001));
        assert_eq!(p.due(5), Some(t0 + us(5001)), "an earlier arrival wins");
        p.arrived(5, t0 + us(5001) + Duration::from_nanos(4096 * 300));
        assert_eq!(
            p.due(6),
            Some(t0 + us(6001) + Duration::from_nanos(300)),
            "a late one moves it by 1/4096"
        );
    }
}

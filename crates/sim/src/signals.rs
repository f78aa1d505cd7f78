//! The one signal policy of every long-running command: SIGINT and SIGTERM become a flag
//! that the loops poll, so a run stops cleanly at its next row, flushes its writers, marks
//! its folder `PARTIAL` with the reason and writes its metrics, marked incomplete.
//!
//! A second signal less than [`FORCE_WINDOW`] after the previous one ends the process at
//! once with exit status [`EXIT_INTERRUPTED`] (`_exit` from the handler: nothing more is
//! flushed), for a user who does not want to wait for the clean stop.
//!
//! A command line (not a library user) also starts the [`watchdog`]: once a signal has
//! arrived, a process that is not inside a [`clean_stop`] section (a loop that polls
//! [`received`] and then writes its outcome) ends within [`WATCHDOG_POLL`] with
//! [`EXIT_INTERRUPTED`], so a command blocked anywhere else (reading its inputs, fitting,
//! drawing) still ends within a second.
//!
//! iceoryx2's own handler is disabled on the nodes of the processes, so this handler is
//! the only one. Without [`install`], [`received`] stays `None` (a library user's process
//! keeps its own signal handling).

use std::sync::atomic::{AtomicI32, AtomicI64, AtomicUsize, Ordering};

/// Exit status of a command stopped by a signal (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// A second signal within this window of the previous one exits at once.
pub const FORCE_WINDOW: std::time::Duration = std::time::Duration::from_secs(2);

/// The first termination signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// CLOCK_MONOTONIC time of the last signal, ns (meaningful once `RECEIVED` is set).
static LAST_NS: AtomicI64 = AtomicI64::new(0);

/// CLOCK_MONOTONIC now, ns; async-signal-safe (clock_gettime is on the POSIX list).
// `time_t` and `c_long` are i64 here, but not on every target.
#[allow(clippy::useless_conversion)]
fn monotonic_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC is always supported.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    i64::from(ts.tv_sec)
        .saturating_mul(1_000_000_000)
        .saturating_add(i64::from(ts.tv_nsec))
}

/// The handler: only atomics, clock_gettime and _exit, all async-signal-safe.
extern "C" fn on_signal(sig: libc::c_int) {
    let now = monotonic_ns();
    let first = RECEIVED
        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
        .is_ok();
    let previous = LAST_NS.swap(now, Ordering::SeqCst);
    if !first && now.saturating_sub(previous) < FORCE_WINDOW.as_nanos() as i64 {
        // SAFETY: _exit is async-signal-safe; it ends the process without running any
        // destructor or atexit handler.
        unsafe { libc::_exit(i32::from(EXIT_INTERRUPTED)) }
    }
}

/// Installs the handler for SIGINT and SIGTERM (idempotent).
pub fn install() {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: the handler is async-signal-safe (see `on_signal`); the sigaction struct
        // is fully initialised (zeroed, then the handler and an empty mask).
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::sigemptyset(&mut action.sa_mask);
            // No SA_RESTART: a signal must cut a blocking wait short so that the loop sees it.
            action.sa_flags = 0;
            libc::sigaction(sig, &action, std::ptr::null_mut());
        }
    }
}

/// How often the [`watchdog`] looks for a signal outside a [`clean_stop`] section.
pub const WATCHDOG_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// Sections that stop cleanly on a signal (see [`clean_stop`]).
static CLEAN_STOPS: AtomicUsize = AtomicUsize::new(0);

/// A section of a command that polls [`received`] and stops cleanly: while one is alive the
/// [`watchdog`] leaves the process alone. Dropping it ends the section.
#[must_use = "the section ends when the guard is dropped"]
#[derive(Debug)]
pub struct CleanStop(());

impl Drop for CleanStop {
    fn drop(&mut self) {
        CLEAN_STOPS.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Starts a section that stops cleanly on a signal (its loops poll [`received`]).
pub fn clean_stop() -> CleanStop {
    CLEAN_STOPS.fetch_add(1, Ordering::SeqCst);
    CleanStop(())
}

/// Starts (once) the thread that ends the process with [`EXIT_INTERRUPTED`] when a signal
/// has arrived and no [`clean_stop`] section is running, within [`WATCHDOG_POLL`]; it says so
/// on stderr first. For the command line only: a library user keeps its own policy.
pub fn watchdog() {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        let spawned = std::thread::Builder::new()
            .name("signal-watchdog".into())
            .spawn(|| {
                loop {
                    std::thread::sleep(WATCHDOG_POLL);
                    let sig = RECEIVED.load(Ordering::SeqCst);
                    if sig != 0 && CLEAN_STOPS.load(Ordering::SeqCst) == 0 {
                        eprintln!("error: interrupted by {}", name(sig));
                        // SAFETY: _exit ends the process at once; nothing the command was
                        // doing outside a clean-stop section has output to flush.
                        unsafe { libc::_exit(i32::from(EXIT_INTERRUPTED)) }
                    }
                }
            });
        // Without the thread, signals keep the flag policy alone.
        drop(spawned);
    });
}

/// The first termination signal received so far, if any (SIGINT or SIGTERM).
#[inline]
pub fn received() -> Option<i32> {
    match RECEIVED.load(Ordering::Relaxed) {
        0 => None,
        sig => Some(sig),
    }
}

/// The name of a signal: `SIGINT`, `SIGTERM`, `SIGKILL`, … or `signal N`.
pub fn name(sig: i32) -> String {
    match sig {
        libc::SIGINT => "SIGINT".into(),
        libc::SIGTERM => "SIGTERM".into(),
        libc::SIGKILL => "SIGKILL".into(),
        libc::SIGHUP => "SIGHUP".into(),
        libc::SIGQUIT => "SIGQUIT".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGPIPE => "SIGPIPE".into(),
        _ => format!("signal {sig}"),
    }
}

/// The reason of a run stopped by `sig` after `step` of `steps` control steps, as
/// `PARTIAL` states it: `interrupted by SIGINT at step 1234 of 10000`.
pub fn interrupted_at(sig: i32, step: u64, steps: u64) -> String {
    format!("interrupted by {} at step {step} of {steps}", name(sig))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_reasons() {
        assert_eq!(name(libc::SIGINT), "SIGINT");
        assert_eq!(name(libc::SIGTERM), "SIGTERM");
        assert_eq!(name(64), "signal 64");
        assert_eq!(
            interrupted_at(libc::SIGTERM, 1234, 10000),
            "interrupted by SIGTERM at step 1234 of 10000"
        );
    }

    #[test]
    fn the_clock_is_monotonic_and_in_nanoseconds() {
        let a = monotonic_ns();
        std::thread::sleep(std::time::Duration::from_millis(20));
        let b = monotonic_ns();
        assert!((15_000_000..2_000_000_000).contains(&(b - a)), "{a} {b}");
    }
}

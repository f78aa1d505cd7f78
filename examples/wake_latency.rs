//! How late does this machine wake a periodic loop? The floor under `stewart deploy --mode
//! realtime`, measured without any IPC.
//!
//! Two 1-kHz loops run one after the other on the calling thread (pin it with `taskset -c N`
//! to measure one core):
//!
//! - **sleep**: sleeps until `--margin` µs before each tick, then spins to it (the plant's
//!   `clock = "sleep"`);
//! - **spin**: spins to every tick, never sleeping (the plant's `clock = "spin"`, without the
//!   yield it makes every 64 polls for a peer on the same core).
//!
//! For each it prints how often the loop reached its tick more than 50 µs … 5 ms late, and the
//! worst case. On a VM a sleeping vCPU is halted and not always given back in time; a
//! spinning one is. A tick more than about a period late is a missed deadline in the realtime
//! loop, whatever the controller does.
//!
//! ```sh
//! cargo run --release --example wake_latency -- --seconds 20 --margin 200
//! taskset -c 0 target/release/examples/wake_latency --seconds 60
//! ```

use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Lateness thresholds reported, µs.
const EDGES_US: [u64; 7] = [50, 100, 200, 500, 1000, 2000, 5000];

/// Longest run, s (a typo must not start an hour-long loop).
const MAX_SECONDS: f64 = 3600.0;

/// How each tick of one loop went.
struct Lateness {
    ticks: u64,
    over: [u64; EDGES_US.len()],
    worst: Duration,
}

/// Runs `ticks` ticks of `period`; `margin` = `None` spins throughout.
fn run(ticks: u64, period: Duration, margin: Option<Duration>) -> Lateness {
    let start = Instant::now();
    let mut out = Lateness {
        ticks,
        over: [0; EDGES_US.len()],
        worst: Duration::ZERO,
    };
    let step = period.as_nanos() as u64;
    for k in 1..=ticks {
        let due = start + Duration::from_nanos(step * k);
        if let Some(m) = margin {
            let now = Instant::now();
            if let Some(wake) = due.checked_sub(m).filter(|w| *w > now) {
                std::thread::sleep(wake - now);
            }
        }
        let mut now = Instant::now();
        while now < due {
            std::hint::spin_loop();
            now = Instant::now();
        }
        let late = now - due;
        out.worst = out.worst.max(late);
        for (n, edge) in out.over.iter_mut().zip(EDGES_US) {
            *n += u64::from(late > Duration::from_micros(edge));
        }
    }
    out
}

fn print(name: &str, l: &Lateness) {
    println!(
        "{name}: {} ticks, worst {:.0} µs late",
        l.ticks,
        l.worst.as_secs_f64() * 1e6
    );
    for (edge, n) in EDGES_US.iter().zip(l.over) {
        println!(
            "  > {edge:>4} µs late: {n:>7} ({:.3} %)",
            n as f64 * 100.0 / l.ticks.max(1) as f64
        );
    }
}

/// `--seconds S` (default 20) and `--margin US` (default 200).
fn parse(args: &[String]) -> Result<(f64, u64), String> {
    let (mut seconds, mut margin) = (20.0, 200u64);
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--seconds" => {
                seconds = value
                    .parse::<f64>()
                    .ok()
                    .filter(|s| s.is_finite() && *s > 0.0 && *s <= MAX_SECONDS)
                    .ok_or_else(|| {
                        format!(
                            "--seconds: `{value}` is not a number of seconds in (0, {MAX_SECONDS}]"
                        )
                    })?
            }
            "--margin" => {
                margin = value
                    .parse::<u64>()
                    .ok()
                    .filter(|m| *m <= 1000)
                    .ok_or_else(|| {
                        format!("--margin: `{value}` is not a whole number of µs in 0..=1000")
                    })?
            }
            other => {
                return Err(format!(
                    "unknown flag `{other}`; the flags are --seconds and --margin"
                ));
            }
        }
    }
    Ok((seconds, margin))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (seconds, margin) = match parse(&args) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("wake_latency: {e}");
            return ExitCode::from(2);
        }
    };
    let period = Duration::from_millis(1);
    let ticks = (seconds * 1000.0).round() as u64;
    println!("1 kHz for {seconds} s per loop; sleep margin {margin} µs");
    print(
        "sleep",
        &run(ticks, period, Some(Duration::from_micros(margin))),
    );
    print("spin", &run(ticks, period, None));
    ExitCode::SUCCESS
}

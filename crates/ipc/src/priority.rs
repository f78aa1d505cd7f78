//! Optional real-time scheduling of the plant and controller processes (`--priority`) and
//! their placement on cores (`--cpu`).

use super::errors::IpcError;

/// Puts the calling process under `SCHED_FIFO` at `priority` (1-99); needs root or
/// CAP_SYS_NICE. Under load this is what keeps a 1 kHz loop on its deadlines.
pub fn set_fifo_priority(priority: i32) -> Result<(), IpcError> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: sched_setscheduler on our own process (pid 0) with a valid, initialised param.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc != 0 {
        return Err(IpcError::Priority {
            priority,
            source: std::io::Error::last_os_error(),
        });
    }
    Ok(())
}

/// The CPUs this process may run on (its affinity mask), in increasing order.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; sched_getaffinity fills it for pid 0.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let rc =
        unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) };
    if rc != 0 {
        return Vec::new();
    }
    (0..libc::CPU_SETSIZE as usize)
        // SAFETY: `cpu` is below CPU_SETSIZE, the size of the set.
        .filter(|&cpu| unsafe { libc::CPU_ISSET(cpu, &set) })
        .collect()
}

/// Pins the calling process (all its threads started afterwards, too) to CPU `cpu`, which
/// must be one of [`allowed_cpus`].
pub fn pin_to_cpu(cpu: usize) -> Result<(), IpcError> {
    let allowed = allowed_cpus();
    if !allowed.contains(&cpu) {
        return Err(IpcError::Cpu {
            cpu,
            allowed,
            source: None,
        });
    }
    // SAFETY: a zeroed cpu_set_t is a valid empty set, `cpu` < CPU_SETSIZE (it is allowed).
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    unsafe { libc::CPU_SET(cpu, &mut set) };
    // SAFETY: sched_setaffinity on our own process (pid 0) with an initialised set.
    let rc = unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) };
    if rc != 0 {
        return Err(IpcError::Cpu {
            cpu,
            allowed,
            source: Some(std::io::Error::last_os_error()),
        });
    }
    Ok(())
}

/// Applies `--priority` and `--cpu` to the calling process.
pub fn apply_scheduling(priority: Option<i32>, cpu: Option<usize>) -> Result<(), IpcError> {
    if let Some(cpu) = cpu {
        pin_to_cpu(cpu)?;
    }
    if let Some(p) = priority {
        set_fifo_priority(p)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinning_leaves_one_cpu_in_the_mask() {
        let allowed = allowed_cpus();
        let last = *allowed.last().unwrap();
        // Affinity is per thread on Linux: pin a fresh thread, not the test harness.
        let seen = std::thread::spawn(move || {
            pin_to_cpu(last).unwrap();
            allowed_cpus()
        })
        .join()
        .unwrap();
        assert_eq!(seen, vec![last]);
    }

    #[test]
    fn a_cpu_outside_the_mask_is_refused_with_the_allowed_ones() {
        let allowed = allowed_cpus();
        assert!(!allowed.is_empty());
        let outside = libc::CPU_SETSIZE as usize + 7;
        let err = pin_to_cpu(outside).unwrap_err().to_string();
        let listed = allowed
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        assert!(err.contains(&format!("--cpu {outside}")), "{err}");
        assert!(err.contains(&listed), "{err}");
    }
}

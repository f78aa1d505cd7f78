//! Optional real-time scheduling of the plant and controller processes (`--priority`).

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

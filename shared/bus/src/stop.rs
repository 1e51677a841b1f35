//! The process-wide termination request: SIGINT or SIGTERM, caught by iceoryx2's signal handler.
//!
//! iceoryx2 installs its handler for both signals the first time it is asked (done by
//! [`Bus::open`](crate::Bus::open)). Its query clears the signal it reports, so the answer is
//! latched here: once a stop was requested, every later query in the process says so.

use core::sync::atomic::{AtomicBool, Ordering};

use iceoryx2_bb_posix::signal::SignalHandler;

static STOP: AtomicBool = AtomicBool::new(false);

/// Whether SIGINT or SIGTERM arrived (or [`request_stop`] was called) since the process started.
///
/// Costs an atomic load once a stop was requested, else a short uncontended lock; the waiting
/// loops of [`Subscriber`](crate::Subscriber) query it at most every few µs.
pub fn stop_requested() -> bool {
    if STOP.load(Ordering::Relaxed) {
        return true;
    }
    if SignalHandler::termination_requested() {
        STOP.store(true, Ordering::Relaxed);
        return true;
    }
    false
}

/// Asks every waiting loop of this process to end, as SIGTERM would.
pub fn request_stop() {
    STOP.store(true, Ordering::Relaxed);
}

/// Installs iceoryx2's SIGINT/SIGTERM handler (idempotent).
pub(crate) fn install_handler() {
    let _ = stop_requested();
}

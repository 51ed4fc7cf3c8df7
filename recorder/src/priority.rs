//! The recorder's threads run below the vehicle's.

/// Run the calling thread at a lower scheduling priority (nice 10): the recorder's threads
/// yield the CPU to the vehicle's. Best effort: a refusal is ignored.
pub fn yield_to_the_vehicle() {
    // SAFETY: gettid and setpriority have no memory preconditions; on Linux the nice value
    // is per thread, and raising it needs no privilege.
    unsafe {
        let tid = libc::gettid();
        libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, 10);
    }
}

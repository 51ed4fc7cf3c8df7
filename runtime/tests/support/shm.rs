//! Helpers of the shared-memory tests: helper processes and unique service names.

#![allow(dead_code)]

use std::process::{Child, Command, Stdio};
use std::time::{SystemTime, UNIX_EPOCH};

use glide_runtime::shm::ShmConfig;

/// The environment variable that turns a re-executed test binary into a helper process.
pub(crate) const ROLE_ENV: &str = "GLIDE_SHM_TEST_ROLE";
/// The environment variable carrying the service prefix to the helper.
pub(crate) const PREFIX_ENV: &str = "GLIDE_SHM_TEST_PREFIX";

/// A prefix no other test (or test run) uses.
pub(crate) fn unique_prefix(test: &str) -> String {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos();
    format!("glide/test-{}-{nanos}/{test}", std::process::id())
}

/// A config whose services live under `prefix`.
pub(crate) fn config(prefix: &str) -> ShmConfig {
    ShmConfig { prefix: prefix.to_owned(), ..ShmConfig::default() }
}

/// Re-run this test binary as a helper: only the test `helper_test` runs, and it acts as
/// `role` because the environment says so.
pub(crate) fn spawn_helper(helper_test: &str, role: &str, prefix: &str) -> Child {
    Command::new(std::env::current_exe().unwrap())
        .args(["--exact", helper_test, "--include-ignored", "--nocapture", "--test-threads=1"])
        .env(ROLE_ENV, role)
        .env(PREFIX_ENV, prefix)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("re-executing the test binary")
}

/// The byte a test frame holds at `i`.
pub(crate) fn pattern(frame_id: u64, i: usize) -> u8 {
    (i as u64).wrapping_mul(31).wrapping_add(frame_id) as u8
}

/// What follows `marker` on the first helper line holding it (libtest prints its own text
/// around a test's output, `test NAME ... ` on the same line). Panics if the helper exits first.
pub(crate) fn read_marker(out: &mut impl std::io::BufRead, marker: &str) -> String {
    let mut line = String::new();
    loop {
        line.clear();
        let n = out.read_line(&mut line).expect("reading the helper's output");
        assert!(n > 0, "the helper exited before printing {marker}");
        if let Some(at) = line.find(marker) {
            return line[at + marker.len()..].trim().to_owned();
        }
    }
}

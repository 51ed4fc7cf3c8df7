//! A process-isolated actor answers, is SIGKILLed, is restarted by its supervisor as a new
//! process, and answers again; `status` lists it as a `process` child.

mod support;

use std::sync::Arc;
use std::time::{Duration, Instant};

use glide_runtime::isolation::{
    process_child, run_child, ChildArgs, ChildCommand, IsolatedActor, IsolatedMsg, IsolationConfig, CHILD_NAME_ENV,
};
use glide_runtime::supervisor::{
    Handle, Hardware, OperatorReset, RestartIntensity, RestartType, SafeState, Strategy, SupervisionTree,
    SupervisorSpec,
};
use support::shm::unique_prefix;

// Liveness bound for real processes on a loaded machine, not a speed claim.
const DEADLINE: Duration = Duration::from_secs(60);

/// The hosted actor: an accumulator whose state lives only in its process, answering with
/// its pid and running total (8 + 8 bytes, little-endian).
struct Accumulator {
    total: u64,
}

impl IsolatedActor for Accumulator {
    fn handle(&mut self, request: &[u8]) -> Result<Vec<u8>, String> {
        if request == b"segv" {
            // Stands in for a crash in native code (ONNX Runtime): a real SIGSEGV.
            // SAFETY: none — writing through a null pointer is the point; the process dies.
            unsafe { std::ptr::null_mut::<u8>().write_volatile(1) };
        }
        let add: [u8; 8] = request.try_into().map_err(|_| format!("expected 8 bytes, got {}", request.len()))?;
        self.total += u64::from_le_bytes(add);
        let mut out = u64::from(std::process::id()).to_le_bytes().to_vec();
        out.extend_from_slice(&self.total.to_le_bytes());
        Ok(out)
    }
}

/// The isolated child: this test binary re-executed with the supervisor's environment.
#[test]
#[ignore = "helper process, started by the supervisor in process_isolated_actor_survives_sigkill"]
fn helper_isolated_child() {
    if std::env::var_os(CHILD_NAME_ENV).is_none() {
        return;
    }
    let args = ChildArgs::from_env().unwrap();
    run_child(&args, &IsolationConfig::default(), &mut Accumulator { total: 0 }).unwrap();
}

struct NoSafeState;

impl SafeState for NoSafeState {
    fn name(&self) -> &str {
        "test-none"
    }
    fn hold(&self, reset: &OperatorReset) {
        while !reset.wait_timeout(Duration::from_millis(50)) {}
    }
}

async fn add(handle: &Handle<IsolatedMsg>, n: u64) -> Option<(u32, u64)> {
    let call = handle.call(|reply| IsolatedMsg::Call { request: n.to_le_bytes().to_vec(), reply }, DEADLINE).await;
    let bytes = call.ok()?.ok()?;
    let pid = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as u32;
    Some((pid, u64::from_le_bytes(bytes[8..16].try_into().unwrap())))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn process_isolated_actor_survives_sigkill() {
    let prefix = unique_prefix("isolation");
    let command = ChildCommand {
        program: std::env::current_exe().unwrap(),
        args: ["--exact", "helper_isolated_child", "--include-ignored", "--nocapture", "--test-threads=1"]
            .map(Into::into)
            .to_vec(),
        env: Vec::new(),
    };
    let spec = SupervisorSpec::new(Strategy::OneForOne).child(
        process_child("accumulator", RestartType::Permanent, &prefix, command, IsolationConfig::default())
            // Two crashes within seconds are expected here; OTP's default (1 in 5 s) would escalate.
            .with_intensity(RestartIntensity { max_restarts: 5, period: Duration::from_secs(30) }),
    );
    let tree = SupervisionTree::new("testcar", spec, Arc::new(NoSafeState), Hardware::Simulated).unwrap();
    tree.start().await.unwrap();
    let handle = tree.registry().handle::<IsolatedMsg>("accumulator").unwrap();

    let (pid, total) = add(&handle, 5).await.expect("the isolated actor answers");
    assert_eq!(total, 5);
    assert_ne!(pid, std::process::id(), "the actor runs in another process");
    let status = tree.registry().status_of("accumulator").unwrap();
    assert_eq!((status.kind.as_str(), status.incarnation), ("process", 1));
    assert_eq!(status.os_pid, Some(pid), "glide status shows the child's process");

    let killed = std::process::Command::new("kill").args(["-KILL", &pid.to_string()]).status().unwrap();
    assert!(killed.success());

    // The supervisor sees the exit and starts a new process; a call made meanwhile is
    // buffered by the handle or refused, so retry until the new incarnation answers.
    let end = Instant::now() + DEADLINE;
    let (new_pid, new_total) = loop {
        assert!(Instant::now() < end, "no answer from a restarted child");
        if let Some((p, t)) = add(&handle, 7).await {
            if p != pid {
                break (p, t);
            }
        }
    };
    // A new process: the accumulated state was the dead process's and went with it.
    assert_eq!(new_total, 7);
    assert_ne!(new_pid, pid);
    let status = tree.registry().status_of("accumulator").unwrap();
    assert_eq!(status.kind, "process");
    assert_eq!((status.incarnation, status.restarts), (2, 1));
    assert_eq!(status.os_pid, Some(new_pid));
    let failure = status.last_failure.expect("the kill is recorded");
    assert!(format!("{failure:?}").contains("SIGKILL"), "{failure:?}");

    // A failing request is reported, and the child carries on.
    let bad = handle.call(|reply| IsolatedMsg::Call { request: vec![1, 2, 3], reply }, DEADLINE).await.unwrap();
    assert!(bad.unwrap_err().to_string().contains("expected 8 bytes"));
    assert_eq!(add(&handle, 1).await, Some((new_pid, 8)));

    // A segfault in the child: the call in flight fails at once with the cause, and the
    // supervisor starts a third process.
    let crashed = handle.call(|reply| IsolatedMsg::Call { request: b"segv".to_vec(), reply }, DEADLINE).await.unwrap();
    let why = crashed.unwrap_err().to_string();
    assert!(why.contains("SIGSEGV"), "{why}");
    let end = Instant::now() + DEADLINE;
    let third = loop {
        assert!(Instant::now() < end, "no answer after the segfault");
        if let Some((p, t)) = add(&handle, 2).await {
            break (p, t);
        }
    };
    assert_ne!(third.0, new_pid);
    assert_eq!(third.1, 2);
    let status = tree.registry().status_of("accumulator").unwrap();
    assert_eq!((status.incarnation, status.restarts), (3, 2));

    tree.shutdown().await.unwrap();
    assert_eq!(tree.registry().status_of("accumulator").unwrap().os_pid, None, "no process once stopped");
}

//! Process isolation: what it costs the planner to run in its own process.
//!
//! The planner actor forwards every input to its core; isolated
//! (`isolation = "process"`), each input is a request/reply round trip over iceoryx2 to a
//! child process hosting [`PlannerHost`]. Measured, from the call to holding the decoded
//! reply, for a pose (a few dozen bytes) and a whole 300 x 300 planning window (90 kB), the
//! inputs the planner takes most often and the largest one:
//!
//! * `in_process`: the same input given to a [`PlannerCore`] directly (the baseline);
//! * `isolated`: [`IsolatedClient::call`] to the child (this benchmark's binary, re-executed
//!   as the child), encode and decode included;
//! * `unix_socket`: the same request bytes echoed by a thread through a Unix stream socket
//!   pair and read back whole (a copying IPC round trip, for comparison).
//!
//! No target is set: the figures say what isolating the planner costs per input.

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::sync::Arc;

use glide_bench::{print_summary, round3, Samples};
use glide_mapping::actor::GridUpdate;
use glide_mapping::{Mapper, MappingConfig};
use glide_messages::geometry::{Point2, Pose2};
use glide_planner::core::{PlannerCore, PlannerInput};
use glide_planner::isolated::{decode_reply, encode_request, PlannerHost, MESSAGE_MARGIN_BYTES};
use glide_planner::PlannerConfig;
use glide_runtime::config::UgvParams;
use glide_runtime::isolation::{run_child, ChildArgs, ChildCommand, IsolatedClient, IsolationConfig, ProcessChildArgs};
use serde_json::json;

const ITERATIONS: usize = 2000;
const WARMUP: usize = 100;

fn channel() -> IsolationConfig {
    IsolationConfig { max_message_bytes: 90_000 + MESSAGE_MARGIN_BYTES, ..IsolationConfig::default() }
}

fn window() -> GridUpdate {
    let mut mapper = Mapper::new(MappingConfig::default(), &UgvParams::default());
    let change = mapper.refresh(Point2::default()).expect("window");
    let v = mapper.view();
    GridUpdate { geometry: v.geometry, cells: Arc::from(v.cells), change, encloses_area: false }
}

fn inputs() -> Vec<(&'static str, PlannerInput)> {
    vec![("pose", PlannerInput::Pose(Pose2::new(1.0, 2.0, 0.3))), ("window_90kB", PlannerInput::Map(window()))]
}

fn in_process(input: &PlannerInput) -> Samples {
    let mut core = PlannerCore::new(PlannerConfig::default(), &UgvParams::default());
    let mut samples = Samples::with_capacity(ITERATIONS);
    for i in 0..WARMUP + ITERATIONS {
        let input = input.clone();
        let t0 = std::time::Instant::now();
        let plan = core.on(input, i as u64, 0);
        let d = t0.elapsed();
        assert!(plan.is_none(), "no target: nothing to plan");
        if i >= WARMUP {
            samples.push(d);
        }
    }
    samples
}

async fn isolated(client: &mut IsolatedClient, input: &PlannerInput) -> Samples {
    let mut samples = Samples::with_capacity(ITERATIONS);
    for i in 0..WARMUP + ITERATIONS {
        let t0 = std::time::Instant::now();
        let reply = client.call(&encode_request(input, i as u64, 0)).await.expect("the child answers");
        let plan = decode_reply(&reply).expect("a reply");
        let d = t0.elapsed();
        assert!(plan.is_none());
        if i >= WARMUP {
            samples.push(d);
        }
    }
    samples
}

fn unix_socket(input: &PlannerInput) -> Samples {
    let request = encode_request(input, 1, 0);
    let (mut near, mut far) = UnixStream::pair().expect("socket pair");
    let len = request.len();
    let echo = std::thread::spawn(move || {
        let mut buf = vec![0u8; len];
        for _ in 0..WARMUP + ITERATIONS {
            far.read_exact(&mut buf).expect("read");
            far.write_all(&buf).expect("write");
        }
    });
    let mut back = vec![0u8; len];
    let mut samples = Samples::with_capacity(ITERATIONS);
    for i in 0..WARMUP + ITERATIONS {
        let t0 = std::time::Instant::now();
        near.write_all(&request).expect("write");
        near.read_exact(&mut back).expect("read");
        let d = t0.elapsed();
        if i >= WARMUP {
            samples.push(d);
        }
    }
    echo.join().expect("echo thread");
    samples
}

fn main() {
    // Re-executed by the supervisor side below: host the planner core and answer.
    if let Ok(args) = ChildArgs::from_env() {
        let mut host = PlannerHost::new(PlannerConfig::default(), &UgvParams::default());
        run_child(&args, &channel(), &mut host).expect("hosting the planner");
        return;
    }
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build().expect("tokio");
    let prefix = format!("glide/bench-isolation-{}/ugv", std::process::id());
    let args = ProcessChildArgs {
        name: "planner".into(),
        prefix,
        command: ChildCommand { program: std::env::current_exe().expect("exe"), args: Vec::new(), env: Vec::new() },
        config: channel(),
    };
    let mut fields = serde_json::Map::new();
    let mut client = runtime.block_on(IsolatedClient::start(args, None, |_| {})).expect("the child starts");
    for (label, input) in inputs() {
        let local = in_process(&input);
        let remote = runtime.block_on(isolated(&mut client, &input));
        let socket = unix_socket(&input);
        fields.insert(
            label.into(),
            json!({
                "request_bytes": encode_request(&input, 1, 0).len(),
                "in_process": local.summary(),
                "isolated": remote.summary(),
                "unix_socket": socket.summary(),
                "isolation_overhead_p50_us": round3(remote.quantile_us(0.5) - local.quantile_us(0.5)),
            }),
        );
    }
    runtime.block_on(client.stop());
    print_summary("isolation", serde_json::Value::Object(fields));
}

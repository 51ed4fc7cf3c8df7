//! The flight recorder's cost on a live vehicle: `glide run --simulate` drives the UGV
//! around a wall to a victim in real time, with the recorder on and off, interleaved
//! (on, off, on, off), and the process's CPU time per second of mission and the bytes it
//! recorded per minute are compared. The recorder-off runs are the baseline: the cost is
//! the difference of CPU seconds per mission second, and the ratio of the two. Writes
//! `bench/results/recorder.json`.
//!
//! Run: `cargo bench -p glide --bench recorder`.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use glide_bench::{print_summary, round3};

/// One wall across the line from the start to the victim (`config/worlds/one-wall.toml`).
const WORLD: &str = include_str!("../config/worlds/one-wall.toml");

/// Liveness deadline of one mission (about 25 s of driving on an idle machine).
const DEADLINE: Duration = Duration::from_secs(240);

/// One mission: CPU seconds of the process, seconds of mission, bytes recorded.
struct Run {
    cpu_s: f64,
    mission_s: f64,
    bytes: u64,
}

/// CPU seconds (user and system) of process `pid` so far.
fn cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // The fields after the command's closing parenthesis, from `state`: utime and stime
    // (fields 14 and 15 of proc(5)) are the 12th and 13th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    (ticks(11) + ticks(12)) / hz
}

fn dir_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir).into_iter().flatten().flatten().filter_map(|e| e.metadata().ok()).map(|m| m.len()).sum()
}

fn mission(record: bool, n: usize) -> Run {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("world.toml"), WORLD).unwrap();
    let recordings = dir.path().join("recordings");
    let config = dir.path().join("ugv.toml");
    std::fs::write(
        &config,
        format!(
            "[vehicle]\nname = \"ugv\"\n\n[recorder]\nenabled = {record}\ndir = {:?}\n\n[supervisor]\nruntime_dir = {:?}\n\n[shm]\nprefix = \"glide/recorder-bench-{}-{n}/ugv\"\n\n[live]\nworld = {:?}\n",
            recordings,
            dir.path().join("run"),
            std::process::id(),
            dir.path().join("world.toml"),
        ),
    )
    .unwrap();
    let log = dir.path().join("glide.log");
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_glide"))
        .args(["run", "--simulate", "--config"])
        .arg(&config)
        .env("XDG_STATE_HOME", dir.path().join("state"))
        .stdout(Stdio::null())
        .stderr(Stdio::from(std::fs::File::create(&log).unwrap()))
        .spawn()
        .unwrap();
    let pid = child.id();
    let reached = loop {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        if text.contains("victim reached") {
            break true;
        }
        if child.try_wait().unwrap().is_some() || started.elapsed() > DEADLINE {
            break false;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let (cpu, mission_s) = (cpu_s(pid), started.elapsed().as_secs_f64());
    // SAFETY: kill has no memory preconditions; the child is ours and not yet reaped.
    unsafe { libc::kill(pid as i32, libc::SIGTERM) };
    let _ = child.wait();
    assert!(
        reached,
        "mission {n} (recorder {record}) did not reach the victim:\n{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    Run { cpu_s: cpu, mission_s, bytes: dir_bytes(&recordings) }
}

fn main() {
    let runs: Vec<(bool, Run)> =
        [true, false, true, false].into_iter().enumerate().map(|(n, on)| (on, mission(on, n))).collect();
    let mean = |on: bool, f: &dyn Fn(&Run) -> f64| {
        let xs: Vec<f64> = runs.iter().filter(|(o, _)| *o == on).map(|(_, r)| f(r)).collect();
        xs.iter().sum::<f64>() / xs.len() as f64
    };
    let per_s = |r: &Run| r.cpu_s / r.mission_s;
    let (on, off) = (mean(true, &per_s), mean(false, &per_s));
    let bytes_per_min = mean(true, &|r| r.bytes as f64 / r.mission_s * 60.0);
    print_summary(
        "recorder",
        serde_json::json!({
            "vehicle": "ugv, glide run --simulate, one-wall world, default [recorder]",
            "runs": runs.iter().map(|(on, r)| serde_json::json!({
                "recorder": on, "cpu_s": round3(r.cpu_s), "mission_s": round3(r.mission_s), "bytes": r.bytes,
            })).collect::<Vec<_>>(),
            "cpu_s_per_mission_s_recording": round3(on),
            "cpu_s_per_mission_s_baseline": round3(off),
            "recorder_cpu_s_per_mission_s": round3(on - off),
            "ratio": round3(on / off),
            "bytes_per_minute": bytes_per_min.round(),
        }),
    );
}

//! The three-process fleet on one machine under `--simulate`: the shipped ugv, uav-search
//! and uav-scout configs run side by side (one control socket each, one MAVLink port per
//! UAV), every tree comes up, each UAV's bridge finds its simulated PX4, the three connect
//! over the Zenoh link on loopback (each sees the other two and is told their heartbeats),
//! `glide engage` is taken by the ground vehicle and refused by the UAVs, and all three stop
//! cleanly on SIGTERM.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const GLIDE: &str = env!("CARGO_BIN_EXE_glide");
/// Liveness deadline on the real processes, generous for a shared 2-core machine.
const DEADLINE: Duration = Duration::from_secs(60);

/// Kill the children if the test fails before they are stopped.
struct Guard(Vec<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn status(config: &Path, run: &Path) -> Option<serde_json::Value> {
    let out = Command::new(GLIDE)
        .args(["status", "--json", "--config", config.to_str()?, "--runtime-dir", run.to_str()?])
        .output()
        .ok()?;
    out.status.success().then(|| serde_json::from_slice(&out.stdout).ok()).flatten()
}

fn free_udp_port() -> u16 {
    glide_runtime::ports::free_loopback_port().unwrap()
}

fn free_tcp_port() -> u16 {
    glide_runtime::ports::free_loopback_port().unwrap()
}

#[test]
fn ugv_and_both_uavs_run_side_by_side() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    // Every vehicle file names the fleet file beside it.
    std::fs::copy(root.join("config/fleet.toml"), dir.path().join("fleet.toml")).unwrap();
    // The fleet key beside the files, where they name it.
    glide_link::keygen(&dir.path().join("fleet.key")).unwrap();
    // Free ports instead of the shipped link ports, and the outboxes in the temp folder.
    let link_ports: Vec<(String, String)> = ["7447", "7448", "7449"]
        .iter()
        .map(|p| (format!("tcp/127.0.0.1:{p}\""), format!("tcp/127.0.0.1:{}\"", free_tcp_port())))
        .collect();
    let state = dir.path().join("state");
    let mut configs = Vec::new();
    for (name, port) in [("ugv", None), ("uav-search", Some("14540")), ("uav-scout", Some("14541"))] {
        let mut text = std::fs::read_to_string(root.join("config").join(format!("{name}.toml"))).unwrap();
        if let Some(port) = port {
            // A free port instead of PX4's, so the test never meets another process there.
            let shipped = format!("udpin:0.0.0.0:{port}");
            assert!(text.contains(&shipped), "{name}.toml listens on {shipped}");
            text = text.replace(&shipped, &format!("udpin:127.0.0.1:{}", free_udp_port()));
        }
        for (shipped, free) in &link_ports {
            assert!(text.contains(shipped.as_str()), "{name}.toml names the link port {shipped}");
            text = text.replace(shipped.as_str(), free);
        }
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        configs.push((name, path, dir.path().join(format!("{name}.log"))));
    }
    let mut guard = Guard(Vec::new());
    for (_, config, log) in &configs {
        let child = Command::new(GLIDE)
            .args(["run", "--simulate", "--config", config.to_str().unwrap(), "--runtime-dir", run.to_str().unwrap()])
            .env("XDG_STATE_HOME", &state)
            .env_remove("STATE_DIRECTORY")
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(log).unwrap())
            .spawn()
            .unwrap();
        guard.0.push(child);
    }

    let end = Instant::now() + DEADLINE;
    for (name, config, _) in &configs {
        loop {
            let s = status(config, &run);
            let up = s.as_ref().is_some_and(|s| {
                s["mode"] == "running" && s["actors"].as_array().unwrap().iter().all(|a| a["state"] == "running")
            });
            // A UAV's status panel shows its (simulated) flight controller connected.
            let linked = *name == "ugv" || s.as_ref().is_some_and(|s| s["panels"]["autopilot"]["connected"] == true);
            if up && linked {
                break;
            }
            assert!(Instant::now() < end, "{name} not up within {DEADLINE:?}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    let expected: [&[&str]; 3] = [
        &[
            "heartbeat",
            "recorder",
            "drive-by-wire",
            "world",
            "pose",
            "lidar",
            "mapping",
            "planner",
            "ordering",
            "scout-tasking",
            "tracking",
            "recovery",
            "emergency-brake",
            "inbox",
        ],
        &["heartbeat", "recorder", "px4-sim", "autopilot", "state"],
        &["heartbeat", "recorder", "px4-sim", "autopilot", "state", "tasks"],
    ];
    for ((name, config, _), children) in configs.iter().zip(expected) {
        let s = status(config, &run).expect("still answering");
        let paths: Vec<String> =
            s["actors"].as_array().unwrap().iter().map(|a| a["path"].as_str().unwrap().into()).collect();
        let want: Vec<String> =
            std::iter::once(name.to_string()).chain(children.iter().map(|c| format!("{name}/{c}"))).collect();
        assert_eq!(paths, want);
        if *name != "ugv" {
            // Each UAV talks to its own flight controller, the one its file names.
            let panel = &s["panels"]["autopilot"];
            let id = if *name == "uav-search" { 2 } else { 3 };
            assert!(panel["system_id"] == id && panel["lock"] == "configured", "{name}: {panel}");
        }
    }

    // The link: every vehicle sees the other two and is told their heartbeats.
    let end = Instant::now() + DEADLINE;
    for (name, config, _) in &configs {
        loop {
            let s = status(config, &run).expect("still answering");
            let link = &s["panels"]["link"];
            let peers = link["peers"].as_object().map(|p| p.values().filter(|p| p["connected"] == true).count());
            if peers == Some(2) && link["delivered"].as_u64().unwrap_or(0) >= 2 {
                assert_eq!(link["transport"], "zenoh");
                break;
            }
            assert!(Instant::now() < end, "{name}'s link does not see both peers within {DEADLINE:?}: {link}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    assert!(state.join("glide/glide-ugv.redb").exists(), "the outbox is in the state directory");

    // The safety driver's engage: the ground vehicle's drive-by-wire takes it (once PACMOD
    // has reported its firmware); a UAV has nothing to engage.
    let engage = |config: &Path| {
        Command::new(GLIDE)
            .args(["engage", "--config", config.to_str().unwrap(), "--runtime-dir", run.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let end = Instant::now() + DEADLINE;
    loop {
        let out = engage(&configs[0].1);
        if out.status.success() {
            break;
        }
        let why = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(why.contains("cannot engage now"), "{why}");
        assert!(Instant::now() < end, "the ground vehicle never took the engage: {why}");
        std::thread::sleep(Duration::from_millis(200));
    }
    for (name, config, _) in &configs[1..] {
        let out = engage(config);
        assert!(!out.status.success(), "{name} took an engage");
        assert!(String::from_utf8_lossy(&out.stderr).contains("no drive-by-wire"), "{name}: {out:?}");
    }

    for c in &guard.0 {
        assert!(Command::new("kill").args(["-TERM", &c.id().to_string()]).status().unwrap().success());
    }
    let end = Instant::now() + DEADLINE;
    for c in &mut guard.0 {
        let code = loop {
            if let Some(s) = c.try_wait().unwrap() {
                break s;
            }
            assert!(Instant::now() < end, "a vehicle did not exit after SIGTERM");
            std::thread::sleep(Duration::from_millis(20));
        };
        assert_eq!(code.code(), Some(0));
    }
    guard.0.clear();
}

//! A candump -L log written by the actor decodes against the vendor DBC through python-can
//! and cantools, to the same values our codec reads. Skipped (with a line) when the DBC is
//! absent; fails with a pointer to scripts/setup when the Python packages are.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use glide_drive_by_wire::actor::{spawn_loop, DbwMsg};
use glide_drive_by_wire::bus::{replay, LoggedBus};
use glide_drive_by_wire::codec::{Message, Pedal, Reading, SafetyBrakeCmd, Tristate};
use glide_drive_by_wire::core::{DriveByWire, Mode, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::{SimPacmod, SimPacmodBus, SimPacmodScript};
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;

fn workspace_root() -> PathBuf {
    let crate_dir = std::fs::canonicalize(env!("CARGO_MANIFEST_DIR")).expect("crate dir");
    crate_dir.parent().and_then(|p| p.parent()).expect("workspace root").to_path_buf()
}

fn python(root: &std::path::Path) -> PathBuf {
    let p = std::env::var_os("GLIDE_PYTHON").map(PathBuf::from).unwrap_or_else(|| root.join(".venv/bin/python"));
    assert!(p.exists(), "no Python at {} — run scripts/setup (or set GLIDE_PYTHON)", p.display());
    p
}

fn b(x: bool) -> f64 {
    f64::from(u8::from(x))
}

fn reading(r: Reading<f64>, error: f64, na: f64) -> f64 {
    match r {
        Reading::Value(v) => v,
        Reading::Error => error,
        Reading::NotAvailable => na,
        Reading::Reserved => f64::NAN,
    }
}

fn tri(t: Tristate) -> f64 {
    match t {
        Tristate::No => 0.0,
        Tristate::Yes => 1.0,
        Tristate::Error => 2.0,
        Tristate::NotAvailable => 3.0,
    }
}

/// The DBC message name and the signal values our codec reads from a frame.
fn ours(msg: &Message) -> (&'static str, Vec<(&'static str, f64)>) {
    match *msg {
        Message::GlobalCmd(c, _) => (
            "GLOBAL_CMD",
            vec![
                ("CLEAR_FAULTS", b(c.clear_faults)),
                ("CLEAR_OVERRIDES", b(c.clear_overrides)),
                ("COUNTER", f64::from(c.counter)),
                ("COMPLEMENT", f64::from(!c.counter & 0x0F)),
            ],
        ),
        Message::SupervisoryCtrl(c, _) => (
            "SUPERVISORY_CTRL",
            vec![
                ("ENABLE", b(c.enable)),
                ("COUNTER", f64::from(c.counter)),
                ("COMPLEMENT", f64::from(!c.counter & 0x0F)),
            ],
        ),
        Message::SafetyBrakeCmd(c) => ("SAFETY_BRAKE_CMD", vec![("SAFETY_BRAKE_CMD", b(c == SafetyBrakeCmd::Release))]),
        Message::PedalCmd(c) => {
            let (name, sig) = match c.pedal {
                Pedal::Accel => ("ACCEL_CMD", "ACCEL_CMD"),
                Pedal::Brake => ("BRAKE_CMD", "BRAKE_CMD"),
            };
            let f = c.flags;
            (
                name,
                vec![
                    ("ENABLE", b(f.enable)),
                    ("IGNORE_OVERRIDES", b(f.ignore_overrides)),
                    ("CLEAR_OVERRIDE", b(f.clear_override)),
                    (sig, c.ratio),
                ],
            )
        }
        Message::SteeringCmd(c) => (
            "STEERING_CMD",
            vec![
                ("ENABLE", b(c.flags.enable)),
                ("CLEAR_OVERRIDE", b(c.flags.clear_override)),
                ("POSITION", c.position_rad),
                ("ROTATION_RATE", c.rotation_rate_rps),
            ],
        ),
        Message::ShiftCmd(c) => {
            ("SHIFT_CMD", vec![("ENABLE", b(c.flags.enable)), ("SHIFT_CMD", f64::from(c.gear.raw()))])
        }
        Message::TurnCmd(c) => {
            ("TURN_CMD", vec![("ENABLE", b(c.flags.enable)), ("TURN_SIGNAL_CMD", f64::from(c.signal.raw()))])
        }
        Message::GlobalRpt2(r) => (
            "GLOBAL_RPT_2",
            vec![
                ("SYSTEM_ENABLED", b(r.system_enabled)),
                ("SYSTEM_OVERRIDE_ACTIVE", b(r.system_override_active)),
                ("SYSTEM_FAULT_ACTIVE", b(r.system_fault_active)),
                ("SUPERVISORY_ENABLE_REQUIRED", b(r.supervisory_enable_required)),
                ("SYSTEM_READY", b(r.system_ready)),
                ("ENABLE_METHOD", f64::from(r.enable_method)),
                ("OVERRIDE_MODE", b(r.override_mode)),
            ],
        ),
        Message::PedalRpt(r) => (
            if r.pedal == Pedal::Accel { "ACCEL_RPT" } else { "BRAKE_RPT" },
            vec![
                ("ENABLED", b(r.status.enabled)),
                ("OVERRIDE_ACTIVE", b(r.status.override_active)),
                ("PACMOD_FAULT", b(r.status.pacmod_fault)),
                ("COMMAND_TIMEOUT", b(r.status.command_timeout)),
                ("COMMANDED_VALUE", reading(r.commanded, 65.534, 65.535)),
                ("OUTPUT_VALUE", reading(r.output, 65.534, 65.535)),
            ],
        ),
        Message::SteeringRpt(r) => (
            "STEERING_RPT",
            vec![
                ("ENABLED", b(r.status.enabled)),
                ("COMMANDED_VALUE", reading(r.commanded, 32.766, 32.767)),
                ("OUTPUT_VALUE", reading(r.output, 32.766, 32.767)),
            ],
        ),
        Message::ShiftRpt(r) => {
            let raw = |g: glide_drive_by_wire::codec::GearReading| match g {
                glide_drive_by_wire::codec::GearReading::Gear(g) => f64::from(g.raw()),
                glide_drive_by_wire::codec::GearReading::Other(x) => f64::from(x),
            };
            ("SHIFT_RPT", vec![("ENABLED", b(r.status.enabled)), ("OUTPUT_VALUE", raw(r.output))])
        }
        Message::TurnRpt(r) => ("TURN_RPT", vec![("OUTPUT_VALUE", f64::from(r.output))]),
        Message::VehicleSpeedRpt(r) => {
            ("VEHICLE_SPEED_RPT", vec![("VEHICLE_SPEED", reading(r.speed_mps, 327.66, 327.67))])
        }
        Message::EstopRpt(r) => ("ESTOP_RPT", vec![("ESTOP", b(r.pressed)), ("ESTOP_FAULT", b(r.fault))]),
        Message::ComponentRpt(r) => (
            [
                "COMPONENT_RPT_00",
                "COMPONENT_RPT_01",
                "COMPONENT_RPT_02",
                "COMPONENT_RPT_03",
                "COMPONENT_RPT_04",
                "COMPONENT_RPT_05",
            ][usize::from(r.component)],
            vec![
                ("SYSTEM_ENABLED", tri(r.system_enabled)),
                ("SYSTEM_FAULT_ACTIVE", tri(r.system_fault_active)),
                ("COMPONENT_READY", tri(r.component_ready)),
                ("STATE", f64::from(r.state)),
                ("COUNTER", f64::from(r.counter)),
                ("COMPLEMENT", f64::from(r.complement)),
            ],
        ),
        Message::SoftwareVersionRpt(r) => (
            "SOFTWARE_VERSION_RPT_00",
            vec![
                ("MAJOR", f64::from(r.version.major)),
                ("MINOR", f64::from(r.version.minor)),
                ("PATCH", f64::from(r.version.patch)),
                ("BUILD0", f64::from(r.version.build[0])),
            ],
        ),
    }
}

fn go(speed: f64, wheel: f64) -> DbwMsg {
    DbwMsg::Command(ControlCommand { stamp_us: 0, target_speed_mps: speed, road_wheel_angle_rad: wheel, brake: 0.0 })
}

/// Run the actor against the simulated PACMOD on the paused clock, logging every frame.
async fn write_actor_log(path: &std::path::Path) {
    let script = SimPacmodScript { supervisory_enable_required: true, ..Default::default() };
    let sim = SimPacmodBus::new(SimPacmod::new(script));
    let pacmod = sim.pacmod();
    let bus = LoggedBus::new(sim, BufWriter::new(File::create(path).expect("log file")));
    let (handle, task) = spawn_loop(bus, DriveByWire::new(DriveByWireConfig::default(), UgvParams::default()));
    let period = Duration::from_micros(33_333);
    tokio::time::sleep(Duration::from_millis(150)).await;
    handle.inbox.send(DbwMsg::Request(OperatorRequest::Engage)).await.unwrap();
    for i in 0..45 {
        if i == 15 {
            pacmod.lock().unwrap().script.speed_mps = Some(1.23);
        }
        handle.inbox.send(go(1.5, -0.2)).await.unwrap();
        tokio::time::sleep(period).await;
    }
    assert_eq!(handle.status.borrow().mode, Mode::Engaged);
    tokio::time::sleep(Duration::from_millis(400)).await; // deadman frames
    pacmod.lock().unwrap().script.speed_mps = None; // NOT_AVAIL code → fault braking
    tokio::time::sleep(Duration::from_millis(200)).await;
    task.abort();
    let _ = task.await; // dropping the loop drops the bus and flushes the log
}

#[tokio::test(start_paused = true)]
async fn actor_log_decodes_against_the_vendor_dbc() {
    let root = workspace_root();
    let dbc = root.join("../shared/data/pacmod/as_pacmod.dbc");
    if !dbc.exists() {
        println!("skipped: vendor DBC not found at {}", dbc.display());
        return;
    }
    let python = python(&root);
    let dir = tempfile::tempdir().expect("temp dir");
    let log = dir.path().join("pacmod.log");
    write_actor_log(&log).await;

    let script = root.join("actors/drive-by-wire/tests/cantools_decode.py");
    let out = Command::new(&python).arg(&script).arg(&dbc).arg(&log).output().expect("run python");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() != Some(3), "{stderr} — run scripts/setup to install cantools and python-can");
    assert!(out.status.success(), "cantools_decode.py failed: {stderr}");
    let theirs: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).expect("json line")).collect();

    let ours_frames: Vec<_> =
        replay(File::open(&log).expect("log")).collect::<Result<Vec<_>, _>>().expect("our replay of the log");
    assert!(ours_frames.len() > 500, "short log: {} frames", ours_frames.len());
    assert_eq!(ours_frames.len(), theirs.len(), "python-can read a different number of frames");

    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (i, (o, t)) in ours_frames.iter().zip(&theirs).enumerate() {
        assert_eq!(t["id"].as_u64(), Some(u64::from(o.frame.id())), "line {i}");
        assert_eq!(t["channel"].as_str(), Some("sim0"), "line {i}");
        let msg = o.message.as_ref().unwrap_or_else(|e| panic!("line {i}: our decoder: {e}"));
        let (name, signals) = ours(msg);
        assert_eq!(t["name"].as_str(), Some(name), "line {i}: {}", o.frame);
        for (sig, value) in signals {
            let v = t["signals"][sig].as_f64().unwrap_or_else(|| panic!("line {i}: {name} has no {sig}"));
            assert!((v - value).abs() < 1e-6, "line {i} {}: {name}.{sig} cantools {v}, ours {value}", o.frame);
        }
        *seen.entry(name).or_default() += 1;
    }
    for name in [
        "GLOBAL_CMD",
        "SUPERVISORY_CTRL",
        "SAFETY_BRAKE_CMD",
        "ACCEL_CMD",
        "BRAKE_CMD",
        "STEERING_CMD",
        "SHIFT_CMD",
        "TURN_CMD",
        "GLOBAL_RPT_2",
        "VEHICLE_SPEED_RPT",
        "STEERING_RPT",
        "SOFTWARE_VERSION_RPT_00",
        "COMPONENT_RPT_00",
    ] {
        assert!(seen.get(name).copied().unwrap_or(0) > 0, "no {name} in the log");
    }
}

#[test]
fn replay_reports_the_line_of_a_bad_record() {
    let log = "(1700000000.000001) can0 100#0100FA\n(1700000000.000002) can0 1OO#01\n";
    let items: Vec<_> = replay(log.as_bytes()).collect();
    assert_eq!(items.len(), 2);
    let first = items[0].as_ref().expect("first line");
    assert_eq!((first.t_us, first.iface.as_str()), (1_700_000_000_000_001, "can0"));
    assert!(matches!(first.message, Ok(Message::PedalCmd(_))));
    let err = items[1].as_ref().expect_err("second line is bad").to_string();
    assert!(err.starts_with("line 2"), "{err}");
}

//! `glide sim --mcap` and `glide replay`: the lock-step mission's flight recording opens
//! with Python's `mcap` reader with the documented channels, and replays through the cores
//! bit for bit; a changed planner setting makes replay name the first divergent plan. It
//! holds every node's state every 10 s of mission time; a slice cut from it with
//! `--extract` replays on its own from its keyframe, a changed setting on the slice parts,
//! and a bad span is refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glide_recorder::codec;
use glide_recorder::read::read_file;
use glide_sim::record::Keyframe;

fn glide() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glide"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn python() -> PathBuf {
    std::env::var_os("GLIDE_PYTHON")
        .map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python"), PathBuf::from)
}

/// Record the default mission into `dir`.
fn record(dir: &Path) -> PathBuf {
    let path = dir.join("sim.mcap");
    let out = glide()
        .args(["sim", "--png", "none", "--svg"])
        .arg(dir.join("sim.svg"))
        .arg("--mcap")
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("recording"), "{stdout}");
    path
}

const SUMMARY: &str = r#"
import json, sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    counts = summary.statistics.channel_message_counts
    channels = {}
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        channels[ch.topic] = {
            "encoding": ch.message_encoding,
            "schema": schema.name if schema else "",
            "schema_encoding": schema.encoding if schema else "",
            "count": counts.get(cid, 0),
        }
    meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    grid = next(json.loads(m.data) for _, c, m in reader.iter_messages(topics=["/ugv/grid"]))
print(json.dumps({"channels": channels, "metadata": meta, "grid_columns": grid["column_count"]}))
"#;

/// Copy a recording as if made on another target: its `glide.build` record's `target` is
/// `aarch64-unknown-linux-gnu`; everything else as it was, in file order.
const AS_IF_AARCH64: &str = r#"
import sys
from mcap.reader import make_reader
from mcap.writer import Writer, CompressionType
with open(sys.argv[1], "rb") as f, open(sys.argv[2], "wb") as g:
    reader = make_reader(f)
    summary = reader.get_summary()
    w = Writer(g, compression=CompressionType.ZSTD)
    w.start()
    for m in reader.iter_metadata():
        meta = dict(m.metadata)
        if m.name == "glide.build":
            meta["target"] = "aarch64-unknown-linux-gnu"
        w.add_metadata(m.name, meta)
    schemas = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
    channels = {
        cid: w.register_channel(c.topic, c.message_encoding, schemas.get(c.schema_id, 0), dict(c.metadata))
        for cid, c in summary.channels.items()
    }
    for _, c, m in reader.iter_messages(log_time_order=False):
        w.add_message(channels[c.id], m.log_time, m.data, m.publish_time, m.sequence)
    w.finish()
"#;

#[test]
fn a_sim_recording_opens_with_pythons_mcap_reader_and_replays_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = record(dir.path());

    // (a) Python's reader: the channels, their schemas, messages on each.
    let probe = Command::new(python()).args(["-c", "import mcap"]).output();
    if probe.as_ref().is_ok_and(|o| o.status.success()) {
        let out = Command::new(python()).args(["-c", SUMMARY]).arg(&path).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let expect = [
            ("/ugv/core/setup", "postcard", "glide_sim::record::FlowSetup"),
            ("/ugv/core/mapping", "postcard", "glide_sim::record::CoreStep"),
            ("/ugv/core/planner", "postcard", "glide_sim::record::CoreStep"),
            ("/ugv/core/ordering", "postcard", "glide_sim::record::CoreStep"),
            ("/ugv/core/tracking", "postcard", "glide_sim::record::CoreStep"),
            ("/ugv/core/recovery", "postcard", "glide_sim::record::CoreStep"),
            ("/ugv/core/emergency_brake", "postcard", "glide_sim::record::CoreStep"),
            ("/ugv/core/sources", "postcard", "glide_sim::record::SourceOutput"),
            ("/ugv/core/keyframe", "postcard", "glide_sim::record::Keyframe"),
            ("/ugv/pose", "json", "foxglove.PoseInFrame"),
            ("/ugv/transform", "json", "foxglove.FrameTransform"),
            ("/ugv/fix", "json", "foxglove.LocationFix"),
            ("/ugv/plan", "json", "foxglove.SceneUpdate"),
            ("/ugv/grid", "json", "foxglove.Grid"),
            ("/ugv/victims", "json", "foxglove.SceneUpdate"),
            ("/ugv/log", "json", "foxglove.Log"),
            ("/ugv/commands", "json", "foxglove.Log"),
        ];
        for (topic, encoding, schema) in expect {
            let ch = &v["channels"][topic];
            assert_eq!(ch["encoding"], encoding, "{topic}: {ch}");
            assert_eq!(ch["schema"], schema, "{topic}: {ch}");
            assert!(ch["count"].as_u64().unwrap() > 0, "{topic} has messages: {ch}");
        }
        assert_eq!(v["channels"]["/ugv/grid"]["schema_encoding"], "jsonschema");
        assert!(v["channels"]["/ugv/core/setup"]["count"] == 1);
        let meta = &v["metadata"];
        assert!(meta["glide.build"]["version"].as_str().is_some_and(|s| !s.is_empty()), "{meta}");
        assert!(meta["glide.build"]["commit"].as_str().is_some_and(|s| !s.is_empty()), "{meta}");
        assert!(meta["glide.vehicle"]["config"].as_str().is_some_and(|s| s.contains("[planner]")), "{meta}");
        assert!(meta["glide.datum"]["latitude_deg"].as_str().is_some(), "{meta}");
        assert_eq!(meta["glide.clock"]["epoch_utc_ns"], "1735689600000000000");
        assert!(meta["glide.build"]["target"].as_str().is_some_and(|s| s.contains("-")), "{meta}");
        assert!(v["grid_columns"].as_u64().unwrap() > 0);

        // (e) The same recording as if made on an aarch64 vehicle: replayed here within the
        // cross-target tolerances, and still identical.
        let other = dir.path().join("aarch64.mcap");
        let out = Command::new(python()).args(["-c", AS_IF_AARCH64]).arg(&path).arg(&other).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let out = glide().arg("replay").arg(&other).output().unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "stdout: {stdout}\nstderr: {stderr}");
        assert!(stderr.contains("recorded on aarch64-unknown-linux-gnu"), "{stderr}");
        assert!(stdout.contains(": identical within tolerances"), "{stdout}");
    } else {
        eprintln!("skipping the Python reader: {} lacks `mcap` (run scripts/setup)", python().display());
    }

    // (d) Replay: every core's outputs as recorded.
    let out = glide().arg("replay").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains(": identical"), "{stdout}");
    let inputs: u64 = stdout.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(inputs > 1000, "{stdout}");
    assert!(stdout.contains("of 11 cores") || stdout.contains("of 10 cores"), "{stdout}");

    // A changed heading weight: the first plan that differs is reported, bit for bit and
    // within the cross-target tolerances alike (a decision that went another way).
    for tolerance in [&[][..], &["--within-tolerance"]] {
        let out =
            glide().arg("replay").arg(&path).args(["--set", "planner.lambda=3"]).args(tolerance).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(1), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("divergence") && stdout.contains("core      Planner"), "{stdout}");
        assert!(stdout.contains("expected  Plan") && stdout.contains("got       Plan"), "{stdout}");
    }

    // A setting that does not exist is refused, not ignored.
    let out = glide().arg("replay").arg(&path).args(["--set", "planner.lamda=3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

fn text(out: &Output) -> String {
    format!("stdout: {}\nstderr: {}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// The keyframes' times, microseconds, in file order.
fn keyframe_times(path: &Path) -> Vec<u64> {
    let rec = read_file(path).unwrap();
    rec.messages_of("/ugv/core/keyframe").map(|m| codec::decode::<Keyframe>(&m.data).unwrap().t_us).collect()
}

fn replay(file: &Path, extra: &[&str]) -> Output {
    glide().arg("replay").arg(file).args(extra).output().unwrap()
}

#[test]
fn a_slice_from_a_keyframe_replays_on_its_own_and_a_changed_setting_parts() {
    let dir = tempfile::tempdir().unwrap();
    let path = record(dir.path());

    // Keyframes every 10 s of mission time, each at the first delivery from its due time.
    let times = keyframe_times(&path);
    assert!(times.len() >= 2, "{times:?}");
    for (k, t) in times.iter().enumerate() {
        let due = (k as u64 + 1) * 10_000_000;
        assert!((due..due + 200_000).contains(t), "keyframe {k} at {t} µs: {times:?}");
    }

    // The whole file replays as before, and its keyframes match the replayed state.
    let out = replay(&path, &[]);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(": identical") && stdout.contains(&format!("({} keyframes matched)", times.len())),
        "{stdout}"
    );

    // A middle slice: from the keyframe at 10 s, replayed on its own.
    let (from, to) = (times[0] as f64 * 1e-6 + 2.5, times[1] as f64 * 1e-6 + 5.0);
    let span = format!("{from}..{to}");
    let slice = dir.path().join("slice.mcap");
    let out = replay(&path, &["--extract", &span, "--out", slice.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("from the keyframe at 10."), "{}", text(&out));
    let sliced = read_file(&slice).unwrap();
    assert_eq!(sliced.messages_of("/ugv/core/setup").count(), 1);
    assert!(sliced.metadata("glide.build").is_some() && sliced.metadata("glide.vehicle").is_some());
    assert!(sliced.metadata("glide.slice").is_some_and(|m| m["from_s"] == from.to_string()), "{:?}", sliced.metadata);
    assert_eq!(keyframe_times(&slice), times[..2].to_vec(), "the keyframe it starts from, and the one inside");
    let last_ns = sliced.messages.iter().map(|m| m.log_time_ns).max().unwrap();
    assert!(last_ns <= 1_735_689_600_000_000_000 + (to * 1e9) as u64, "nothing after TO");

    let out = replay(&slice, &[]);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("from the keyframe at 10.") && stdout.contains(": identical"), "{stdout}");
    let inputs: u64 = stdout.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(inputs > 1000, "{stdout}");

    // A changed heading weight on the slice: the first plan that differs is reported.
    let out = replay(&slice, &["--set", "planner.lambda=10"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("divergence") && stdout.contains("core      Planner"), "{stdout}");

    // FROM before the first keyframe: the slice starts at the setup, and replays too.
    let early = dir.path().join("early.mcap");
    let out = replay(&path, &["--extract", "0..4", "--out", early.to_str().unwrap()]);
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("from the setup"), "{}", text(&out));
    assert!(keyframe_times(&early).is_empty());
    let out = replay(&early, &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains(": identical") && !stdout.contains("from the keyframe"),
        "{stdout}"
    );

    // With no --out: beside the input.
    let out = replay(&path, &["--extract", "12..13"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(dir.path().join("sim-12s-13s.mcap").exists(), "{}", text(&out));
}

#[test]
fn a_bad_span_is_a_clear_error() {
    for (span, says) in [("60..42.5", "after TO"), ("42.5", "FROM..TO"), ("a..3", "FROM `a`"), ("1..-2", "TO `-2`")] {
        let out = glide().args(["replay", "no-such.mcap", "--extract", span]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{span}: {}", text(&out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("--extract") && stderr.contains(says), "{span}: {stderr}");
    }
    // --out without --extract is refused too.
    let out = glide().args(["replay", "no-such.mcap", "--out", "x.mcap"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
}

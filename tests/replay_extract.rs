//! `glide sim --mcap` keyframes and `glide replay --extract`: a recording holds every
//! node's state every 10 s of mission time, a slice cut from it replays on its own from its
//! keyframe with every output as recorded, a changed planner setting on the slice parts,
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

fn text(out: &Output) -> String {
    format!("stdout: {}\nstderr: {}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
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
    assert!(out.status.success(), "{}", text(&out));
    path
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

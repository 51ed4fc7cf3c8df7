//! `glide replay FILE`: a flight recording's core inputs fed again through the cores, each
//! core its own recorded (time, input) sequence, with every output checked against the
//! recorded one bit for bit. `--set planner.lambda=3` changes a core's setting first, to see
//! where its decisions would have parted.
//!
//! A live vehicle's recording also says when each actor started or restarted
//! (`/ugv/core/starts`): that core starts afresh there, as the actor's did. Each actor also
//! records its node's state now and then (`/ugv/core/node_keyframe`): in a file that starts
//! mid-mission (a rotated one) a core takes up its state at its first keyframe, its inputs
//! before it left out (said on stderr); every later one is checked against the replayed
//! core's state.
//!
//! A UAV's recording holds its geolocation core's inputs ([`geolocation`]): the core is
//! built afresh from each recorded setup (its actor's every start) and stepped on the
//! recorded frames, its reports compared the same way.
//!
//! A recording made on another target (its `glide.build` record's `target`) is compared
//! within the cross-target tolerances instead ([`tolerance`]), as `--within-tolerance` asks
//! for on any recording.
//!
//! A recording whose first core input after the setup is a keyframe (a slice that
//! `--extract FROM..TO` wrote, [`extract`]) is replayed from that keyframe's state. Every
//! later keyframe is checked against the replayed cores' state (the wiring's and the
//! sinks' are left out: replay routes nothing and the mission empties the outbox).

mod extract;
mod geolocation;
mod tolerance;

use std::path::PathBuf;
use std::process::ExitCode;

use glide_recorder::read::{read_file, Recording};
use glide_recorder::{codec, metadata};
use glide_roles::ugv::UgvFlowState;
use glide_roles::ugv::{UgvNode, UgvOutput};
use glide_sim::record::{CoreStart, CoreStep, FlowSetup, Keyframe, NodeKeyframe};
use glide_sim::replay::CoreReplay;

use crate::recording::ugv::{node_topic, KEYFRAME_TOPIC, NODE_KEYFRAME_TOPIC, SETUP_TOPIC, STARTS_TOPIC};
use extract::MissionSpan;
use tolerance::Tolerance;

/// Arguments of `glide replay`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The recording (`glide sim --mcap FILE`, or a live vehicle's).
    file: PathBuf,
    /// Change a core setting before replaying, `SECTION.KEY=VALUE` of the vehicle file
    /// (`planner.lambda=3`; a UAV's `geolocation.hits=4`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Instead of replaying, write the slice of mission time FROM..TO (seconds, e.g.
    /// `42.5..60`): the metadata, the setup, the last keyframe at or before FROM (none when
    /// FROM comes before the first: the slice starts at the setup) and every core input
    /// after it up to TO; of a live vehicle's file, the setup and every core input from FROM
    /// to TO (seconds since its recorder started). `glide replay SLICE` replays it on its own.
    #[arg(long, value_name = "FROM..TO", value_parser = extract::parse_span, conflicts_with = "set")]
    extract: Option<MissionSpan>,
    /// Where `--extract` writes the slice (default: beside FILE, `<name>-<FROM>s-<TO>s.mcap`).
    #[arg(long, value_name = "PATH", requires = "extract")]
    out: Option<PathBuf>,
    /// Compare floating-point numbers within the cross-target tolerances (|Δ| ≤ 1e-6 +
    /// 1e-9·|x|), as for a recording made on another target, instead of bit for bit.
    #[arg(long, conflicts_with = "extract")]
    within_tolerance: bool,
}

/// Exit status of an unreadable recording or a bad `--set`.
const UNUSABLE: u8 = 2;

pub(crate) fn main(args: Args) -> ExitCode {
    let recording = match read_file(&args.file) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(UNUSABLE);
        }
    };
    if let Some(reason) = &recording.truncated {
        eprintln!("note: {} ends early ({reason}); replaying up to its last complete chunk", args.file.display());
    }
    if let Some(m) = recording.metadata(metadata::NOT_REPLAYABLE) {
        eprintln!("error: {} is marked not replayable: {m:?}", args.file.display());
        return ExitCode::from(UNUSABLE);
    }
    if let Some(role) = geolocation::role_of(&recording) {
        if args.extract.is_some() {
            eprintln!(
                "error: {} is {role}'s recording: --extract slices the ground vehicle's; each file of a UAV's \
                 replays on its own, from its first keyframe",
                args.file.display()
            );
            return ExitCode::from(UNUSABLE);
        }
        let tolerance = tolerance_of(&recording, args.within_tolerance);
        return report(geolocation::replay(&recording, role, &args.set, tolerance), &args.file, tolerance);
    }
    if let Some(span) = args.extract {
        let out = args.out.clone().unwrap_or_else(|| extract::default_out(&args.file, span));
        return match extract::extract(&recording, &args.file, span, &out) {
            Ok(slice) => {
                let start = match slice.keyframe_t_us {
                    Some(t) => format!("the keyframe at {:.3} s", t as f64 * 1e-6),
                    None if slice.per_core => format!("{} s, each core from its first keyframe or start", span.from_s),
                    None => "the setup (no keyframe at or before FROM)".to_owned(),
                };
                println!("wrote {}: from {start}, {} core inputs up to {} s", out.display(), slice.records, span.to_s);
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: cannot extract {}..{} s of {}: {e}", span.from_s, span.to_s, args.file.display());
                ExitCode::from(UNUSABLE)
            }
        };
    }
    let mut setup = match setup_of(&recording) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", args.file.display());
            return ExitCode::from(UNUSABLE);
        }
    };
    for setting in &args.set {
        if let Err(e) = apply_setting(&mut setup.cores, setting) {
            eprintln!("error: --set {setting}: {e}");
            return ExitCode::from(UNUSABLE);
        }
    }
    let tolerance = tolerance_of(&recording, args.within_tolerance);
    report(replay(&recording, &setup, tolerance), &args.file, tolerance)
}

/// How outputs are compared: bit for bit, or within the cross-target tolerances for a
/// recording made on another target (with a note) or when `within` asks for them.
fn tolerance_of(recording: &Recording, within: bool) -> Option<Tolerance> {
    let recorded_on = recording.metadata(metadata::BUILD).and_then(|b| b.get("target")).cloned();
    match &recorded_on {
        Some(target) if target.as_str() != glide_recorder::build::TARGET => {
            let t = Tolerance::CROSS_TARGET;
            eprintln!(
                "note: recorded on {target}, replayed on {}: numbers are compared within |Δ| ≤ {:e} + {:e}·|x| \
                 (libm differs across targets)",
                glide_recorder::build::TARGET,
                t.abs,
                t.rel
            );
            Some(t)
        }
        _ => within.then_some(Tolerance::CROSS_TARGET),
    }
}

/// A replay's outcome on stdout (an error on stderr), as the exit status says it.
fn report(outcome: Result<Outcome, String>, file: &std::path::Path, tolerance: Option<Tolerance>) -> ExitCode {
    match outcome {
        Ok(Outcome::Identical { inputs, cores, from_us, keyframes, restarts }) => {
            let from = from_us.map_or_else(String::new, |t| format!(" from the keyframe at {:.3} s", t as f64 * 1e-6));
            let restarts = match restarts {
                0 => String::new(),
                1 => ", 1 core restart".to_owned(),
                n => format!(", {n} core restarts"),
            };
            let within = if tolerance.is_some() { " within tolerances" } else { "" };
            let cores = if cores == 1 { "1 core".to_owned() } else { format!("{cores} cores") };
            println!(
                "replayed {inputs} inputs of {cores}{from}: identical{within} ({keyframes} keyframes \
                 matched{restarts})"
            );
            ExitCode::SUCCESS
        }
        Ok(Outcome::StateDiverged { index, t_us, node }) => {
            println!("divergence after {index} identical inputs");
            println!(
                "  keyframe  {:.6} s on the cores' clock: {node}'s replayed state differs from the recorded one",
                t_us as f64 * 1e-6
            );
            ExitCode::from(1)
        }
        Ok(Outcome::Diverged(d)) => {
            println!("divergence after {} identical inputs", d.index);
            println!("  core      {}", d.core);
            println!("  time      {:.6} s on the cores' clock", d.t_us as f64 * 1e-6);
            println!("  input     {}", d.input);
            println!("  expected  {}", d.expected);
            println!("  got       {}", d.got);
            if let Some(first) = &d.first_difference {
                println!("  first     {first}");
            }
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {}: {e}", file.display());
            ExitCode::from(UNUSABLE)
        }
    }
}

/// The flow's setup, the recording's first core input.
fn setup_of(recording: &Recording) -> Result<FlowSetup, String> {
    let m = recording.messages_of(SETUP_TOPIC).next().ok_or_else(|| format!("no {SETUP_TOPIC} message"))?;
    codec::decode(&m.data).map_err(|e| format!("{SETUP_TOPIC}: {e}"))
}

/// Set `KEY=VALUE` in a core's settings: a dotted path into the vehicle file's sections
/// (`planner.lambda`), the value as JSON (a number, `true`, a quoted string) or a bare word.
fn apply_setting<T: serde::Serialize + serde::de::DeserializeOwned>(
    settings: &mut T,
    setting: &str,
) -> Result<(), String> {
    let (key, value) = setting.split_once('=').ok_or("expected KEY=VALUE, e.g. planner.lambda=3")?;
    let value: serde_json::Value =
        serde_json::from_str(value.trim()).unwrap_or_else(|_| serde_json::Value::String(value.trim().to_owned()));
    let mut doc = serde_json::to_value(&*settings).map_err(|e| e.to_string())?;
    let mut at = &mut doc;
    for segment in key.trim().split('.') {
        at = at.get_mut(segment).ok_or_else(|| format!("no setting `{key}`"))?;
    }
    if at.is_object() {
        return Err(format!("`{key}` is a section, not a setting"));
    }
    *at = value;
    *settings = serde_json::from_value(doc).map_err(|e| e.to_string())?;
    Ok(())
}

/// How a replay ended.
enum Outcome {
    /// Every output as recorded.
    Identical {
        /// Inputs replayed.
        inputs: u64,
        /// Cores (and sinks) that had inputs.
        cores: usize,
        /// The keyframe the replay started from, microseconds (`None`: the setup).
        from_us: Option<u64>,
        /// Later keyframes whose state the replayed cores matched.
        keyframes: u64,
        /// Cores started afresh after their first start (a live actor's restarts).
        restarts: u64,
    },
    /// Every output as recorded up to a keyframe whose state the cores did not reach.
    StateDiverged {
        /// Inputs replayed identically before it.
        index: u64,
        /// The keyframe's time, microseconds.
        t_us: u64,
        /// The first node whose state differs.
        node: String,
    },
    /// The first output that differs.
    Diverged(Divergence),
}

/// The first step whose outputs differ from the recorded ones.
struct Divergence {
    /// Inputs replayed identically before it.
    index: u64,
    core: String,
    t_us: u64,
    input: String,
    expected: String,
    got: String,
    /// Where two plans first differ, when both are one plan.
    first_difference: Option<String>,
}

/// Step each core on its recorded inputs, in recorded order, and compare its outputs: bit
/// for bit, or within `tolerance`.
fn replay(recording: &Recording, setup: &FlowSetup, tolerance: Option<Tolerance>) -> Result<Outcome, String> {
    let mut cores = CoreReplay::new(setup).map_err(|e| e.to_string())?;
    let topics: Vec<(usize, UgvNode)> =
        UgvNode::ALL.iter().filter_map(|&n| recording.channel(&node_topic(n)).map(|c| (c, n))).collect();
    let keyframe_ch = recording.channel(KEYFRAME_TOPIC);
    let node_keyframe_ch = recording.channel(NODE_KEYFRAME_TOPIC);
    let starts_ch = recording.channel(STARTS_TOPIC);
    let mut seen = [false; UgvNode::ALL.len()];
    // The nodes whose state the replay knows: in a lock-step recording every one, from the
    // setup; in a live vehicle's, a core from its start or its first node keyframe in the
    // file (a rotated file starts mid-mission), a sink always (it keeps no state).
    let live = is_live(recording);
    let mut known = UgvNode::ALL.map(|n| !live || n >= UgvNode::DriveByWire);
    let (mut restarts, mut skipped) = (0u64, 0u64);
    let mut got = Vec::new();
    let mut inputs = 0u64;
    let (mut from_us, mut keyframes) = (None, 0u64);
    for m in &recording.messages {
        if Some(m.channel) == keyframe_ch {
            let kf: Keyframe = codec::decode(&m.data).map_err(|e| format!("{KEYFRAME_TOPIC}: {e}"))?;
            if inputs == 0 && from_us.is_none() {
                // A slice: its cores start where the keyframe says they stood.
                from_us = Some(kf.t_us);
                cores = CoreReplay::from_keyframe(setup, kf).map_err(|e| e.to_string())?;
            } else {
                if let Some(node) = first_state_difference(&kf.flow, &cores.snapshot(), tolerance)? {
                    return Ok(Outcome::StateDiverged { index: inputs, t_us: kf.t_us, node: node.to_owned() });
                }
                keyframes += 1;
            }
            continue;
        }
        if Some(m.channel) == starts_ch {
            // A live vehicle's actor started or restarted: its core starts afresh.
            let start: CoreStart = codec::decode(&m.data).map_err(|e| format!("{STARTS_TOPIC}: {e}"))?;
            cores.restart(start.node, setup).map_err(|e| e.to_string())?;
            restarts += u64::from(std::mem::replace(&mut known[start.node as usize], true));
            continue;
        }
        if Some(m.channel) == node_keyframe_ch {
            let kf: NodeKeyframe = codec::decode(&m.data).map_err(|e| format!("{NODE_KEYFRAME_TOPIC}: {e}"))?;
            let node = kf.state.node();
            if std::mem::replace(&mut known[node as usize], true) {
                if !same(&cores.snapshot().node(node), &Some(kf.state), tolerance)? {
                    return Ok(Outcome::StateDiverged { index: inputs, t_us: kf.t_us, node: format!("{node:?}") });
                }
                keyframes += 1;
            } else {
                // The node's first keyframe in a file that starts mid-mission: it takes up
                // the recorded state there.
                cores.take_up(kf.state).map_err(|e| format!("{node:?}'s keyframe at {} µs: {e}", kf.t_us))?;
                from_us.get_or_insert(kf.t_us);
            }
            continue;
        }
        let Some(&(_, node)) = topics.iter().find(|(c, _)| *c == m.channel) else { continue };
        if !known[node as usize] {
            skipped += 1;
            continue;
        }
        let step: CoreStep =
            codec::decode(&m.data).map_err(|e| format!("{} message {inputs}: {e}", node_topic(node)))?;
        let input = short(&format!("{:?}", step.input));
        cores.step(step.t_us, step.input, &mut got);
        if !same(&got, &step.outputs, tolerance)? {
            return Ok(Outcome::Diverged(Divergence {
                index: inputs,
                core: format!("{node:?}"),
                t_us: step.t_us,
                input,
                expected: describe(&step.outputs),
                got: describe(&got),
                first_difference: first_pose_difference(&step.outputs, &got),
            }));
        }
        seen[node as usize] = true;
        inputs += 1;
    }
    if skipped > 0 {
        eprintln!("note: {skipped} inputs of cores before their first keyframe or start in the file are not replayed");
    }
    Ok(Outcome::Identical { inputs, cores: seen.iter().filter(|s| **s).count(), from_us, keyframes, restarts })
}

/// Whether `recording` is a live vehicle's (its log times are the vehicle's UTC clock), not
/// a lock-step mission's.
fn is_live(recording: &Recording) -> bool {
    recording.metadata(metadata::CLOCK).and_then(|c| c.get("clock")).is_some_and(|c| c == "utc")
}

/// The first core whose state in `replayed` is not `recorded`'s, bit for bit or within
/// `tolerance` (the wiring and the sinks are not compared: see the module docs).
fn first_state_difference(
    recorded: &UgvFlowState,
    replayed: &UgvFlowState,
    tolerance: Option<Tolerance>,
) -> Result<Option<&'static str>, String> {
    fn differ<T: serde::Serialize>(a: &T, b: &T, tolerance: Option<Tolerance>) -> Result<bool, String> {
        Ok(!same(a, b, tolerance)?)
    }
    let (a, b, t) = (recorded, replayed, tolerance);
    let parts = [
        ("Mapping", differ(&a.mapping, &b.mapping, t)?),
        ("Planner", differ(&(&a.planner, a.plan_seq), &(&b.planner, b.plan_seq), t)?),
        ("Ordering", differ(&a.ordering, &b.ordering, t)?),
        ("ScoutTasking", differ(&a.scout_tasking, &b.scout_tasking, t)?),
        ("Tracking", differ(&a.tracking, &b.tracking, t)?),
        ("Recovery", differ(&a.recovery, &b.recovery, t)?),
        ("EmergencyBrake", differ(&a.emergency_brake, &b.emergency_brake, t)?),
    ];
    Ok(parts.into_iter().find(|(_, d)| *d).map(|(n, _)| n))
}

/// The first pose at which two single plans differ, as a line.
fn first_pose_difference(expected: &[UgvOutput], got: &[UgvOutput]) -> Option<String> {
    let ([UgvOutput::Plan(a)], [UgvOutput::Plan(b)]) = (expected, got) else { return None };
    let i = a.poses.iter().zip(&b.poses).position(|(p, q)| p != q).unwrap_or(a.poses.len().min(b.poses.len()));
    let pose = |p: Option<&glide_messages::Pose2>| {
        p.map_or("none".to_owned(), |p| format!("({:.6}, {:.6}, {:.6} rad)", p.x, p.y, p.heading_rad))
    };
    Some(format!("pose {i}: expected {}, got {}", pose(a.poses.get(i)), pose(b.poses.get(i))))
}

/// Whether `a` and `b` are the same: the same bytes, or the same within `tolerance`.
fn same<T: serde::Serialize + ?Sized>(a: &T, b: &T, tolerance: Option<Tolerance>) -> Result<bool, String> {
    let encode = |v: &T| codec::encode(v).map_err(|e| e.to_string());
    if encode(a)? == encode(b)? {
        return Ok(true);
    }
    tolerance.map_or(Ok(false), |t| t.same(a, b))
}

/// Outputs for a person: a plan as its number, status, goal and length; others as debug
/// text, shortened.
fn describe(outputs: &[UgvOutput]) -> String {
    if outputs.is_empty() {
        return "nothing".to_owned();
    }
    let one = |o: &UgvOutput| match o {
        UgvOutput::Plan(p) => format!(
            "Plan {} {:?} to ({:.3}, {:.3}), {} poses, {:.3} m",
            p.seq,
            p.status,
            p.goal.x,
            p.goal.y,
            p.poses.len(),
            p.length_m()
        ),
        other => short(&format!("{other:?}")),
    };
    outputs.iter().map(one).collect::<Vec<_>>().join("; ")
}

fn short(text: &str) -> String {
    const MAX: usize = 240;
    match text.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_owned(),
    }
}

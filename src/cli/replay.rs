//! `glide replay FILE`: a flight recording's core inputs fed again through the cores, each
//! core its own recorded (time, input) sequence, with every output checked against the
//! recorded one bit for bit. `--set planner.lambda=3` changes a core's setting first, to see
//! where its decisions would have parted.

use std::path::PathBuf;
use std::process::ExitCode;

use glide_recorder::read::{read_file, Recording};
use glide_recorder::{codec, metadata};
use glide_roles::ugv::{UgvNode, UgvOutput};
use glide_sim::record::{CoreStep, FlowSetup};
use glide_sim::replay::CoreReplay;

use crate::cli::sim::mcap::{node_topic, SETUP_TOPIC};

/// Arguments of `glide replay`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The recording (`glide sim --mcap FILE`).
    file: PathBuf,
    /// Change a core setting before replaying, `SECTION.KEY=VALUE` of the vehicle file
    /// (`planner.lambda=3`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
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
    let mut setup = match setup_of(&recording) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", args.file.display());
            return ExitCode::from(UNUSABLE);
        }
    };
    for setting in &args.set {
        if let Err(e) = apply_setting(&mut setup, setting) {
            eprintln!("error: --set {setting}: {e}");
            return ExitCode::from(UNUSABLE);
        }
    }
    match replay(&recording, &setup) {
        Ok(Outcome::Identical { inputs, cores }) => {
            println!("replayed {inputs} inputs of {cores} cores: identical");
            ExitCode::SUCCESS
        }
        Ok(Outcome::Diverged(d)) => {
            println!("divergence after {} identical inputs", d.index);
            println!("  core      {}", d.core);
            println!("  time      {:.6} s (simulated)", d.t_us as f64 * 1e-6);
            println!("  input     {}", d.input);
            println!("  expected  {}", d.expected);
            println!("  got       {}", d.got);
            if let Some(first) = &d.first_difference {
                println!("  first     {first}");
            }
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {}: {e}", args.file.display());
            ExitCode::from(UNUSABLE)
        }
    }
}

/// The flow's setup, the recording's first core input.
fn setup_of(recording: &Recording) -> Result<FlowSetup, String> {
    let m = recording.messages_of(SETUP_TOPIC).next().ok_or_else(|| format!("no {SETUP_TOPIC} message"))?;
    codec::decode(&m.data).map_err(|e| format!("{SETUP_TOPIC}: {e}"))
}

/// Set `KEY=VALUE` in the cores' settings: a dotted path into the vehicle file's sections
/// (`planner.lambda`), the value as JSON (a number, `true`, a quoted string) or a bare word.
fn apply_setting(setup: &mut FlowSetup, setting: &str) -> Result<(), String> {
    let (key, value) = setting.split_once('=').ok_or("expected KEY=VALUE, e.g. planner.lambda=3")?;
    let value: serde_json::Value =
        serde_json::from_str(value.trim()).unwrap_or_else(|_| serde_json::Value::String(value.trim().to_owned()));
    let mut doc = serde_json::to_value(&setup.cores).map_err(|e| e.to_string())?;
    let mut at = &mut doc;
    for segment in key.trim().split('.') {
        at = at.get_mut(segment).ok_or_else(|| format!("no setting `{key}`"))?;
    }
    if at.is_object() {
        return Err(format!("`{key}` is a section, not a setting"));
    }
    *at = value;
    setup.cores = serde_json::from_value(doc).map_err(|e| e.to_string())?;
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

/// Step each core on its recorded inputs, in recorded order, and compare its outputs.
fn replay(recording: &Recording, setup: &FlowSetup) -> Result<Outcome, String> {
    let mut cores = CoreReplay::new(setup).map_err(|e| format!("the recorded area: {e}"))?;
    let topics: Vec<(usize, UgvNode)> =
        UgvNode::ALL.iter().filter_map(|&n| recording.channel(&node_topic(n)).map(|c| (c, n))).collect();
    let mut seen = [false; UgvNode::ALL.len()];
    let mut got = Vec::new();
    let mut inputs = 0u64;
    for m in &recording.messages {
        let Some(&(_, node)) = topics.iter().find(|(c, _)| *c == m.channel) else { continue };
        let step: CoreStep =
            codec::decode(&m.data).map_err(|e| format!("{} message {inputs}: {e}", node_topic(node)))?;
        let input = short(&format!("{:?}", step.input));
        cores.step(step.t_us, step.input, &mut got);
        let same = encode(&got)? == encode(&step.outputs)?;
        if !same {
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
    Ok(Outcome::Identical { inputs, cores: seen.iter().filter(|s| **s).count() })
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

fn encode(outputs: &[UgvOutput]) -> Result<Vec<u8>, String> {
    codec::encode(outputs).map_err(|e| e.to_string())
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

//! Keyframes of the lock-step mission: the state of every node, taken between deliveries
//! at the tap's interval, and a flow restored from one that handles the deliveries after it
//! as the mission's flow did.

use std::path::Path;
use std::sync::{Arc, Mutex};

use glide_roles::ugv::{Delivery, UgvFlow, UgvFlowState, UgvNode, UgvOutput};
use glide_sim::mission::{flow_setup, run_mission_tapped};
use glide_sim::record::{FlowSetup, FlowTap, Keyframe};
use glide_sim::replay::CoreReplay;
use glide_sim::{RunOptions, Setting, SimConfig, TruthGrid, World};

const EVERY_US: u64 = 5_000_000;

#[derive(Default)]
struct Captured {
    /// Every delivery handled: time, input, its outputs as debug text (exact for `f64`).
    steps: Vec<(u64, Delivery, String)>,
    /// Every keyframe, with the number of steps before it.
    keyframes: Vec<(usize, Keyframe)>,
}

#[derive(Clone, Default)]
struct Capture(Arc<Mutex<Captured>>);

impl FlowTap for Capture {
    fn step(&mut self, now_us: u64, _node: UgvNode, input: &Delivery, outputs: &[UgvOutput]) {
        self.0.lock().unwrap().steps.push((now_us, input.clone(), format!("{outputs:?}")));
    }

    fn source(&mut self, _now_us: u64, _out: &UgvOutput) {}

    fn keyframe_every_us(&self) -> Option<u64> {
        Some(EVERY_US)
    }

    fn keyframe(&mut self, now_us: u64, flow: &UgvFlow) {
        let mut c = self.0.lock().unwrap();
        let before = c.steps.len();
        c.keyframes.push((before, Keyframe { t_us: now_us, flow: flow.snapshot() }));
    }
}

fn mission() -> (FlowSetup, Captured) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/default.toml");
    let world = World::load(&path).unwrap();
    let cfg = SimConfig { setting: Setting::Glide, seed: 1, ..SimConfig::default() };
    let tap = Capture::default();
    let (result, _) =
        run_mission_tapped(&world, &TruthGrid::new(&world, 0.5), &cfg, RunOptions::default(), Box::new(tap.clone()));
    assert!(result.duration_s > 3.0 * EVERY_US as f64 * 1e-6, "a mission long enough for keyframes: {result:?}");
    let captured = std::mem::take(&mut *tap.0.lock().unwrap());
    (flow_setup(&world, &cfg), captured)
}

/// The cores' state as text (the wiring's and the sinks' left out: replay routes nothing
/// and the mission empties the outbox).
fn cores(s: &UgvFlowState) -> String {
    format!(
        "{:?}",
        (
            &s.mapping,
            &s.planner,
            s.plan_seq,
            &s.ordering,
            &s.scout_tasking,
            &s.tracking,
            &s.recovery,
            &s.emergency_brake
        )
    )
}

/// Feed `replay` the steps from `from`; the index of the first whose outputs differ.
fn first_divergence(replay: &mut CoreReplay, steps: &[(u64, Delivery, String)]) -> Option<usize> {
    let mut got = Vec::new();
    steps.iter().position(|(t, input, expected)| {
        replay.step(*t, input.clone(), &mut got);
        format!("{got:?}") != *expected
    })
}

#[test]
fn keyframes_come_at_the_interval_and_a_restored_flow_replays_what_followed() {
    let (setup, run) = mission();
    let kfs = &run.keyframes;
    assert!(kfs.len() >= 3, "{} keyframes", kfs.len());
    for (k, (before, kf)) in kfs.iter().enumerate() {
        let due = (k as u64 + 1) * EVERY_US;
        assert!(kf.t_us >= due && kf.t_us < due + 200_000, "keyframe {k} at {} µs, due {due}", kf.t_us);
        // Between deliveries: every step before it came earlier, every one after it not.
        assert!(run.steps[..*before].iter().all(|(t, ..)| *t < kf.t_us));
        assert!(run.steps[*before..].iter().all(|(t, ..)| *t >= kf.t_us));
    }

    // From a middle keyframe: the same outputs to the end, and the next keyframe's state.
    let (before, kf) = &kfs[1];
    let (next_before, next) = &kfs[2];
    let mut restored = CoreReplay::from_keyframe(&setup, kf.clone()).unwrap();
    assert_eq!(cores(&restored.snapshot()), cores(&kf.flow), "restoring takes up the state whole");
    let upto = &run.steps[*before..*next_before];
    assert_eq!(first_divergence(&mut restored, upto), None);
    assert_eq!(cores(&restored.snapshot()), cores(&next.flow), "the replayed cores reach the next keyframe's state");
    assert_eq!(first_divergence(&mut restored, &run.steps[*next_before..]), None);

    // The keyframe's state is what makes it so: a fresh flow given the same steps parts.
    let mut fresh = CoreReplay::new(&setup).unwrap();
    assert!(first_divergence(&mut fresh, &run.steps[*before..]).is_some());

    // And a changed heading weight on the restored flow parts at a plan.
    let mut changed = setup.clone();
    changed.cores.planner.lambda = 10.0;
    let mut other = CoreReplay::from_keyframe(&changed, kf.clone()).unwrap();
    let plans = run.steps[*before..].iter().filter(|(_, _, o)| o.starts_with("[Plan(")).count();
    let at = first_divergence(&mut other, &run.steps[*before..])
        .unwrap_or_else(|| panic!("another λ plans otherwise ({plans} plans after the keyframe)"));
    assert!(matches!(run.steps[*before + at].1, Delivery::Planner(_)), "{:?}", run.steps[*before + at].1);
}

#[test]
fn a_state_of_a_flow_of_another_shape_is_refused() {
    let (setup, run) = mission();
    let (_, kf) = &run.keyframes[0];
    let mut no_scout = setup.clone();
    no_scout.scout = None;
    assert!(CoreReplay::from_keyframe(&no_scout, kf.clone()).is_err());
    let mut wider = setup.clone();
    wider.cores.mapping.window_width_cells += 10;
    assert!(CoreReplay::from_keyframe(&wider, kf.clone()).is_err());
}

#[test]
fn a_flow_whose_cores_each_take_up_their_own_part_of_a_keyframe_replays_what_followed() {
    let (setup, run) = mission();
    let (before, kf) = &run.keyframes[1];
    // As a live vehicle's file that starts mid-mission: a fresh flow, every core taking up
    // its own recorded state, one node at a time.
    let mut parts = CoreReplay::new(&setup).unwrap();
    for node in UgvNode::ALL {
        if let Some(state) = kf.flow.node(node) {
            parts.take_up(state).unwrap();
        }
    }
    assert_eq!(cores(&parts.snapshot()), cores(&kf.flow));
    assert_eq!(first_divergence(&mut parts, &run.steps[*before..]), None);
    // A part that does not fit the flow is refused, and the flow stays as it was.
    let mut no_scout = setup.clone();
    no_scout.scout = None;
    let mut alone = CoreReplay::new(&no_scout).unwrap();
    let was = cores(&alone.snapshot());
    assert!(alone.take_up(kf.flow.node(UgvNode::ScoutTasking).unwrap()).is_err());
    assert_eq!(cores(&alone.snapshot()), was);
}

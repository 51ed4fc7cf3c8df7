//! What an actor shell shows a flight recorder: every step its core took.
//!
//! A shell is its core's clock and mailbox: for each message it reads the clock and hands
//! both to the core. [`step`] does that under an optional [`StepTap`], which sees the time,
//! the input and every output of the step, in order, so that a recording of one core's
//! steps replays through the bare core to the same outputs. The shell forwards the outputs
//! after the step, in the order the core emitted them.
//!
//! A tap may also want the core's state `S` now and then ([`StepTap::keyframe_due`]): the
//! shell then shows it the state after the step ([`keyframe`]), so that a replay may start
//! there instead of at the core's start.

use std::sync::Arc;

/// Sees one core's steps in its actor shell, and its state `S` when it asks.
pub trait StepTap<I, O, S = ()>: Send + Sync {
    /// A fresh core started at `now_us` (the shell's first incarnation, or a restart): the
    /// steps shown after it start from the core's initial state.
    fn started(&self, now_us: u64);
    /// The core was given `input` at `now_us` and emitted `outputs`, in order.
    fn step(&self, now_us: u64, input: I, outputs: &[O]);
    /// Whether the core's state is wanted after the step at `now_us`; never, by default.
    fn keyframe_due(&self, now_us: u64) -> bool {
        let _ = now_us;
        false
    }
    /// The core stands as `state` after the step at `now_us`, before its next step.
    fn keyframe(&self, now_us: u64, state: S) {
        let _ = (now_us, state);
    }
}

/// A shell's tap, when the vehicle records.
pub type CoreTap<I, O, S = ()> = Option<Arc<dyn StepTap<I, O, S>>>;

/// Tell `tap` that a fresh core starts at `now_us`.
pub fn started<I, O, S>(tap: &CoreTap<I, O, S>, now_us: u64) {
    if let Some(tap) = tap {
        tap.started(now_us);
    }
}

/// One step of a core at `now_us`: `handle` gets `input` and the emit function; the tap, if
/// any, sees the step (the input is cloned only then). Returns what `handle` returned and
/// the outputs, in order, for the shell to forward.
pub fn step<I: Clone, O, S, R>(
    tap: &CoreTap<I, O, S>,
    now_us: u64,
    input: I,
    handle: impl FnOnce(I, &mut dyn FnMut(O)) -> R,
) -> (R, Vec<O>) {
    let seen = tap.as_ref().map(|_| input.clone());
    let mut outputs = Vec::new();
    let result = handle(input, &mut |o| outputs.push(o));
    if let (Some(tap), Some(input)) = (tap, seen) {
        tap.step(now_us, input, &outputs);
    }
    (result, outputs)
}

/// After the step at `now_us`: show `tap` the core's state, taken by `state`, when it wants
/// it (`state` is called only then).
pub fn keyframe<I, O, S>(tap: &CoreTap<I, O, S>, now_us: u64, state: impl FnOnce() -> S) {
    if let Some(tap) = tap.as_ref().filter(|t| t.keyframe_due(now_us)) {
        tap.keyframe(now_us, state());
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    /// What the tap saw: (time, the input or `None` for a start, the outputs).
    type Step = (u64, Option<u32>, Vec<u32>);

    #[derive(Default)]
    struct Seen(Mutex<Vec<Step>>);

    /// Wants the state after steps at even times; keeps what it was shown.
    #[derive(Default)]
    struct Keyframes(Mutex<Vec<(u64, u32)>>);

    impl StepTap<u32, u32, u32> for Keyframes {
        fn started(&self, _now_us: u64) {}
        fn step(&self, _now_us: u64, _input: u32, _outputs: &[u32]) {}
        fn keyframe_due(&self, now_us: u64) -> bool {
            now_us.is_multiple_of(2)
        }
        fn keyframe(&self, now_us: u64, state: u32) {
            self.0.lock().unwrap().push((now_us, state));
        }
    }

    #[test]
    fn the_state_is_taken_only_when_the_tap_wants_it() {
        let kept = Arc::new(Keyframes::default());
        let tap: CoreTap<u32, u32, u32> = Some(kept.clone());
        let mut taken = 0;
        for now_us in 1..=4 {
            keyframe(&tap, now_us, || {
                taken += 1;
                now_us as u32 * 10
            });
        }
        assert_eq!(taken, 2, "the state is taken for the keyframes only");
        assert_eq!(*kept.0.lock().unwrap(), vec![(2, 20), (4, 40)]);
        let seen: CoreTap<u32, u32> = Some(Arc::new(Seen::default()));
        keyframe(&seen, 2, || panic!("a tap that wants no keyframes is never given a state"));
    }

    impl StepTap<u32, u32> for Seen {
        fn started(&self, now_us: u64) {
            self.0.lock().unwrap().push((now_us, None, Vec::new()));
        }
        fn step(&self, now_us: u64, input: u32, outputs: &[u32]) {
            self.0.lock().unwrap().push((now_us, Some(input), outputs.to_vec()));
        }
    }

    #[test]
    fn the_tap_sees_each_step_with_its_outputs_in_order() {
        let seen = Arc::new(Seen::default());
        let tap: CoreTap<u32, u32> = Some(seen.clone());
        started(&tap, 5);
        let (r, out) = step(&tap, 7, 3, |i, emit| {
            emit(i * 10);
            emit(i * 10 + 1);
            "done"
        });
        assert_eq!((r, out.clone()), ("done", vec![30, 31]));
        assert_eq!(*seen.0.lock().unwrap(), vec![(5, None, vec![]), (7, Some(3), vec![30, 31])]);
        let untapped: CoreTap<u32, u32> = None;
        let (_, out) = step(&untapped, 9, 4, |i, emit| emit(i));
        assert_eq!(out, vec![4], "without a tap the outputs still come back");
    }
}

//! What an actor shell shows a flight recorder: every step its core took.
//!
//! A shell is its core's clock and mailbox: for each message it reads the clock and hands
//! both to the core. [`step`] does that under an optional [`StepTap`], which sees the time,
//! the input and every output of the step, in order, so that a recording of one core's
//! steps replays through the bare core to the same outputs. The shell forwards the outputs
//! after the step, in the order the core emitted them.

use std::sync::Arc;

/// Sees one core's steps in its actor shell.
pub trait StepTap<I, O>: Send + Sync {
    /// A fresh core started at `now_us` (the shell's first incarnation, or a restart): the
    /// steps shown after it start from the core's initial state.
    fn started(&self, now_us: u64);
    /// The core was given `input` at `now_us` and emitted `outputs`, in order.
    fn step(&self, now_us: u64, input: I, outputs: &[O]);
}

/// A shell's tap, when the vehicle records.
pub type CoreTap<I, O> = Option<Arc<dyn StepTap<I, O>>>;

/// Tell `tap` that a fresh core starts at `now_us`.
pub fn started<I, O>(tap: &CoreTap<I, O>, now_us: u64) {
    if let Some(tap) = tap {
        tap.started(now_us);
    }
}

/// One step of a core at `now_us`: `handle` gets `input` and the emit function; the tap, if
/// any, sees the step (the input is cloned only then). Returns what `handle` returned and
/// the outputs, in order, for the shell to forward.
pub fn step<I: Clone, O, R>(
    tap: &CoreTap<I, O>,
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

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    /// What the tap saw: (time, the input or `None` for a start, the outputs).
    type Step = (u64, Option<u32>, Vec<u32>);

    #[derive(Default)]
    struct Seen(Mutex<Vec<Step>>);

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

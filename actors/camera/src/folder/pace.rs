//! When the next frame of a replay is due: a fixed period on the caller's clock.

/// What the replay should do at the time it asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// Show the next frame now.
    Due,
    /// Ask again after this many nanoseconds.
    Wait(u64),
}

/// Frames at a fixed period, on whatever clock the caller reads (the shell's
/// CLOCK_MONOTONIC; a test's counter). The first frame is due at once; each next one a
/// period after the previous one was due, so a late frame does not shift the ones after it.
/// A replay that falls more than a period behind (a slow disk, a large image) starts
/// afresh from the moment it catches up rather than bursting the frames it missed.
#[derive(Debug, Clone)]
pub struct Pacer {
    period_ns: u64,
    due_ns: Option<u64>,
}

impl Pacer {
    /// A pacer of `period_ns` nanoseconds between frames (at least 1).
    pub fn new(period_ns: u64) -> Self {
        Self { period_ns: period_ns.max(1), due_ns: None }
    }

    /// The period, nanoseconds.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// At `now_ns`: is the next frame due, or how long until it is? [`Pace::Due`] also
    /// books the frame after it.
    pub fn next_due(&mut self, now_ns: u64) -> Pace {
        match self.due_ns {
            Some(due) if now_ns < due => Pace::Wait(due - now_ns),
            Some(due) => {
                let next = due.saturating_add(self.period_ns);
                self.due_ns = Some(if next <= now_ns { now_ns.saturating_add(self.period_ns) } else { next });
                Pace::Due
            }
            None => {
                self.due_ns = Some(now_ns.saturating_add(self.period_ns));
                Pace::Due
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn the_first_frame_is_due_at_once_then_every_period() {
        let mut p = Pacer::new(100 * MS);
        assert_eq!(p.next_due(5 * MS), Pace::Due);
        assert_eq!(p.next_due(5 * MS), Pace::Wait(100 * MS));
        assert_eq!(p.next_due(60 * MS), Pace::Wait(45 * MS));
        assert_eq!(p.next_due(105 * MS), Pace::Due);
        assert_eq!(p.next_due(106 * MS), Pace::Wait(99 * MS));
    }

    #[test]
    fn a_late_frame_keeps_the_schedule() {
        let mut p = Pacer::new(100 * MS);
        assert_eq!(p.next_due(0), Pace::Due);
        // Shown 30 ms late: the next is still due at 200 ms, not 230.
        assert_eq!(p.next_due(130 * MS), Pace::Due);
        assert_eq!(p.next_due(130 * MS), Pace::Wait(70 * MS));
        assert_eq!(p.next_due(200 * MS), Pace::Due);
    }

    #[test]
    fn falling_behind_does_not_burst() {
        let mut p = Pacer::new(100 * MS);
        assert_eq!(p.next_due(0), Pace::Due);
        // Stalled for 1 s: one frame now, the next a full period later (no ten-frame burst).
        assert_eq!(p.next_due(1_000 * MS), Pace::Due);
        assert_eq!(p.next_due(1_000 * MS), Pace::Wait(100 * MS));
        assert_eq!(p.next_due(1_099 * MS), Pace::Wait(MS));
        assert_eq!(p.next_due(1_100 * MS), Pace::Due);
    }

    #[test]
    fn a_long_run_keeps_its_rate() {
        // 30 Hz (33.33 ms, rounded to whole nanoseconds) asked every millisecond for 10 s.
        let mut p = Pacer::new(1_000_000_000 / 30);
        let due = (0..10_000u64).filter(|t| p.next_due(t * MS) == Pace::Due).count();
        assert!((300..=301).contains(&due), "{due} frames in 10 s at 30 Hz");
        assert_eq!(Pacer::new(0).period_ns(), 1, "a zero period is clamped");
        assert_eq!(Pacer::new(u64::MAX).next_due(u64::MAX), Pace::Due, "no overflow at the clock's end");
    }
}

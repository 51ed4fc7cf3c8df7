//! Bounding a peer's monotonic clock against ours, without a shared clock.
//!
//! Control frames carry the sender's monotonic time and echo the latest reading it
//! received from us, with how long it held it. If we sent our reading `t1` and the peer,
//! at its time `t3`, says it received it `held` ago (at its `t2 = t3 − held`), then the
//! peer's `t2` happened after our `t1`: for any peer time `b`, our time of the same instant
//! is at least `b + (t1 − t2)`. An expiring message the peer made at its time `c` is
//! therefore, at our time `now`, at most `now − c − (t1 − t2)` old. The bound errs by at
//! most one round trip, always towards "older", so a message is never taken as fresher
//! than it is. Clock rates are taken as equal (monotonic clocks drift by parts per
//! million, microseconds over the seconds a scout task lives).

use std::collections::BTreeMap;

use crate::frame::{Echo, SyncBlock};

/// Boots of a peer whose clock bounds are kept.
const EPOCHS_KEPT: usize = 4;

/// What we know of one peer's clock.
#[derive(Debug, Clone, Default)]
pub(super) struct PeerClock {
    /// Per peer boot epoch: the best (largest) lower bound of (our time − its time).
    offset_lo: BTreeMap<u32, i128>,
    /// The peer's latest reading: its time, its epoch, and our time when it arrived.
    latest: Option<(u64, u32, u64)>,
}

impl PeerClock {
    /// Take the sync block of a control frame from the peer's boot `peer_epoch`, arrived
    /// at our time `now_us`; `our_epoch` tells whether its echo is of our current clock.
    pub(super) fn observe(&mut self, our_epoch: u32, peer_epoch: u32, sync: &SyncBlock, now_us: u64) {
        let newer = self.latest.is_none_or(|(t, e, _)| (peer_epoch, sync.now_us) > (e, t));
        if newer {
            self.latest = Some((sync.now_us, peer_epoch, now_us));
        }
        if let Some(echo) = sync.echo {
            if echo.peer_epoch == our_epoch && echo.peer_us <= now_us {
                let t2 = sync.now_us.saturating_sub(u64::from(echo.held_us));
                let bound = i128::from(echo.peer_us) - i128::from(t2);
                let slot = self.offset_lo.entry(peer_epoch).or_insert(bound);
                *slot = (*slot).max(bound);
                while self.offset_lo.len() > EPOCHS_KEPT {
                    self.offset_lo.pop_first();
                }
            }
        }
    }

    /// The echo of the peer's latest reading, to put in our next sync block.
    pub(super) fn echo(&self, now_us: u64) -> Option<Echo> {
        self.latest.map(|(peer_us, peer_epoch, at)| Echo {
            peer_us,
            held_us: u32::try_from(now_us.saturating_sub(at)).unwrap_or(u32::MAX),
            peer_epoch,
        })
    }

    /// An upper bound of the age at our `now_us` of something the peer's boot
    /// `peer_epoch` made at its time `created_us`; `None` until a round trip has bounded
    /// that boot's clock.
    pub(super) fn age_upper_bound(&self, peer_epoch: u32, created_us: u64, now_us: u64) -> Option<u64> {
        let lo = *self.offset_lo.get(&peer_epoch)?;
        let age = i128::from(now_us) - i128::from(created_us) - lo;
        Some(u64::try_from(age.max(0)).unwrap_or(u64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our clock reads 5000 s less than the peer's at every instant.
    #[test]
    fn the_bound_is_never_younger_than_the_true_age_and_errs_by_at_most_a_round_trip() {
        let offset: i128 = -5_000_000_000;
        let to_peer = |ours: u64| (i128::from(ours) - offset) as u64;
        let mut clock = PeerClock::default();
        // We send our reading at 10_000_000; it takes 3 ms to arrive; the peer holds it
        // 2 ms and answers; that takes 4 ms.
        let t1 = 10_000_000u64;
        let t3_ours = t1 + 3_000 + 2_000;
        let arrive = t3_ours + 4_000;
        let sync =
            SyncBlock { now_us: to_peer(t3_ours), echo: Some(Echo { peer_us: t1, held_us: 2_000, peer_epoch: 1 }) };
        assert_eq!(clock.age_upper_bound(9, 0, arrive), None);
        clock.observe(1, 9, &sync, arrive);
        let created_ours = arrive - 50_000;
        let now = arrive + 100_000;
        let bound = clock.age_upper_bound(9, to_peer(created_ours), now).unwrap();
        let truth = now - created_ours;
        assert!(bound >= truth && bound <= truth + 7_000, "bound {bound} truth {truth}");
        assert_eq!(clock.age_upper_bound(8, 0, now), None);
    }

    #[test]
    fn an_echo_of_another_boot_of_ours_bounds_nothing() {
        let mut clock = PeerClock::default();
        let sync = SyncBlock { now_us: 50, echo: Some(Echo { peer_us: 10, held_us: 0, peer_epoch: 1 }) };
        clock.observe(2, 1, &sync, 100);
        assert_eq!(clock.age_upper_bound(1, 0, 100), None);
        assert_eq!(clock.echo(130), Some(Echo { peer_us: 50, held_us: 30, peer_epoch: 1 }));
    }
}

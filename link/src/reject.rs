//! Why a receiver refused a frame.

/// Why a received frame was not delivered. Counted per reason at the receiver; the reasons
/// about authentic frames that the sender should hear of travel back in acknowledgements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum RejectReason {
    /// The bytes are not a link frame (see [`FrameError`](crate::FrameError)).
    Malformed = 1,
    /// The frame names a key id this vehicle does not hold.
    UnknownKey = 2,
    /// The tag does not verify: forged with another key, or tampered with on the way. The
    /// two cannot be told apart; neither consumes a sequence number.
    Unauthenticated = 3,
    /// An authentic frame for another vehicle.
    Misaddressed = 4,
    /// A frame from a vehicle that is not one of this vehicle's peers.
    UnknownSource = 5,
    /// Authentic, but its message does not decode or does not belong in its stream. It is
    /// acknowledged, so it never blocks its stream.
    Undecodable = 6,
    /// Authentic, from a boot of its source that the source has since finished with: a
    /// replay of an old frame.
    StaleEpoch = 7,
    /// Authentic, and already delivered: a resend, or a replay.
    Duplicate = 8,
    /// Authentic, but older than its lifetime.
    Expired = 9,
    /// Authentic, but a newer message of its latest-only or expiring stream was delivered.
    Superseded = 10,
    /// Authentic, but further ahead of its stream than the receiver buffers (the sender
    /// resends it later).
    Overrun = 11,
}

impl RejectReason {
    /// Every reason, in code order.
    pub const ALL: [RejectReason; 11] = [
        RejectReason::Malformed,
        RejectReason::UnknownKey,
        RejectReason::Unauthenticated,
        RejectReason::Misaddressed,
        RejectReason::UnknownSource,
        RejectReason::Undecodable,
        RejectReason::StaleEpoch,
        RejectReason::Duplicate,
        RejectReason::Expired,
        RejectReason::Superseded,
        RejectReason::Overrun,
    ];

    /// The reason of a raw code, if known.
    pub fn from_code(code: u8) -> Option<RejectReason> {
        Self::ALL.into_iter().find(|r| *r as u8 == code)
    }

    /// The reason's code on the wire.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Its index in [`RejectReason::ALL`].
    pub fn index(self) -> usize {
        usize::from(self.code() - 1)
    }

    /// True for the reasons the receiver reports back to the sender in an acknowledgement:
    /// an authentic message that will never be delivered.
    pub fn reported_to_sender(self) -> bool {
        matches!(self, RejectReason::Undecodable | RejectReason::Expired)
    }
}

impl std::fmt::Display for RejectReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            RejectReason::Malformed => "malformed",
            RejectReason::UnknownKey => "unknown-key",
            RejectReason::Unauthenticated => "unauthenticated",
            RejectReason::Misaddressed => "misaddressed",
            RejectReason::UnknownSource => "unknown-source",
            RejectReason::Undecodable => "undecodable",
            RejectReason::StaleEpoch => "stale-epoch",
            RejectReason::Duplicate => "duplicate",
            RejectReason::Expired => "expired",
            RejectReason::Superseded => "superseded",
            RejectReason::Overrun => "overrun",
        };
        f.write_str(name)
    }
}

/// Counts per [`RejectReason`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RejectCounts([u64; RejectReason::ALL.len()]);

impl RejectCounts {
    /// Count one more.
    pub fn add(&mut self, reason: RejectReason) {
        self.0[reason.index()] += 1;
    }

    /// The count for one reason.
    pub fn get(&self, reason: RejectReason) -> u64 {
        self.0[reason.index()]
    }

    /// The sum over every reason.
    pub fn total(&self) -> u64 {
        self.0.iter().sum()
    }

    /// Each reason with its count, in code order.
    pub fn iter(&self) -> impl Iterator<Item = (RejectReason, u64)> + '_ {
        RejectReason::ALL.into_iter().map(|r| (r, self.get(r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_index_the_counts() {
        let mut counts = RejectCounts::default();
        for reason in RejectReason::ALL {
            assert_eq!(RejectReason::from_code(reason.code()), Some(reason));
            counts.add(reason);
        }
        assert_eq!(RejectReason::from_code(0), None);
        assert_eq!(RejectReason::from_code(12), None);
        assert_eq!(counts.total(), 11);
        assert!(counts.iter().all(|(_, n)| n == 1));
    }
}

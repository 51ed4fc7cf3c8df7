//! The link's streams: which messages share a sequence, and what the link promises for each.

use glide_messages::MessageKind;

/// A sequence of messages from one vehicle to another, numbered on its own.
///
/// Each stream has a [`StreamClass`] (what the link promises) and a [`Priority`] (what goes
/// first when a backlog drains).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Stream {
    /// `VictimDetection`: never dropped, delivered in order, first when a backlog drains.
    Victims = 1,
    /// `RecoveryRequest`: never dropped, delivered in order, first when a backlog drains.
    Recovery = 2,
    /// `ObstacleReport` and `ObservedArea` in one sequence, because map evidence depends on
    /// its order: never dropped, delivered in order.
    Map = 3,
    /// `ScoutTask`: delivered at most once, and never once older than its lifetime.
    ScoutTask = 4,
    /// `VehicleState`: latest only.
    VehicleState = 5,
    /// `Heartbeat`: latest only.
    Heartbeat = 6,
}

/// What the link promises for the messages of a stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StreamClass {
    /// Kept until acknowledged, resent until then, delivered exactly once (after the
    /// receiver's dedupe) and in order per source.
    NeverDrop,
    /// Each message replaces its predecessor: only the newest is kept and resent, and the
    /// newest is always delivered eventually; within one run of the receiver an older one
    /// is never delivered after a newer.
    LatestOnly,
    /// Delivered at most once, never after its lifetime (the sender's age of the message,
    /// bounded from above at the receiver), and never after a newer one of its stream.
    Expiring,
}

/// The order in which streams use the link when more is queued than it carries at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Priority {
    /// Victims and recovery requests.
    Urgent = 0,
    /// Streams that hold at most a few messages and lose their value with time: scout
    /// tasks, vehicle states, heartbeats.
    Fresh = 1,
    /// The map stream, whose backlog may be thousands of messages long.
    Bulk = 2,
}

impl Stream {
    /// Every stream, in code order.
    pub const ALL: [Stream; 6] =
        [Stream::Victims, Stream::Recovery, Stream::Map, Stream::ScoutTask, Stream::VehicleState, Stream::Heartbeat];

    /// The stream a message kind travels in.
    pub fn of(kind: MessageKind) -> Stream {
        match kind {
            MessageKind::VictimDetection => Stream::Victims,
            MessageKind::RecoveryRequest => Stream::Recovery,
            MessageKind::ObstacleReport | MessageKind::ObservedArea => Stream::Map,
            MessageKind::ScoutTask => Stream::ScoutTask,
            MessageKind::VehicleState => Stream::VehicleState,
            MessageKind::Heartbeat => Stream::Heartbeat,
        }
    }

    /// The stream of a raw code, if known.
    pub fn from_code(code: u8) -> Option<Stream> {
        Self::ALL.into_iter().find(|s| *s as u8 == code)
    }

    /// The stream's code on the wire.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// What the link promises for this stream.
    pub fn class(self) -> StreamClass {
        match self {
            Stream::Victims | Stream::Recovery | Stream::Map => StreamClass::NeverDrop,
            Stream::ScoutTask => StreamClass::Expiring,
            Stream::VehicleState | Stream::Heartbeat => StreamClass::LatestOnly,
        }
    }

    /// When this stream goes, relative to the others.
    pub fn priority(self) -> Priority {
        match self {
            Stream::Victims | Stream::Recovery => Priority::Urgent,
            Stream::ScoutTask | Stream::VehicleState | Stream::Heartbeat => Priority::Fresh,
            Stream::Map => Priority::Bulk,
        }
    }

    /// True when a message of `kind` belongs in this stream.
    pub fn carries(self, kind: MessageKind) -> bool {
        Stream::of(kind) == self
    }

    /// The streams in the order a draining backlog serves them: by priority, then by code.
    pub fn by_priority() -> [Stream; 6] {
        let mut all = Self::ALL;
        all.sort_by_key(|s| (s.priority(), s.code()));
        all
    }
}

impl std::fmt::Display for Stream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Stream::Victims => "victims",
            Stream::Recovery => "recovery",
            Stream::Map => "map",
            Stream::ScoutTask => "scout-task",
            Stream::VehicleState => "vehicle-state",
            Stream::Heartbeat => "heartbeat",
        };
        f.write_str(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_a_stream_and_codes_round_trip() {
        for kind in MessageKind::ALL {
            assert!(Stream::of(kind).carries(kind));
        }
        for stream in Stream::ALL {
            assert_eq!(Stream::from_code(stream.code()), Some(stream));
        }
        assert_eq!(Stream::from_code(0), None);
        assert_eq!(Stream::from_code(7), None);
    }

    #[test]
    fn urgent_streams_drain_first_and_the_map_last() {
        let order = Stream::by_priority();
        assert_eq!(&order[..2], &[Stream::Victims, Stream::Recovery]);
        assert_eq!(order[5], Stream::Map);
    }
}

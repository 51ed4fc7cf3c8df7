//! Reading back the mission PX4 holds, as a sans-IO state machine, to tell whether the
//! mission a restarted companion finds PX4 flying is its own.
//!
//! The MAVLink mission download: we ask with MISSION_REQUEST_LIST, the vehicle answers
//! MISSION_COUNT, we request each item by number (MISSION_REQUEST_INT) and the vehicle
//! answers MISSION_ITEM_INT; we end the transfer with MISSION_ACK. The count and every item
//! are compared with ours as they come, so a different mission is known at its first
//! difference (the transfer is then ended there). Lost frames are recovered by asking again
//! when nothing comes back for `timeout`, up to `max_retries` times in a row.
//!
//! Items compare as PX4 stores them: the command, the frame (a `_INT` frame is the same as
//! its plain counterpart), the position to 1e-7° and 1 cm, the parameters to 1e-4 (NaN
//! equals NaN: the autopilot's default) and autocontinue.

use mavlink::dialects::common::{MavFrame, MISSION_ITEM_INT_DATA};

use crate::mission::item::{Mission, MissionItem};

/// What to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadbackSend {
    /// MISSION_REQUEST_LIST.
    RequestList,
    /// MISSION_REQUEST_INT for this item.
    RequestItem(u16),
    /// MISSION_ACK (accepted): the transfer is over.
    Ack,
}

/// What the read-back found.
#[derive(Debug, Clone, PartialEq)]
pub enum ReadbackPhase {
    /// Reading.
    Reading,
    /// PX4 holds our mission, item for item.
    Same,
    /// PX4 holds another mission: why, for the status.
    Different(String),
    /// PX4 did not answer (what was waited for, and how often it was asked).
    NoAnswer(String),
}

/// The read-back of the vehicle's mission against `ours`.
#[derive(Debug, Clone)]
pub struct Readback {
    timeout_us: u64,
    max_retries: u32,
    phase: ReadbackPhase,
    /// The count, once PX4 said it.
    count: Option<u16>,
    /// The next item to ask for.
    next: u16,
    last_sent: Option<(ReadbackSend, u64)>,
    retries: u32,
}

impl Readback {
    /// A read-back that asks again after `timeout_s` of silence, `max_retries` times.
    pub fn new(timeout_s: f64, max_retries: u32) -> Self {
        Self {
            timeout_us: (timeout_s * 1e6) as u64,
            max_retries,
            phase: ReadbackPhase::Reading,
            count: None,
            next: 0,
            last_sent: None,
            retries: 0,
        }
    }

    /// What it found so far.
    pub fn phase(&self) -> &ReadbackPhase {
        &self.phase
    }

    fn send(&mut self, send: ReadbackSend, now_us: u64) -> Option<ReadbackSend> {
        self.last_sent = Some((send, now_us));
        Some(send)
    }

    /// Start at `now_us`.
    pub fn start(&mut self, now_us: u64) -> Option<ReadbackSend> {
        self.send(ReadbackSend::RequestList, now_us)
    }

    fn end(&mut self, phase: ReadbackPhase) -> Option<ReadbackSend> {
        self.phase = phase;
        self.last_sent = None;
        Some(ReadbackSend::Ack)
    }

    /// PX4's MISSION_COUNT.
    pub fn on_count(&mut self, count: u16, ours: &Mission, now_us: u64) -> Option<ReadbackSend> {
        if self.phase != ReadbackPhase::Reading || self.count.is_some() {
            return None;
        }
        self.retries = 0;
        if count != ours.count() {
            self.phase = ReadbackPhase::Different(format!("{count} items, ours has {}", ours.count()));
            self.last_sent = None;
            // An empty list needs no acknowledgement; a transfer begun is ended.
            return (count > 0).then_some(ReadbackSend::Ack);
        }
        self.count = Some(count);
        self.send(ReadbackSend::RequestItem(0), now_us)
    }

    /// PX4's MISSION_ITEM_INT.
    pub fn on_item(&mut self, item: &MISSION_ITEM_INT_DATA, ours: &Mission, now_us: u64) -> Option<ReadbackSend> {
        let count = self.count?;
        if self.phase != ReadbackPhase::Reading || item.seq != self.next {
            return None;
        }
        self.retries = 0;
        let Some(mine) = ours.item(item.seq) else { return self.end(ReadbackPhase::Different("no such item".into())) };
        if !same_item(mine, item) {
            return self.end(ReadbackPhase::Different(format!("item {} differs", item.seq)));
        }
        self.next += 1;
        if self.next == count {
            return self.end(ReadbackPhase::Same);
        }
        self.send(ReadbackSend::RequestItem(self.next), now_us)
    }

    /// One step at `now_us`: ask again after a silence, give up after the retries.
    pub fn tick(&mut self, now_us: u64) -> Option<ReadbackSend> {
        let (last, at) = self.last_sent?;
        if self.phase != ReadbackPhase::Reading || now_us.saturating_sub(at) < self.timeout_us {
            return None;
        }
        if self.retries >= self.max_retries {
            let what = match last {
                ReadbackSend::RequestList => "MISSION_COUNT".to_string(),
                ReadbackSend::RequestItem(seq) => format!("item {seq}"),
                ReadbackSend::Ack => "nothing".to_string(),
            };
            self.phase = ReadbackPhase::NoAnswer(format!("{what} after {} requests", self.retries + 1));
            self.last_sent = None;
            return None;
        }
        self.retries += 1;
        self.send(last, now_us)
    }
}

/// A `_INT` frame as its plain counterpart (the same coordinates, carried as integers).
/// MAVLink deprecated the `_INT` frames as synonyms; autopilots still report items in them.
#[allow(deprecated)]
fn plain(frame: MavFrame) -> MavFrame {
    match frame {
        MavFrame::MAV_FRAME_GLOBAL_INT => MavFrame::MAV_FRAME_GLOBAL,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT,
        f => f,
    }
}

fn same_param(a: f32, b: f32) -> bool {
    (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-4
}

/// Whether PX4's `theirs` is our item `mine`, as PX4 stores it.
pub fn same_item(mine: &MissionItem, theirs: &MISSION_ITEM_INT_DATA) -> bool {
    let params = [theirs.param1, theirs.param2, theirs.param3, theirs.param4];
    mine.command == theirs.command
        && plain(mine.frame) == plain(theirs.frame)
        && mine.params.iter().zip(params).all(|(a, b)| same_param(*a, b))
        && (i64::from(mine.x) - i64::from(theirs.x)).abs() <= 1
        && (i64::from(mine.y) - i64::from(theirs.y)).abs() <= 1
        && (mine.z - theirs.z).abs() <= 0.01
        && mine.autocontinue == (theirs.autocontinue != 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{MavCmd, MavMessage};

    fn wp(lat_e7: i32) -> MissionItem {
        MissionItem {
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            params: [0.0, 2.0, 0.0, f32::NAN],
            x: lat_e7,
            y: 80_000_000,
            z: 15.0,
            autocontinue: true,
        }
    }

    fn as_px4(item: &MissionItem, seq: u16) -> MISSION_ITEM_INT_DATA {
        match item.message(seq, (1, 191)) {
            MavMessage::MISSION_ITEM_INT(i) => i,
            _ => unreachable!(),
        }
    }

    fn ours() -> Mission {
        Mission::new(vec![wp(470_000_000), wp(470_000_100), wp(470_000_200)]).unwrap()
    }

    #[test]
    #[allow(deprecated)]
    fn our_own_mission_reads_back_the_same() {
        let m = ours();
        let mut r = Readback::new(1.0, 2);
        assert_eq!(r.start(0), Some(ReadbackSend::RequestList));
        assert_eq!(r.on_count(3, &m, 10), Some(ReadbackSend::RequestItem(0)));
        // As PX4 answers: the `_INT` frame, not marked current.
        let mut first = as_px4(&m.items()[0], 0);
        first.frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
        first.current = 0;
        assert_eq!(r.on_item(&first, &m, 20), Some(ReadbackSend::RequestItem(1)));
        assert_eq!(r.on_item(&first, &m, 25), None, "a repeat is not the next item");
        assert_eq!(r.on_item(&as_px4(&m.items()[1], 1), &m, 30), Some(ReadbackSend::RequestItem(2)));
        assert_eq!(r.on_item(&as_px4(&m.items()[2], 2), &m, 40), Some(ReadbackSend::Ack));
        assert_eq!(r.phase(), &ReadbackPhase::Same);
        assert_eq!(r.tick(10_000_000), None);
    }

    #[test]
    fn another_mission_is_known_at_its_first_difference() {
        let m = ours();
        let mut r = Readback::new(1.0, 2);
        r.start(0);
        assert_eq!(r.on_count(4, &m, 10), Some(ReadbackSend::Ack));
        assert_eq!(r.phase(), &ReadbackPhase::Different("4 items, ours has 3".into()));
        let mut r = Readback::new(1.0, 2);
        r.start(0);
        assert_eq!(r.on_count(0, &m, 10), None, "an empty list is not acknowledged");
        let mut r = Readback::new(1.0, 2);
        r.start(0);
        r.on_count(3, &m, 10);
        r.on_item(&as_px4(&m.items()[0], 0), &m, 20);
        let moved = as_px4(&wp(470_000_150), 1);
        assert_eq!(r.on_item(&moved, &m, 30), Some(ReadbackSend::Ack));
        assert_eq!(r.phase(), &ReadbackPhase::Different("item 1 differs".into()));
        // A rounding of the last digit, a NaN kept: still the same item.
        let mut close = as_px4(&m.items()[1], 1);
        close.x += 1;
        close.z += 0.005;
        assert!(same_item(&m.items()[1], &close));
        close.param4 = 0.0;
        assert!(!same_item(&m.items()[1], &close));
    }

    #[test]
    fn silence_is_asked_again_then_given_up() {
        let m = ours();
        let mut r = Readback::new(1.0, 2);
        r.start(0);
        assert_eq!(r.tick(999_999), None);
        assert_eq!(r.tick(1_000_000), Some(ReadbackSend::RequestList));
        assert_eq!(r.on_count(3, &m, 1_500_000), Some(ReadbackSend::RequestItem(0)));
        assert_eq!(r.tick(2_500_000), Some(ReadbackSend::RequestItem(0)));
        assert_eq!(r.tick(3_500_000), Some(ReadbackSend::RequestItem(0)));
        assert_eq!(r.tick(4_500_000), None);
        assert_eq!(r.phase(), &ReadbackPhase::NoAnswer("item 0 after 3 requests".into()));
    }
}

//! The MAVLink mission upload as a sans-IO state machine.
//!
//! The vehicle drives the transfer: we announce MISSION_COUNT (after MISSION_CLEAR_ALL when
//! asked), it requests each item by number (MISSION_REQUEST_INT, or the older
//! MISSION_REQUEST), we answer each request with that MISSION_ITEM_INT, and it ends the
//! transfer with MISSION_ACK. Lost frames are recovered by resending: when nothing comes
//! back for `timeout`, what was sent last goes again (the count before the first request, a
//! cleared list before that, else the last item: if the item was lost the vehicle takes it,
//! if its next request was lost it asks again), up to `max_retries` times in a row.
//! Requests may repeat or come out of order; each is answered. A MISSION_ACK other than
//! MAV_MISSION_ACCEPTED ends the upload as refused, with the vehicle's reason.
//!
//! The messages carry no mission type: the dialect is built without MAVLink 2 extension
//! fields, so they go out zero-truncated, which reads as MAV_MISSION_TYPE_MISSION.

use mavlink::dialects::common::MavMissionResult;

/// What to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UploadSend {
    /// MISSION_CLEAR_ALL.
    ClearAll,
    /// MISSION_COUNT with this count.
    Count(u16),
    /// MISSION_ITEM_INT for this item.
    Item(u16),
}

/// Why an upload failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UploadError {
    /// The vehicle answered with a MISSION_ACK other than accepted.
    #[error("the autopilot refused the mission: {result:?} (after {sent} of {count} items)")]
    Refused {
        /// Its reason.
        result: MavMissionResult,
        /// Items sent by then.
        sent: u16,
        /// Items in the mission.
        count: u16,
    },
    /// Nothing came back.
    #[error("no answer from the autopilot to {waiting_for} after {attempts} attempts")]
    Timeout {
        /// What was waited for.
        waiting_for: String,
        /// How often it was sent.
        attempts: u32,
    },
    /// MAV_MISSION_ACCEPTED before every item was requested.
    #[error("the autopilot acknowledged the mission after {sent} of {count} items")]
    EarlyAck {
        /// Items sent by then.
        sent: u16,
        /// Items in the mission.
        count: u16,
    },
}

/// Where the upload is.
#[derive(Debug, Clone, PartialEq)]
pub enum UploadPhase {
    /// Not started.
    Idle,
    /// MISSION_CLEAR_ALL sent, waiting for its acknowledgement.
    Clearing,
    /// MISSION_COUNT sent, waiting for requests and then the acknowledgement.
    Sending,
    /// The vehicle accepted the whole mission.
    Done,
    /// It did not.
    Failed(UploadError),
}

/// One upload of a mission of `count` items.
#[derive(Debug, Clone)]
pub struct Upload {
    count: u16,
    clear_first: bool,
    timeout_us: u64,
    max_retries: u32,
    phase: UploadPhase,
    last_sent: Option<UploadSend>,
    last_activity_us: u64,
    retries: u32,
    resends: u32,
    requested: Vec<bool>,
}

impl Upload {
    /// An upload of `count` items; resend after `timeout_s` of silence, at most
    /// `max_retries` times in a row.
    pub fn new(count: u16, clear_first: bool, timeout_s: f64, max_retries: u32) -> Self {
        Self {
            count,
            clear_first,
            timeout_us: (timeout_s * 1e6) as u64,
            max_retries,
            phase: UploadPhase::Idle,
            last_sent: None,
            last_activity_us: 0,
            retries: 0,
            resends: 0,
            requested: vec![false; usize::from(count)],
        }
    }

    /// Where it is.
    pub fn phase(&self) -> &UploadPhase {
        &self.phase
    }

    /// Items requested at least once.
    pub fn items_sent(&self) -> u16 {
        self.requested.iter().filter(|r| **r).count() as u16
    }

    /// Messages sent again after a timeout, in all.
    pub fn resends(&self) -> u32 {
        self.resends
    }

    fn send(&mut self, s: UploadSend, now_us: u64) -> Option<UploadSend> {
        self.last_sent = Some(s);
        self.last_activity_us = now_us;
        Some(s)
    }

    /// Begin: the first message to send.
    pub fn start(&mut self, now_us: u64) -> Option<UploadSend> {
        if self.phase != UploadPhase::Idle {
            return None;
        }
        if self.clear_first {
            self.phase = UploadPhase::Clearing;
            self.send(UploadSend::ClearAll, now_us)
        } else {
            self.phase = UploadPhase::Sending;
            self.send(UploadSend::Count(self.count), now_us)
        }
    }

    /// The vehicle asks for item `seq`: the item, unless it is not one of ours.
    pub fn on_request(&mut self, seq: u16, now_us: u64) -> Option<UploadSend> {
        if self.phase != UploadPhase::Sending || seq >= self.count {
            return None;
        }
        self.retries = 0;
        self.requested[usize::from(seq)] = true;
        self.send(UploadSend::Item(seq), now_us)
    }

    /// The vehicle's MISSION_ACK: ends the upload, or after clearing starts it.
    pub fn on_ack(&mut self, result: MavMissionResult, now_us: u64) -> Option<UploadSend> {
        let accepted = result == MavMissionResult::MAV_MISSION_ACCEPTED;
        let sent = self.items_sent();
        match self.phase {
            UploadPhase::Clearing if accepted => {
                self.phase = UploadPhase::Sending;
                self.retries = 0;
                self.send(UploadSend::Count(self.count), now_us)
            }
            UploadPhase::Sending if accepted && sent == self.count => {
                self.phase = UploadPhase::Done;
                None
            }
            UploadPhase::Sending if accepted => {
                self.phase = UploadPhase::Failed(UploadError::EarlyAck { sent, count: self.count });
                None
            }
            UploadPhase::Clearing | UploadPhase::Sending => {
                self.phase = UploadPhase::Failed(UploadError::Refused { result, sent, count: self.count });
                None
            }
            _ => None,
        }
    }

    /// Time passes: resend what was sent last when nothing came back for the timeout.
    pub fn tick(&mut self, now_us: u64) -> Option<UploadSend> {
        if !matches!(self.phase, UploadPhase::Clearing | UploadPhase::Sending) {
            return None;
        }
        let last = self.last_sent?;
        if now_us.saturating_sub(self.last_activity_us) < self.timeout_us {
            return None;
        }
        if self.retries >= self.max_retries {
            let waiting_for = match last {
                UploadSend::ClearAll => "MISSION_CLEAR_ALL".to_owned(),
                UploadSend::Count(_) => "MISSION_COUNT".to_owned(),
                UploadSend::Item(seq) if seq + 1 == self.count => format!("item {seq} (the last)"),
                UploadSend::Item(seq) => format!("item {seq}"),
            };
            self.phase = UploadPhase::Failed(UploadError::Timeout { waiting_for, attempts: self.retries + 1 });
            return None;
        }
        self.retries += 1;
        self.resends += 1;
        self.send(last, now_us)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use MavMissionResult::*;

    const S: u64 = 1_000_000;

    #[test]
    fn every_request_is_answered_and_the_ack_ends_it() {
        let mut u = Upload::new(3, false, 1.0, 2);
        assert_eq!(u.start(0), Some(UploadSend::Count(3)));
        assert_eq!(u.start(0), None, "once");
        assert_eq!(u.on_request(0, 10), Some(UploadSend::Item(0)));
        assert_eq!(u.on_request(0, 20), Some(UploadSend::Item(0)), "a repeated request is answered again");
        assert_eq!(u.on_request(9, 30), None, "not ours");
        assert_eq!(u.on_request(2, 40), Some(UploadSend::Item(2)));
        assert_eq!(u.on_ack(MAV_MISSION_ACCEPTED, 50), None);
        assert_eq!(u.phase(), &UploadPhase::Failed(UploadError::EarlyAck { sent: 2, count: 3 }));

        let mut u = Upload::new(2, true, 1.0, 2);
        assert_eq!(u.start(0), Some(UploadSend::ClearAll));
        assert_eq!(u.on_ack(MAV_MISSION_ACCEPTED, 1), Some(UploadSend::Count(2)));
        u.on_request(0, 2);
        u.on_request(1, 3);
        u.on_ack(MAV_MISSION_ACCEPTED, 4);
        assert_eq!((u.phase(), u.items_sent(), u.resends()), (&UploadPhase::Done, 2, 0));
    }

    #[test]
    fn silence_resends_the_last_message_then_fails() {
        let mut u = Upload::new(3, false, 1.0, 2);
        u.start(0);
        assert_eq!(u.tick(S - 1), None);
        assert_eq!(u.tick(S), Some(UploadSend::Count(3)));
        u.on_request(0, S + 10);
        assert_eq!(u.tick(2 * S + 10), Some(UploadSend::Item(0)), "progress resets the retries");
        assert_eq!(u.tick(3 * S + 10), Some(UploadSend::Item(0)));
        assert_eq!(u.tick(4 * S + 10), None);
        assert_eq!(u.phase(), &UploadPhase::Failed(UploadError::Timeout { waiting_for: "item 0".into(), attempts: 3 }));
        assert_eq!(u.resends(), 3);
    }

    #[test]
    fn a_refusal_is_a_failure_with_its_reason() {
        let mut u = Upload::new(5, false, 1.0, 2);
        u.start(0);
        u.on_ack(MAV_MISSION_NO_SPACE, 1);
        let e = UploadError::Refused { result: MAV_MISSION_NO_SPACE, sent: 0, count: 5 };
        assert_eq!(u.phase(), &UploadPhase::Failed(e.clone()));
        assert!(e.to_string().contains("MAV_MISSION_NO_SPACE"), "{e}");
        assert_eq!(u.tick(10 * S), None, "over");
    }
}

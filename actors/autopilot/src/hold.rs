//! The UAV's safe state: hold position (PX4 AUTO.LOITER), for the supervision tree's root
//! escalation and the operator's hold, unless PX4 is on its way home or down.
//!
//! When the safe state engages, the actors stop, so this hook opens its own (blocking)
//! MAVLink connection from the same config. Once a second until the operator resets, it
//! sends a HEARTBEAT and what [`HoldDecision`] says: MAV_CMD_DO_SET_MODE to AUTO.LOITER,
//! or nothing while PX4 reports AUTO.RTL / AUTO.LAND or the companion's low-battery return
//! was accepted (loitering would keep a nearly empty aircraft in the air), or the
//! companion's unaccepted return command again. It reads PX4's heartbeats on the same
//! connection, starting from what the bridge's core last heard. PX4's own offboard-loss
//! failsafe (COM_OF_LOSS_T, COM_OBL_RC_ACT) would also act when setpoints stop; this makes
//! the intended action explicit instead of depending on those parameters.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use glide_runtime::supervisor::{OperatorReset, SafeState};
use mavlink::dialects::common::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{ConnectionAddress, MAVLinkMessageRaw, MavConnection, MavHeader};

use crate::actor::{AutopilotHandle, SentObserver};
use crate::battery::ReturnState;
use crate::clock::monotonic_us;
use crate::codec::{self, Signer};
use crate::config::AutopilotConfig;
use crate::hold_decision::{HoldDecision, HoldNote, Px4Mode, ReturnSeen};
use crate::signing::{KeyFileError, SigningKey};
use crate::vehicle_state::px4_mode_name;

/// How often the hold steps its decision (it sends once a second; a heartbeat heard in
/// between is acted on this soon).
const STEP: Duration = Duration::from_millis(100);

/// How long a UDP receive waits, so the reader notices the release and frees the port for
/// the bridge restarted after the reset.
const RECEIVE_TIMEOUT: Duration = Duration::from_millis(250);

/// The hold-position safe state of a UAV.
#[derive(Debug)]
pub struct HoldPosition {
    cfg: AutopilotConfig,
    signer: Option<Arc<Signer>>,
    core: Option<AutopilotHandle>,
    sent: Option<SentObserver>,
}

impl HoldPosition {
    /// A hold for the autopilot `cfg` names (its connection, ids and signing key).
    pub fn new(cfg: AutopilotConfig) -> Result<Self, KeyFileError> {
        let signer = match &cfg.signing.key_path {
            Some(p) => Some(Arc::new(Signer::new(&SigningKey::load(p)?, cfg.signing.link_id, cfg.signing.required))),
            None => None,
        };
        Ok(Self { cfg, signer, core: None, sent: None })
    }

    /// Show every message the hold sends PX4 to `sent` (the flight recorder), if given.
    pub fn observed(mut self, sent: Option<SentObserver>) -> Self {
        self.sent = sent;
        self
    }

    /// Read the bridge's `core` (it outlives the actor): where its low-battery return is,
    /// and PX4's mode as it last heard it.
    pub fn with_core(mut self, core: AutopilotHandle) -> Self {
        self.core = Some(core);
        self
    }

    fn companion_return(&self) -> ReturnState {
        self.core.as_ref().map_or(ReturnState::Normal, |c| c.inspect(|c| c.battery().state()))
    }

    fn connect(&self) -> std::io::Result<mavlink::Connection<MavMessage>> {
        let address = match ConnectionAddress::parse_address(&self.cfg.connection)? {
            ConnectionAddress::Udp(udp) => ConnectionAddress::Udp(udp.read_timeout(RECEIVE_TIMEOUT)),
            other => other,
        };
        mavlink::Connectable::connect::<MavMessage>(&address)
    }
}

/// Log what the decision notes.
fn log_note(note: HoldNote) {
    match note {
        HoldNote::Loiter { blind: false } => {
            tracing::warn!("hold-position: commanding PX4 AUTO.LOITER until operator reset");
        }
        HoldNote::Loiter { blind: true } => {
            tracing::warn!("hold-position: no PX4 heartbeat heard; commanding AUTO.LOITER without knowing PX4's mode")
        }
        HoldNote::CommandReturn => tracing::warn!(
            "hold-position: the low-battery return to launch was not accepted yet; asking PX4 for it again \
             instead of loitering"
        ),
        HoldNote::LeaveReturn(ReturnSeen::Px4Mode(mode)) => tracing::warn!(
            px4_mode = %px4_mode_name(mode),
            "hold-position: PX4 is returning or landing; leaving its return alone (no AUTO.LOITER) until \
             operator reset"
        ),
        HoldNote::LeaveReturn(ReturnSeen::CompanionAccepted) => tracing::warn!(
            "hold-position: PX4 accepted the low-battery return to launch; leaving it alone (no AUTO.LOITER) \
             until operator reset"
        ),
        HoldNote::Px4LeftReturn(mode) => tracing::warn!(
            px4_mode = %px4_mode_name(mode),
            "hold-position: PX4 left its return (a pilot, a ground station, or landed); still commanding nothing"
        ),
    }
}

impl SafeState for HoldPosition {
    fn name(&self) -> &str {
        "hold-position"
    }

    fn hold(&self, reset: &OperatorReset) {
        let conn = loop {
            match self.connect() {
                Ok(c) => break Arc::new(c),
                Err(e) => {
                    // Also while the bridge, stopped after the safe state engaged, still
                    // holds a `udpin` port.
                    tracing::error!(%e, connection = %self.cfg.connection, "hold-position: cannot open the autopilot link; retrying");
                    if reset.wait_timeout(Duration::from_secs(1)) {
                        return;
                    }
                }
            }
        };
        // 0 = broadcast: any autopilot on the link holds.
        let target = (self.cfg.target_system_id, self.cfg.target_component_id);
        let known = self
            .core
            .as_ref()
            .and_then(|c| c.inspect(|c| c.px4_mode()).map(|(armed, custom_mode)| Px4Mode { armed, custom_mode }));
        let decision = Arc::new(Mutex::new(HoldDecision::new(target, known, monotonic_us())));
        let released = Arc::new(AtomicBool::new(false));
        // `udpin` answers the last sender: receiving also keeps the peer address known.
        let reader = {
            let (conn, decision, released, signer) =
                (conn.clone(), decision.clone(), released.clone(), self.signer.clone());
            std::thread::Builder::new()
                .name("glide-hold-rx".into())
                .spawn(move || receive(&*conn, &decision, &released, signer.as_deref()))
                .map_err(|e| tracing::error!(%e, "hold-position: no reader thread; PX4's mode stays unknown"))
                .ok()
        };
        let mut sequence = 0u8;
        tracing::warn!("hold-position engaged until operator reset");
        loop {
            let step =
                decision.lock().unwrap_or_else(PoisonError::into_inner).step(monotonic_us(), self.companion_return());
            if let Some(note) = step.note {
                log_note(note);
            }
            for msg in &step.messages {
                let h = MavHeader {
                    system_id: u32::from(self.cfg.system_id),
                    component_id: self.cfg.component_id,
                    sequence,
                };
                sequence = sequence.wrapping_add(1);
                if let Some(SentObserver(observe)) = &self.sent {
                    observe(msg);
                }
                let raw = codec::encode(h, msg, self.signer.as_deref());
                if let Err(e) = conn.send_raw(&MAVLinkMessageRaw::V2(raw)) {
                    tracing::debug!(%e, "hold-position send failed");
                }
            }
            if reset.wait_timeout(STEP) {
                tracing::info!("hold-position released by operator reset");
                released.store(true, Ordering::Relaxed);
                // A UDP reader wakes within its receive timeout and lets the port go; one
                // blocked on another link ends with its next frame.
                if let Some(r) = reader.filter(|_| self.cfg.connection.starts_with("udp")) {
                    let _ = r.join();
                }
                return;
            }
        }
    }
}

/// The reader: PX4's verified frames into the decision, until released or the link fails.
fn receive<C: MavConnection<MavMessage>>(
    conn: &C,
    decision: &Mutex<HoldDecision>,
    released: &AtomicBool,
    signer: Option<&Signer>,
) {
    while !released.load(Ordering::Relaxed) {
        match conn.recv_raw() {
            Ok(raw) => {
                if let Ok((header, msg)) = codec::accept(&raw, signer) {
                    decision.lock().unwrap_or_else(PoisonError::into_inner).on_message(&header, &msg);
                }
            }
            Err(MessageReadError::Io(e))
                if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
            // A bad frame is dropped, as the bridge drops it.
            Err(MessageReadError::Parse(_)) => {}
            Err(e) => {
                tracing::warn!(%e, "hold-position: receiving from PX4 failed; its mode is no longer followed");
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hold_decision::is_loiter;

    /// Liveness deadline on the real clock: generous, never a speed assertion.
    const DEADLINE: Duration = Duration::from_secs(30);

    /// A PX4 heartbeat in `custom_mode`, armed, as bytes on the wire.
    fn px4_heartbeat(custom_mode: u32) -> Vec<u8> {
        let (header, msg) = crate::hold_decision::tests::px4_heartbeat(1, custom_mode);
        codec::encode_bytes(header, &msg, None)
    }

    /// What the hold sent, as far as the tests tell it apart.
    #[derive(Debug, PartialEq)]
    enum Sent {
        Heartbeat,
        Loiter,
    }

    #[test]
    fn loiters_on_px4s_heartbeat_gives_way_to_its_return_and_holds_until_reset() {
        let px4 = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        px4.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
        let port = px4.local_addr().unwrap().port();
        let cfg = AutopilotConfig {
            connection: format!("udpout:127.0.0.1:{port}"),
            target_system_id: 1,
            ..Default::default()
        };
        // The flight recorder's view of the hold's commands.
        let observed = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let count = observed.clone();
        let sent = SentObserver(Arc::new(move |m: &MavMessage| {
            if is_loiter(m) {
                count.fetch_add(1, Ordering::Relaxed);
            }
        }));
        let hold = Arc::new(HoldPosition::new(cfg).unwrap().observed(Some(sent)));
        let reset = Arc::new(OperatorReset::new());
        let t = {
            let (hold, reset) = (hold.clone(), reset.clone());
            std::thread::spawn(move || hold.hold(&reset))
        };
        // PX4 answers the hold's address with heartbeats in `mode` while `until` is false.
        let mut buf = [0u8; 512];
        let mut exchange = |mode: u32, until: &mut dyn FnMut(&[Sent]) -> bool| {
            let end = std::time::Instant::now() + DEADLINE;
            let mut sent = Vec::new();
            while !until(&sent) {
                assert!(std::time::Instant::now() < end, "not within {DEADLINE:?}: {sent:?}");
                let Ok((n, from)) = px4.recv_from(&mut buf) else { continue };
                px4.send_to(&px4_heartbeat(mode), from).unwrap();
                for raw in codec::split_frames(&buf[..n]) {
                    match codec::accept(&raw, None) {
                        Ok((_, MavMessage::HEARTBEAT(_))) => sent.push(Sent::Heartbeat),
                        Ok((_, m)) if is_loiter(&m) => sent.push(Sent::Loiter),
                        _ => {}
                    }
                }
            }
            sent
        };
        const MISSION: u32 = (4 << 16) | (4 << 24);
        const RTL: u32 = (4 << 16) | (5 << 24);
        let before = exchange(MISSION, &mut |s| s.contains(&Sent::Loiter));
        // PX4 returns: at most the step already under way loiters; then heartbeats only.
        let after = exchange(RTL, &mut |s| s.iter().filter(|m| **m == Sent::Heartbeat).count() >= 4);
        let received = before.iter().chain(&after).filter(|m| **m == Sent::Loiter).count();
        assert!(observed.load(Ordering::Relaxed) >= received, "the observer saw every AUTO.LOITER PX4 received");
        let last_loiter = after.iter().rposition(|m| *m == Sent::Loiter);
        let first_heartbeat = after.iter().position(|m| *m == Sent::Heartbeat);
        assert!(last_loiter.is_none() || last_loiter < first_heartbeat.map(|h| h + 2), "{after:?}");
        assert!(!t.is_finished(), "holds until the operator resets");
        reset.raise();
        t.join().unwrap();
    }
}

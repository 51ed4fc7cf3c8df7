//! Forged, tampered, replayed, expired, undecodable and misaddressed frames: each refused
//! and counted by its reason, none blocking the genuine stream.

mod support;

use glide_link::frame::{DataHeader, SALT_LEN};
use glide_link::seal::seal_data;
use glide_link::{Composer, FleetKey, Input, KeyId, Keyring, RejectReason, Restored, Stream};
use glide_messages::VehicleId;

use support::messages;
use support::pair::{endpoint, Pair, A, B};
use support::sim::fleet_keyring;

const UAV: VehicleId = VehicleId(1);
const UGV: VehicleId = VehicleId(3);
const FLEET: [VehicleId; 2] = [UAV, UGV];
const LIFETIME_US: u64 = 500_000;

fn pair() -> (Pair, Composer) {
    let ring = fleet_keyring();
    let a = endpoint(UAV, 1, &FLEET, &ring, Restored::default(), 0);
    let b = endpoint(UGV, 1, &FLEET, &ring, Restored::default(), 0);
    (Pair::new(a, b), Composer::new(UAV, 1, ring, LIFETIME_US))
}

fn rejected(p: &Pair, side: usize, reason: RejectReason) -> u64 {
    p.eps[side].counters().rejected.get(reason)
}

fn victim_frame(composer: &mut Composer, n: u64) -> Vec<u8> {
    composer.compose(UGV, &messages::victim(UAV, n), 0, [n as u8; SALT_LEN]).unwrap().frame.to_vec()
}

#[test]
fn forged_and_tampered_frames_are_counted_and_never_consume_a_sequence_number() {
    let (mut p, mut composer) = pair();
    let genuine = victim_frame(&mut composer, 1);
    // The same header sealed by an outsider's key under the fleet's key id.
    let outsider = Keyring::new(KeyId(1), &FleetKey::from_bytes([0x11; 32]));
    let mut forger = Composer::new(UAV, 1, outsider, LIFETIME_US);
    let forged = victim_frame(&mut forger, 1);
    // And under a key id the fleet does not use.
    let mut stranger = Composer::new(UAV, 1, Keyring::new(KeyId(9), &FleetKey::from_bytes([0x11; 32])), LIFETIME_US);
    let unknown_key = victim_frame(&mut stranger, 1);
    let mut tampered_body = genuine.clone();
    *tampered_body.last_mut().unwrap() ^= 0x40;
    let mut tampered_seq = genuine.clone();
    tampered_seq[12] ^= 0x01; // the sequence number: 1 becomes 0, or another number
    let mut tampered_position = genuine.clone();
    tampered_position[40] ^= 0x80; // inside the ciphertext

    for frame in [&forged, &tampered_body, &tampered_position] {
        p.input(B, Input::Received(frame));
    }
    p.input(B, Input::Received(&unknown_key));
    p.input(B, Input::Received(&tampered_seq));
    assert!(p.delivered[B].is_empty());
    assert_eq!(rejected(&p, B, RejectReason::Unauthenticated), 3);
    assert_eq!(rejected(&p, B, RejectReason::UnknownKey), 1);
    assert_eq!(rejected(&p, B, RejectReason::Malformed) + rejected(&p, B, RejectReason::Unauthenticated), 4);

    // None of them took sequence number 1: the genuine frame is delivered.
    p.input(B, Input::Received(&genuine));
    assert_eq!(p.delivered[B].len(), 1);
    assert_eq!(p.delivered[B][0].message, messages::victim(UAV, 1));
    assert_eq!(p.delivered[B][0].id.seq, 1);
}

#[test]
fn a_forged_acknowledgement_does_not_make_the_sender_forget() {
    let (mut p, mut composer) = pair();
    p.cut[B] = true; // nothing reaches the receiver
    let entry = composer.compose(UGV, &messages::victim(UAV, 1), 0, [1; SALT_LEN]).unwrap();
    p.input(A, Input::Queued(entry));
    assert_eq!(p.eps[A].queued(UGV, Stream::Victims), 1);
    // The receiver's acknowledgements, but sealed by an outsider.
    let outsider = Keyring::new(KeyId(1), &FleetKey::from_bytes([0x11; 32]));
    let mut liar = endpoint(UGV, 1, &FLEET, &outsider, Restored::default(), 0);
    let outputs = liar.handle(p.now, Input::Tick);
    let ack = outputs
        .into_iter()
        .find_map(|o| match o {
            glide_link::Output::Transmit { frame, .. } => Some(frame.to_vec()),
            _ => None,
        })
        .expect("a keepalive");
    p.input(A, Input::Received(&ack));
    assert_eq!(rejected(&p, A, RejectReason::Unauthenticated), 1);
    assert_eq!(p.eps[A].queued(UGV, Stream::Victims), 1);
}

#[test]
fn replays_are_duplicates_and_replays_of_a_finished_boot_are_stale() {
    let (mut p, mut composer) = pair();
    let entry = composer.compose(UGV, &messages::victim(UAV, 1), 0, [1; SALT_LEN]).unwrap();
    let recorded = entry.frame.to_vec();
    p.input(A, Input::Queued(entry));
    assert_eq!(p.delivered[B].len(), 1);
    assert_eq!(p.acknowledged[A], vec![(Stream::Victims, 1, 1)]);
    p.input(B, Input::Received(&recorded));
    assert_eq!(rejected(&p, B, RejectReason::Duplicate), 1);

    // The sender restarts with nothing left from boot 1; its next control frame says so.
    let ring = fleet_keyring();
    p.eps[A] = endpoint(UAV, 2, &FLEET, &ring, Restored::default(), p.now);
    p.input(A, Input::Tick);
    p.input(B, Input::Received(&recorded));
    assert_eq!(rejected(&p, B, RejectReason::StaleEpoch), 1);
    assert_eq!(p.delivered[B].len(), 1);
}

#[test]
fn an_expired_scout_task_is_refused_and_a_fresh_one_delivered() {
    let ring = fleet_keyring();
    // The scout task goes from the ground vehicle to the UAV.
    let a = endpoint(UGV, 1, &FLEET, &ring, Restored::default(), 0);
    let b = endpoint(UAV, 1, &FLEET, &ring, Restored::default(), 0);
    let mut p = Pair::new(a, b);
    let mut composer = Composer::new(UGV, 1, ring, LIFETIME_US);
    // Keepalives both ways bound each side's clock.
    p.run_until(p.now + 600_000);
    let task = |composer: &mut Composer, n: u64, now: u64| {
        composer.compose(UAV, &messages::scout_task(UGV, UAV, n), now, [n as u8; SALT_LEN]).unwrap().frame.to_vec()
    };
    let stale = task(&mut composer, 1, p.now);
    p.run_until(p.now + LIFETIME_US + 1);
    p.input(B, Input::Received(&stale));
    assert_eq!(rejected(&p, B, RejectReason::Expired), 1);
    assert!(p.delivered[B].is_empty());

    let fresh = task(&mut composer, 2, p.now);
    p.run_until(p.now + LIFETIME_US / 2);
    p.input(B, Input::Received(&fresh));
    assert_eq!(p.delivered[B].len(), 1);
    assert_eq!(p.delivered[B][0].id.seq, 2);
    // Delivered once: a replay is a duplicate, the older task superseded.
    p.input(B, Input::Received(&fresh));
    p.input(B, Input::Received(&stale));
    assert_eq!(p.delivered[B].len(), 1);
    assert_eq!(rejected(&p, B, RejectReason::Duplicate), 1);
    assert_eq!(rejected(&p, B, RejectReason::Superseded), 1);
}

#[test]
fn a_scout_task_waits_for_a_clock_bound_before_it_is_delivered() {
    let ring = fleet_keyring();
    let a = endpoint(UGV, 1, &FLEET, &ring, Restored::default(), 0);
    let b = endpoint(UAV, 1, &FLEET, &ring, Restored::default(), 0);
    let mut p = Pair::new(a, b);
    let mut composer = Composer::new(UGV, 1, ring, LIFETIME_US);
    let frame = composer.compose(UAV, &messages::scout_task(UGV, UAV, 1), p.now, [1; SALT_LEN]).unwrap().frame.to_vec();
    // Nothing has crossed yet: the receiver cannot bound the sender's clock, holds the
    // task and asks for an echo; the answer bounds it and the task is delivered.
    p.cut[A] = true;
    p.input(B, Input::Received(&frame));
    assert!(p.delivered[B].is_empty());
    p.cut[A] = false;
    p.run_until(p.now + 10_000);
    assert!(p.delivered[B].is_empty(), "the echo request was cut");
    p.run_until(p.now + 300_000);
    assert_eq!(p.delivered[B].len(), 1);
}

#[test]
fn an_authentic_undecodable_frame_is_acknowledged_as_rejected_and_does_not_block_its_stream() {
    let (mut p, mut composer) = pair();
    let first = composer.compose(UGV, &messages::victim(UAV, 1), 0, [1; SALT_LEN]).unwrap();
    let second = composer.compose(UGV, &messages::victim(UAV, 2), 0, [2; SALT_LEN]).unwrap();
    // The receiver sees, in place of the first, an authentic frame whose message does
    // not decode (a newer message format, a sender bug).
    let garbage_header = DataHeader {
        key_id: KeyId(1),
        source: UAV,
        dest: UGV,
        epoch: 1,
        stream: Stream::Victims,
        seq: 1,
        salt: [7; SALT_LEN],
        expiry: None,
    };
    let garbage = seal_data(&fleet_keyring(), &garbage_header, b"not a message frame").unwrap();
    p.cut[B] = true;
    p.input(A, Input::Queued(first));
    p.input(A, Input::Queued(second));
    p.cut[B] = false;
    p.input(B, Input::Received(&garbage));
    let data_frames: Vec<&Vec<u8>> = p.wire.iter().filter(|(to, f)| *to == B && f[1] == 1).map(|(_, f)| f).collect();
    assert_eq!(data_frames.len(), 2, "each sent once");
    let second_frame = data_frames[1].clone();
    p.input(B, Input::Received(&second_frame));
    assert_eq!(p.delivered[B].len(), 1);
    assert_eq!(p.delivered[B][0].message, messages::victim(UAV, 2));
    assert_eq!(rejected(&p, B, RejectReason::Undecodable), 1);
    // Both are acknowledged, and the sender hears why the first was refused.
    assert_eq!(p.eps[A].queued(UGV, Stream::Victims), 0);
    assert_eq!(p.eps[A].counters().rejected_by_peers.get(RejectReason::Undecodable), 1);
}

#[test]
fn misaddressed_frames_and_frames_from_outside_the_fleet_are_refused() {
    let (mut p, mut composer) = pair();
    let for_someone_else =
        composer.compose(VehicleId(2), &messages::victim(UAV, 1), 0, [1; SALT_LEN]).unwrap().frame.to_vec();
    let mut intruder = Composer::new(VehicleId(9), 1, fleet_keyring(), LIFETIME_US);
    let from_outside =
        intruder.compose(UGV, &messages::victim(VehicleId(9), 1), 0, [1; SALT_LEN]).unwrap().frame.to_vec();
    p.input(B, Input::Received(&for_someone_else));
    p.input(B, Input::Received(&from_outside));
    p.input(B, Input::Received(b"\x01\x01"));
    assert_eq!(rejected(&p, B, RejectReason::Misaddressed), 1);
    assert_eq!(rejected(&p, B, RejectReason::UnknownSource), 1);
    assert_eq!(rejected(&p, B, RejectReason::Malformed), 1);
    assert!(p.delivered[B].is_empty());
}

#[test]
fn during_a_key_rotation_frames_under_either_key_are_accepted() {
    let old = FleetKey::from_bytes([0x5A; 32]);
    let new = FleetKey::from_bytes([0xA5; 32]);
    let rotating = Keyring::new(KeyId(2), &new).with_previous(KeyId(1), &old);
    let a = endpoint(UAV, 1, &FLEET, &fleet_keyring(), Restored::default(), 0);
    let b = endpoint(UGV, 1, &FLEET, &rotating, Restored::default(), 0);
    let mut p = Pair::new(a, b);
    let mut on_old = Composer::new(UAV, 1, Keyring::new(KeyId(1), &old), LIFETIME_US);
    let mut on_new = Composer::new(UAV, 2, Keyring::new(KeyId(2), &new), LIFETIME_US);
    p.input(B, Input::Received(&victim_frame(&mut on_old, 1)));
    p.input(B, Input::Received(&victim_frame(&mut on_new, 1)));
    assert_eq!(p.delivered[B].len(), 2);
}

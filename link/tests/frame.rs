//! The link frame parser against arbitrary and mutated bytes, the headers' round trip,
//! and what a victim detection costs on the wire.

mod support;

use glide_link::frame::{
    Ack, ControlHeader, DataHeader, Echo, RejectNotice, SyncBlock, MAX_ACKS, MAX_NOTICES, SALT_LEN,
};
use glide_link::seal::{open_control, open_data, seal_control, seal_data};
use glide_link::{parse, Composer, Expiry, Frame, Input, KeyId, Output, RejectReason, Restored, Stream, StreamClass};
use glide_messages::VehicleId;
use proptest::prelude::*;

use support::messages;
use support::pair::endpoint;
use support::sim::fleet_keyring;

fn stream() -> impl Strategy<Value = Stream> {
    prop::sample::select(Stream::ALL.to_vec())
}

fn reason() -> impl Strategy<Value = RejectReason> {
    prop::sample::select(RejectReason::ALL.to_vec())
}

fn data_header() -> impl Strategy<Value = DataHeader> {
    (any::<u16>(), any::<u16>(), any::<u32>(), stream(), 1..u64::MAX, any::<[u8; SALT_LEN]>(), any::<(u64, u64)>())
        .prop_map(|(source, dest, epoch, stream, seq, salt, (created_us, lifetime_us))| DataHeader {
            key_id: KeyId(1),
            source: VehicleId(source),
            dest: VehicleId(dest),
            epoch,
            stream,
            seq,
            salt,
            expiry: (stream.class() == StreamClass::Expiring).then_some(Expiry { created_us, lifetime_us }),
        })
}

fn control_header() -> impl Strategy<Value = ControlHeader> {
    let ack = (stream(), any::<u32>(), any::<u64>(), any::<u64>())
        .prop_map(|(stream, epoch, cumulative, selective)| Ack { stream, epoch, cumulative, selective });
    let notice = (stream(), any::<u32>(), any::<u64>(), reason())
        .prop_map(|(stream, epoch, seq, reason)| RejectNotice { stream, epoch, seq, reason });
    let echo = (0..u64::MAX, any::<u32>(), any::<u32>()).prop_map(|(peer_us, held_us, peer_epoch)| Echo {
        peer_us,
        held_us,
        peer_epoch,
    });
    let sync = (any::<u64>(), prop::option::of(echo)).prop_map(|(now_us, echo)| SyncBlock { now_us, echo });
    (
        (any::<u16>(), any::<u16>(), any::<u32>(), any::<u64>(), any::<[u8; SALT_LEN]>()),
        (any::<u32>(), any::<bool>(), prop::option::of(sync)),
        prop::collection::vec(ack, 0..=MAX_ACKS),
        prop::collection::vec(notice, 0..=MAX_NOTICES),
    )
        .prop_map(|((source, dest, epoch, serial, salt), (floor_epoch, echo_request, sync), acks, notices)| {
            ControlHeader {
                key_id: KeyId(1),
                source: VehicleId(source),
                dest: VehicleId(dest),
                epoch,
                serial,
                salt,
                floor_epoch,
                echo_request,
                sync,
                acks,
                notices,
            }
        })
}

/// Byte-level damage: flips, overwrites, truncation, extension.
#[derive(Debug, Clone)]
enum Damage {
    Flip(usize, u8),
    Set(usize, u8),
    Truncate(usize),
    Extend(Vec<u8>),
}

fn damage() -> impl Strategy<Value = Vec<Damage>> {
    let one = prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(i, b)| Damage::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Set(i, b)),
        any::<usize>().prop_map(Damage::Truncate),
        prop::collection::vec(any::<u8>(), 1..40).prop_map(Damage::Extend),
    ];
    prop::collection::vec(one, 1..4)
}

fn apply(mut bytes: Vec<u8>, damage: &[Damage]) -> Vec<u8> {
    for d in damage {
        let n = bytes.len().max(1);
        match d {
            Damage::Flip(i, b) => {
                if let Some(x) = bytes.get_mut(i % n) {
                    *x ^= b;
                }
            }
            Damage::Set(i, b) => {
                if let Some(x) = bytes.get_mut(i % n) {
                    *x = *b;
                }
            }
            Damage::Truncate(i) => bytes.truncate(i % n),
            Damage::Extend(tail) => bytes.extend_from_slice(tail),
        }
    }
    bytes
}

fn opens(bytes: &[u8]) -> bool {
    let ring = fleet_keyring();
    match parse(bytes) {
        Ok(Frame::Data(d)) => open_data(&ring, &d).is_ok(),
        Ok(Frame::Control(c)) => open_control(&ring, &c).is_ok(),
        Err(_) => false,
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2_000,
        rng_seed: prop::test_runner::RngSeed::Fixed(0x61_6c_69_6e_6b),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_bytes_never_panic_the_parser(bytes in prop::collection::vec(any::<u8>(), 0..1_300)) {
        let _ = parse(&bytes);
    }

    #[test]
    fn data_headers_round_trip_and_any_damage_fails_to_open(
        header in data_header(),
        plaintext in prop::collection::vec(any::<u8>(), 0..200),
        damage in damage(),
    ) {
        let ring = fleet_keyring();
        let sealed = seal_data(&ring, &header, &plaintext).unwrap();
        let Ok(Frame::Data(d)) = parse(&sealed) else { panic!("not a data frame") };
        prop_assert_eq!(d.header, header);
        prop_assert_eq!(open_data(&ring, &d).unwrap(), plaintext);
        let damaged = apply(sealed.clone(), &damage);
        prop_assert!(damaged == sealed || !opens(&damaged));
    }

    #[test]
    fn control_headers_round_trip_and_any_damage_fails_to_open(header in control_header(), damage in damage()) {
        let ring = fleet_keyring();
        let sealed = seal_control(&ring, &header);
        let Ok(Frame::Control(c)) = parse(&sealed) else { panic!("not a control frame") };
        prop_assert_eq!(&c.header, &header);
        prop_assert!(open_control(&ring, &c).is_ok());
        let damaged = apply(sealed.clone(), &damage);
        prop_assert!(damaged == sealed || !opens(&damaged));
    }

    #[test]
    fn an_endpoint_fed_arbitrary_or_damaged_bytes_delivers_nothing_and_counts_each(
        junk in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..300), 1..20),
        damage in damage(),
    ) {
        let ring = fleet_keyring();
        let fleet = [VehicleId(1), VehicleId(3)];
        let mut receiver = endpoint(VehicleId(3), 1, &fleet, &ring, Restored::default(), 0);
        let mut composer = Composer::new(VehicleId(1), 1, ring, 1_000_000);
        let genuine = composer.compose(VehicleId(3), &messages::victim(VehicleId(1), 1), 0, [3; SALT_LEN]).unwrap();
        let damaged = apply(genuine.frame.to_vec(), &damage);
        let mut frames = junk;
        if damaged != genuine.frame.to_vec() {
            frames.push(damaged);
        }
        for bytes in &frames {
            let outputs = receiver.handle(1_000, Input::Received(bytes));
            prop_assert!(!outputs.iter().any(|o| matches!(o, Output::Deliver(_))));
        }
        prop_assert_eq!(receiver.counters().rejected.total(), frames.len() as u64);
    }
}

/// The per-detection cost the link is held to (≤ 200 bytes with its share of an
/// acknowledgement), measured here on a typical detection acknowledged alone.
#[test]
fn a_victim_detection_and_its_own_acknowledgement_fit_in_200_bytes() {
    let ring = fleet_keyring();
    let mut composer = Composer::new(VehicleId(1), 1, ring.clone(), 1_000_000);
    let data = composer.compose(VehicleId(3), &messages::victim(VehicleId(1), 12_345), 0, [0; SALT_LEN]).unwrap();
    let ack = ControlHeader {
        key_id: KeyId(1),
        source: VehicleId(3),
        dest: VehicleId(1),
        epoch: 1,
        serial: 1,
        salt: [0; SALT_LEN],
        floor_epoch: 1,
        echo_request: false,
        sync: None,
        acks: vec![Ack { stream: Stream::Victims, epoch: 1, cumulative: 1, selective: 0 }],
        notices: vec![],
    };
    let ack = seal_control(&ring, &ack);
    eprintln!("victim detection: data frame {} bytes, acknowledgement {} bytes", data.frame.len(), ack.len());
    assert!(data.frame.len() + ack.len() <= 200, "{} + {}", data.frame.len(), ack.len());
}

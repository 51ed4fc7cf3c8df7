#![no_main]
//! Link frames from the network: the parser never panics, and an endpoint fed the bytes
//! (as they are, and with a valid prefix addressed to it from a known peer, so that they
//! reach the authentication and the stream logic) refuses or takes them without panicking
//! and delivers nothing it cannot authenticate.

use glide_link::{DeliveryConfig, Endpoint, EndpointSetup, FleetKey, Input, KeyId, Keyring, Output, Restored};
use glide_messages::VehicleId;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = glide_link::parse(data);
    let keyring = Keyring::new(KeyId(1), &FleetKey::from_bytes([0x42; 32]));
    let setup = EndpointSetup {
        vehicle: VehicleId(1),
        epoch: 1,
        peers: vec![VehicleId(1), VehicleId(2)],
        config: DeliveryConfig::default(),
        salt: [0; 16],
    };
    let mut endpoint = Endpoint::new(setup, keyring, Restored::default(), 0);
    let mut framed = data.to_vec();
    if framed.len() >= 11 {
        framed[0] = 1;
        framed[3..5].copy_from_slice(&2u16.to_le_bytes());
        framed[5..7].copy_from_slice(&1u16.to_le_bytes());
    }
    for (i, bytes) in [data, &framed[..]].into_iter().enumerate() {
        let outputs = endpoint.handle(1_000 * i as u64, Input::Received(bytes));
        assert!(!outputs.iter().any(|o| matches!(o, Output::Deliver(_))), "a forged frame was delivered");
    }
});

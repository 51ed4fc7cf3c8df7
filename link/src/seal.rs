//! End-to-end authentication: XChaCha20-Poly1305 over every link frame.
//!
//! A data frame's message is encrypted and authenticated with the frame's header as
//! associated data, so no header field (source, destination, stream, sequence, lifetime)
//! can be changed without the tag failing. A control frame is authenticated only: its
//! whole body is associated data and the plaintext is empty.
//!
//! The 24-byte nonce is made of the frame's identity and its salt:
//!
//! ```text
//! nonce[0..16]  = salt XOR (frame type, key id, source, destination, epoch, stream, 0…)
//! nonce[16..24] = sequence number (data) or serial (control), little-endian
//! ```
//!
//! Identities are unique within a boot epoch, and the 128-bit random salt keeps nonces
//! apart where an identity repeats (a wiped outbox restarting its epochs, two vehicles
//! configured with one id). A data frame is sealed once, when it is queued, and stored
//! sealed: a resend is the same bytes, never a second plaintext under one nonce.

use chacha20poly1305::aead::AeadInOut;
use chacha20poly1305::{Tag, XNonce};

use crate::frame::{ControlFrame, ControlHeader, DataFrame, DataHeader, Prefix, MAX_PLAINTEXT_LEN, SALT_LEN, TAG_LEN};
use crate::key::{KeyId, Keyring};

/// Why a frame could not be sealed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SealError {
    /// The message frame is longer than a data frame carries.
    #[error("message of {0} bytes exceeds the {MAX_PLAINTEXT_LEN}-byte limit of a data frame")]
    TooLong(usize),
    /// The cipher refused (it does not for frames within the limits).
    #[error("the cipher refused to seal the frame")]
    Cipher,
}

/// Why a frame did not open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum OpenError {
    /// The frame names a key this keyring does not hold.
    #[error("frame sealed with {0}, which this vehicle does not accept")]
    UnknownKey(KeyId),
    /// The tag does not verify: a forged or tampered frame.
    #[error("frame does not authenticate")]
    Unauthenticated,
}

fn nonce(prefix: &Prefix, stream_code: u8, counter: u64, salt: &[u8; SALT_LEN]) -> XNonce {
    let mut id = [0u8; SALT_LEN];
    id[0] = prefix.frame_type as u8;
    id[1] = prefix.key_id.0;
    id[2..4].copy_from_slice(&prefix.source.0.to_le_bytes());
    id[4..6].copy_from_slice(&prefix.dest.0.to_le_bytes());
    id[6..10].copy_from_slice(&prefix.epoch.to_le_bytes());
    id[10] = stream_code;
    let mut n = [0u8; 24];
    for i in 0..SALT_LEN {
        n[i] = salt[i] ^ id[i];
    }
    n[SALT_LEN..].copy_from_slice(&counter.to_le_bytes());
    XNonce::from(n)
}

/// Seal one message frame (`plaintext`, as `glide_messages::encode_frame` made it) into a
/// data frame under the keyring's sealing key; `header.key_id` is set to that key's id.
pub fn seal_data(keyring: &Keyring, header: &DataHeader, plaintext: &[u8]) -> Result<Vec<u8>, SealError> {
    if plaintext.len() > MAX_PLAINTEXT_LEN {
        return Err(SealError::TooLong(plaintext.len()));
    }
    let header = DataHeader { key_id: keyring.sealing_id(), ..*header };
    let mut out = Vec::with_capacity(64 + plaintext.len());
    header.write(&mut out);
    let aad_len = out.len();
    out.extend_from_slice(plaintext);
    let n = nonce(&header.prefix(), header.stream.code(), header.seq, &header.salt);
    let (aad, body) = out.split_at_mut(aad_len);
    let tag = keyring.sealing_cipher().encrypt_inout_detached(&n, aad, body.into()).map_err(|_| SealError::Cipher)?;
    out.extend_from_slice(&tag);
    Ok(out)
}

/// Authenticate and decrypt a parsed data frame; returns the message frame.
pub fn open_data(keyring: &Keyring, frame: &DataFrame<'_>) -> Result<Vec<u8>, OpenError> {
    let h = &frame.header;
    let cipher = keyring.cipher(h.key_id).ok_or(OpenError::UnknownKey(h.key_id))?;
    let n = nonce(&h.prefix(), h.stream.code(), h.seq, &h.salt);
    let mut body = frame.ciphertext.to_vec();
    let tag = Tag::from(frame.tag);
    cipher
        .decrypt_inout_detached(&n, frame.aad, body.as_mut_slice().into(), &tag)
        .map_err(|_| OpenError::Unauthenticated)?;
    Ok(body)
}

/// Seal a control frame under the keyring's sealing key; `header.key_id` is set to that
/// key's id.
pub fn seal_control(keyring: &Keyring, header: &ControlHeader) -> Vec<u8> {
    let header = ControlHeader { key_id: keyring.sealing_id(), ..header.clone() };
    let mut out = Vec::with_capacity(128);
    header.write(&mut out);
    let n = nonce(&header.prefix(), 0, header.serial, &header.salt);
    // An empty plaintext under associated data of at most a kilobyte: the cipher's only
    // failure (a message too long) cannot happen, and an all-zero tag would merely be
    // rejected by the peer.
    let tag = keyring.sealing_cipher().encrypt_inout_detached(&n, &out, (&mut [][..]).into()).unwrap_or_default();
    out.extend_from_slice(&tag);
    out
}

/// Authenticate a parsed control frame.
pub fn open_control(keyring: &Keyring, frame: &ControlFrame<'_>) -> Result<(), OpenError> {
    let h = &frame.header;
    let cipher = keyring.cipher(h.key_id).ok_or(OpenError::UnknownKey(h.key_id))?;
    let n = nonce(&h.prefix(), 0, h.serial, &h.salt);
    let tag = Tag::from(frame.tag);
    cipher.decrypt_inout_detached(&n, frame.aad, (&mut [][..]).into(), &tag).map_err(|_| OpenError::Unauthenticated)
}

/// Bytes a data frame adds around its message frame (header, salt, tag), without the
/// expiry block.
pub const DATA_OVERHEAD: usize = crate::frame::DATA_HEADER_LEN + TAG_LEN;

#[cfg(test)]
mod tests {
    use glide_messages::VehicleId;

    use super::*;
    use crate::frame::{parse, Frame, SyncBlock};
    use crate::key::FleetKey;
    use crate::stream::Stream;

    fn ring(byte: u8, id: u8) -> Keyring {
        Keyring::new(KeyId(id), &FleetKey::from_bytes([byte; 32]))
    }

    fn header() -> DataHeader {
        DataHeader {
            key_id: KeyId(0),
            source: VehicleId(1),
            dest: VehicleId(2),
            epoch: 7,
            stream: Stream::Victims,
            seq: 42,
            salt: [9; SALT_LEN],
            expiry: None,
        }
    }

    fn open_bytes(ring: &Keyring, bytes: &[u8]) -> Result<Vec<u8>, OpenError> {
        match parse(bytes) {
            Ok(Frame::Data(d)) => open_data(ring, &d),
            other => panic!("not a data frame: {other:?}"),
        }
    }

    #[test]
    fn a_sealed_message_opens_with_the_same_key_and_hides_its_plaintext() {
        let ring = ring(5, 1);
        let sealed = seal_data(&ring, &header(), b"victim at the gate").unwrap();
        assert!(!sealed.windows(6).any(|w| w == b"victim"));
        assert_eq!(sealed.len(), DATA_OVERHEAD + 18);
        assert_eq!(open_bytes(&ring, &sealed).unwrap(), b"victim at the gate");
    }

    #[test]
    fn every_flipped_bit_fails_to_open() {
        let ring = ring(5, 1);
        let sealed = seal_data(&ring, &header(), b"payload").unwrap();
        for i in 0..sealed.len() {
            for bit in 0..8 {
                let mut bytes = sealed.clone();
                bytes[i] ^= 1 << bit;
                match parse(&bytes) {
                    Ok(Frame::Data(d)) => assert!(open_data(&ring, &d).is_err(), "byte {i} bit {bit} opened"),
                    Ok(Frame::Control(_)) | Err(_) => {}
                }
            }
        }
    }

    #[test]
    fn another_key_under_the_same_id_is_a_forgery() {
        let sealed = seal_data(&ring(5, 1), &header(), b"payload").unwrap();
        assert_eq!(open_bytes(&ring(6, 1), &sealed), Err(OpenError::Unauthenticated));
        assert_eq!(open_bytes(&ring(5, 2), &sealed), Err(OpenError::UnknownKey(KeyId(1))));
    }

    #[test]
    fn during_a_rotation_both_keys_open() {
        let old = ring(5, 1);
        let new = ring(6, 2);
        let both = Keyring::new(KeyId(2), &FleetKey::from_bytes([6; 32]))
            .with_previous(KeyId(1), &FleetKey::from_bytes([5; 32]));
        let by_old = seal_data(&old, &header(), b"a").unwrap();
        let by_new = seal_data(&new, &header(), b"b").unwrap();
        assert_eq!(open_bytes(&both, &by_old).unwrap(), b"a");
        assert_eq!(open_bytes(&both, &by_new).unwrap(), b"b");
        assert_eq!(open_bytes(&new, &by_old), Err(OpenError::UnknownKey(KeyId(1))));
    }

    #[test]
    fn control_frames_authenticate_and_resist_tampering() {
        let ring = ring(5, 1);
        let header = ControlHeader {
            key_id: KeyId(0),
            source: VehicleId(2),
            dest: VehicleId(1),
            epoch: 3,
            serial: 11,
            salt: [4; SALT_LEN],
            floor_epoch: 2,
            echo_request: true,
            sync: Some(SyncBlock { now_us: 1_000, echo: None }),
            acks: vec![],
            notices: vec![],
        };
        let sealed = seal_control(&ring, &header);
        let Ok(Frame::Control(c)) = parse(&sealed) else { panic!("not a control frame") };
        assert_eq!(open_control(&ring, &c), Ok(()));
        let mut tampered = sealed.clone();
        tampered[35] ^= 1; // the floor epoch
        let Ok(Frame::Control(c)) = parse(&tampered) else { panic!("not a control frame") };
        assert_eq!(open_control(&ring, &c), Err(OpenError::Unauthenticated));
    }
}

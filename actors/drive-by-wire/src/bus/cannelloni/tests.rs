//! The cannelloni codec: a hand-written datagram, round trips, skipped frames, every error.

use proptest::prelude::*;

use super::*;

fn frame(id: u16, data: &[u8]) -> PacmodFrame {
    PacmodFrame::new(id, data).expect("11-bit id, at most 8 bytes")
}

fn datagram(count: u16, frames: &[&[u8]]) -> Vec<u8> {
    let mut out = vec![2, 0, 7];
    out.extend_from_slice(&count.to_be_bytes());
    for f in frames {
        out.extend_from_slice(f);
    }
    out
}

#[test]
fn a_datagram_written_from_the_spec_decodes() {
    // Byte by byte from doc/udp_format.md: version 2, DATA, seq 0x2A, two frames.
    let bytes = [
        0x02, 0x00, 0x2A, 0x00, 0x02, // header
        0x00, 0x00, 0x01, 0x00, 0x03, 0x01, 0x00, 0xFA, // 0x100, 3 bytes 01 00 FA
        0x00, 0x00, 0x07, 0xFF, 0x00, // 0x7FF, no data
    ];
    let d = decode(&bytes).expect("valid datagram");
    assert_eq!(d.seq, 0x2A);
    assert_eq!(d.frames, vec![frame(0x100, &[0x01, 0x00, 0xFA]), frame(0x7FF, &[])]);
    assert_eq!(d.skipped, 0);
}

#[test]
fn encode_writes_the_spec_layout() {
    let mut out = Vec::new();
    assert_eq!(encode(0xFF, &[frame(0x12F, &[0xAB, 0xCD])], &mut out), 1);
    assert_eq!(out, [0x02, 0x00, 0xFF, 0x00, 0x01, 0x00, 0x00, 0x01, 0x2F, 0x02, 0xAB, 0xCD]);
    // `out` is replaced, not appended to.
    assert_eq!(encode(1, &[], &mut out), 0);
    assert_eq!(out, [0x02, 0x00, 0x01, 0x00, 0x00]);
    assert_eq!(decode(&out).expect("empty datagram").frames, vec![]);
}

#[test]
fn a_full_datagram_fits_the_mtu_and_the_rest_is_left_for_the_next() {
    let frames = vec![frame(0x7FF, &[0xFF; 8]); 300];
    let mut out = Vec::new();
    let n = encode(0, &frames, &mut out);
    assert_eq!(n, MAX_FRAMES_PER_DATAGRAM);
    assert!(out.len() <= MAX_DATAGRAM_LEN, "{} bytes", out.len());
    // One more 8-byte frame would not have fitted.
    assert!(out.len() + 13 > MAX_DATAGRAM_LEN);
    assert_eq!(decode(&out).expect("full datagram").frames, frames[..n]);
}

#[test]
fn frames_not_pacmods_are_skipped_and_the_ones_around_them_kept() {
    let ext: &[u8] = &[0x98, 0xFE, 0xF1, 0x00, 0x02, 0x11, 0x22]; // EFF 0x18FEF100
    let rtr: &[u8] = &[0x40, 0x00, 0x01, 0x23, 0x08]; // RTR, dlc 8, no data bytes
    let err: &[u8] = &[0x20, 0x00, 0x00, 0x40, 0x08, 0, 0, 0, 0, 0, 0, 0, 0]; // error frame
    let fd: &[u8] = &[0x00, 0x00, 0x01, 0x00, 0x80 | 12, 0x01, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12];
    let high_bits: &[u8] = &[0x00, 0x01, 0x01, 0x00, 0x00]; // 11-bit frame with stray id bits
    let a: &[u8] = &[0x00, 0x00, 0x04, 0x00, 0x01, 0x05];
    let b: &[u8] = &[0x00, 0x00, 0x02, 0x00, 0x00];
    let bytes = datagram(7, &[ext, a, rtr, err, fd, high_bits, b]);
    let d = decode(&bytes).expect("valid datagram");
    assert_eq!(d.frames, vec![frame(0x400, &[0x05]), frame(0x200, &[])]);
    assert_eq!(d.skipped, 5);
}

#[test]
fn every_malformed_datagram_has_its_error() {
    use CannelloniError::*;
    assert_eq!(decode(&[]), Err(TooShort(0)));
    assert_eq!(decode(&[2, 0, 0, 0]), Err(TooShort(4)));
    assert_eq!(decode(&[1, 0, 0, 0, 0]), Err(WrongVersion(1)));
    assert_eq!(decode(&[2, 1, 0, 0, 0]), Err(UnknownOpCode(1)));
    assert_eq!(decode(&[2, 2, 0, 0, 0]), Err(UnknownOpCode(2)));
    assert_eq!(decode(&[2, 9, 0, 0, 0]), Err(UnknownOpCode(9)));
    let ok: &[u8] = &[0, 0, 1, 0, 1, 0xAA];
    // Second frame: header cut short, data cut short, FD flags byte missing.
    let cut = TruncatedFrame { index: 1, count: 2 };
    assert_eq!(decode(&datagram(2, &[ok, &[0, 0, 1]])), Err(cut));
    assert_eq!(decode(&datagram(2, &[ok, &[0, 0, 1, 0, 4, 1, 2, 3]])), Err(cut));
    assert_eq!(decode(&datagram(2, &[ok, &[0, 0, 1, 0, 0x80]])), Err(cut));
    assert_eq!(decode(&datagram(2, &[ok])), Err(cut));
    assert_eq!(
        decode(&datagram(1, &[&[0, 0, 1, 0, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0]])),
        Err(ClassicalTooLong { index: 0, len: 9 })
    );
    let mut fd = vec![0, 0, 1, 0, 0x80 | 65, 0];
    fd.extend_from_slice(&[0; 65]);
    assert_eq!(decode(&datagram(1, &[&fd])), Err(FdTooLong { index: 0, len: 65 }));
    assert_eq!(decode(&datagram(1, &[ok, &[0xEE, 0xEE]])), Err(TrailingBytes { count: 1, extra: 2 }));
    assert_eq!(decode(&datagram(0, &[&[0]])), Err(TrailingBytes { count: 0, extra: 1 }));
    // A classical RTR frame longer than 8 is refused like any classical frame.
    assert_eq!(decode(&datagram(1, &[&[0x40, 0, 1, 0, 9]])), Err(ClassicalTooLong { index: 0, len: 9 }));
}

fn arb_frame() -> impl Strategy<Value = PacmodFrame> {
    (0u16..=0x7FF, proptest::collection::vec(any::<u8>(), 0..=8)).prop_map(|(id, data)| frame(id, &data))
}

proptest! {
    #[test]
    fn frames_round_trip(seq in any::<u8>(), frames in proptest::collection::vec(arb_frame(), 0..300)) {
        let mut out = Vec::new();
        let mut rest = &frames[..];
        let mut decoded = Vec::new();
        while !rest.is_empty() {
            let n = encode(seq, rest, &mut out);
            prop_assert!(n > 0 && out.len() <= MAX_DATAGRAM_LEN);
            let d = decode(&out).expect("our own datagram");
            prop_assert_eq!(d.seq, seq);
            prop_assert_eq!(d.skipped, 0);
            decoded.extend(d.frames);
            rest = &rest[n..];
        }
        prop_assert_eq!(decoded, frames);
    }

    #[test]
    fn decode_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode(&bytes);
    }

    #[test]
    fn decode_never_panics_on_a_valid_header(count in any::<u16>(), body in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut bytes = vec![VERSION, OP_DATA, 0];
        bytes.extend_from_slice(&count.to_be_bytes());
        bytes.extend_from_slice(&body);
        if let Ok(d) = decode(&bytes) {
            prop_assert_eq!(d.frames.len() + d.skipped, usize::from(count));
        }
    }
}

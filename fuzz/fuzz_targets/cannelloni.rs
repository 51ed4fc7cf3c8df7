#![no_main]
//! Cannelloni datagrams (CAN over UDP, from the network): decoding never panics, and what
//! decodes re-encodes to datagrams that decode to the same PACMOD frames.

use glide_drive_by_wire::bus::cannelloni;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(decoded) = cannelloni::decode(data) else { return };
    let mut out = Vec::new();
    let mut rest = &decoded.frames[..];
    let mut again = Vec::new();
    loop {
        let n = cannelloni::encode(decoded.seq, rest, &mut out);
        assert!(out.len() <= cannelloni::MAX_DATAGRAM_LEN);
        let d = cannelloni::decode(&out).expect("our own datagram decodes");
        assert_eq!((d.seq, d.skipped), (decoded.seq, 0));
        again.extend(d.frames);
        rest = &rest[n..];
        if rest.is_empty() {
            break;
        }
    }
    assert_eq!(again, decoded.frames);
});

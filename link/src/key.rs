//! Fleet keys: the shared secret every vehicle of a fleet seals and opens frames with.

use chacha20poly1305::{Key, KeyInit, XChaCha20Poly1305};

/// Bytes of a fleet key.
pub const KEY_LEN: usize = 32;

/// Which fleet key sealed a frame (the third byte of every frame), so that two keys can be
/// accepted while a fleet rotates from one to the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KeyId(pub u8);

impl std::fmt::Display for KeyId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "key-{}", self.0)
    }
}

/// A 32-byte fleet key. Its `Debug` shows no key material.
#[derive(Clone, PartialEq, Eq)]
pub struct FleetKey([u8; KEY_LEN]);

impl FleetKey {
    /// A key from its bytes.
    pub fn from_bytes(bytes: [u8; KEY_LEN]) -> FleetKey {
        FleetKey(bytes)
    }

    /// The key's bytes, for writing a key file.
    pub(crate) fn expose(&self) -> &[u8; KEY_LEN] {
        &self.0
    }

    fn cipher(&self) -> XChaCha20Poly1305 {
        XChaCha20Poly1305::new(&Key::from(self.0))
    }
}

impl std::fmt::Debug for FleetKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FleetKey(<redacted>)")
    }
}

/// The keys a vehicle holds: the one it seals with and, during a rotation, one more it
/// accepts. Its `Debug` shows the key ids only.
#[derive(Clone)]
pub struct Keyring {
    sealing: (KeyId, XChaCha20Poly1305),
    previous: Option<(KeyId, XChaCha20Poly1305)>,
}

impl Keyring {
    /// A keyring that seals and opens with `key` alone.
    pub fn new(id: KeyId, key: &FleetKey) -> Keyring {
        Keyring { sealing: (id, key.cipher()), previous: None }
    }

    /// Also accept frames sealed with `key` under `id` (the key being rotated out). An id
    /// equal to the sealing key's is ignored: the sealing key wins.
    pub fn with_previous(mut self, id: KeyId, key: &FleetKey) -> Keyring {
        if id != self.sealing.0 {
            self.previous = Some((id, key.cipher()));
        }
        self
    }

    /// Stop accepting the previous key (the rotation's overlap is over).
    pub fn retire_previous(&mut self) {
        self.previous = None;
    }

    /// The id of the key this vehicle seals with.
    pub fn sealing_id(&self) -> KeyId {
        self.sealing.0
    }

    /// The ids this vehicle accepts.
    pub fn accepted_ids(&self) -> impl Iterator<Item = KeyId> + '_ {
        std::iter::once(self.sealing.0).chain(self.previous.as_ref().map(|(id, _)| *id))
    }

    pub(crate) fn sealing_cipher(&self) -> &XChaCha20Poly1305 {
        &self.sealing.1
    }

    pub(crate) fn cipher(&self, id: KeyId) -> Option<&XChaCha20Poly1305> {
        if id == self.sealing.0 {
            return Some(&self.sealing.1);
        }
        self.previous.as_ref().filter(|(pid, _)| *pid == id).map(|(_, c)| c)
    }
}

impl std::fmt::Debug for Keyring {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Keyring")
            .field("sealing", &self.sealing.0)
            .field("previous", &self.previous.as_ref().map(|(id, _)| *id))
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn debug_output_carries_no_key_material() {
        let key = FleetKey::from_bytes([0xAB; KEY_LEN]);
        let ring = Keyring::new(KeyId(3), &key).with_previous(KeyId(2), &FleetKey::from_bytes([0xCD; KEY_LEN]));
        let text = format!("{key:?} {ring:?}");
        assert!(!text.to_lowercase().contains("abab") && !text.contains("171"), "{text}");
        assert!(text.contains("redacted"));
        assert_eq!(ring.accepted_ids().collect::<Vec<_>>(), vec![KeyId(3), KeyId(2)]);
    }

    #[test]
    fn the_previous_key_is_accepted_until_retired() {
        let mut ring = Keyring::new(KeyId(1), &FleetKey::from_bytes([1; KEY_LEN]))
            .with_previous(KeyId(0), &FleetKey::from_bytes([0; KEY_LEN]));
        assert!(ring.cipher(KeyId(0)).is_some());
        assert!(ring.cipher(KeyId(1)).is_some());
        assert!(ring.cipher(KeyId(2)).is_none());
        ring.retire_previous();
        assert!(ring.cipher(KeyId(0)).is_none());
    }
}

//! The fleet key file: 64 hexadecimal digits (the 32-byte key) and an optional newline,
//! readable by its owner alone.
//!
//! Hex rather than raw bytes so that a key can be checked by eye, compared between
//! vehicles and pasted into a provisioning tool without an encoder. [`load_key_file`]
//! refuses a file that its group or others may access in any way (mode `& 0o077 != 0`),
//! naming the path and the mode; [`keygen`] writes a new key with mode 600 and never
//! overwrites a file.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::key::{FleetKey, KEY_LEN};

/// Why a key file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum KeyFileError {
    /// The file could not be opened, read or written.
    #[error("key file {}: {source}", path.display())]
    Io {
        /// The key file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file's group or others have access to it.
    #[error(
        "key file {} has mode {mode:03o}: group and others must have no access (chmod 600 {})",
        path.display(),
        path.display()
    )]
    TooOpen {
        /// The key file.
        path: PathBuf,
        /// Its permission bits.
        mode: u32,
    },
    /// The content is not 64 hexadecimal digits.
    #[error("key file {}: {reason}", path.display())]
    Format {
        /// The key file.
        path: PathBuf,
        /// What is wrong with it (never the content).
        reason: &'static str,
    },
    /// `keygen` found a file already there.
    #[error("key file {} already exists; remove it first to replace the key", path.display())]
    Exists {
        /// The key file.
        path: PathBuf,
    },
    /// The system's random source failed.
    #[error("no random bytes for a new key: {0}")]
    Random(String),
}

/// Read a fleet key, refusing a file that group or others can access.
pub fn load_key_file(path: &Path) -> Result<FleetKey, KeyFileError> {
    let io = |source| KeyFileError::Io { path: path.to_path_buf(), source };
    let meta = std::fs::metadata(path).map_err(io)?;
    check_mode(path, &meta)?;
    let text = std::fs::read(path).map_err(io)?;
    parse_key(path, &text)
}

#[cfg(unix)]
fn check_mode(path: &Path, meta: &std::fs::Metadata) -> Result<(), KeyFileError> {
    use std::os::unix::fs::PermissionsExt;
    let mode = meta.permissions().mode() & 0o777;
    if mode & 0o077 != 0 {
        return Err(KeyFileError::TooOpen { path: path.to_path_buf(), mode });
    }
    Ok(())
}

#[cfg(not(unix))]
fn check_mode(_path: &Path, _meta: &std::fs::Metadata) -> Result<(), KeyFileError> {
    Ok(())
}

fn parse_key(path: &Path, text: &[u8]) -> Result<FleetKey, KeyFileError> {
    let format = |reason| KeyFileError::Format { path: path.to_path_buf(), reason };
    let digits = text.strip_suffix(b"\n").unwrap_or(text);
    let digits = digits.strip_suffix(b"\r").unwrap_or(digits);
    if digits.len() != 2 * KEY_LEN {
        return Err(format("expected 64 hexadecimal digits and an optional newline"));
    }
    let mut key = [0u8; KEY_LEN];
    for (byte, pair) in key.iter_mut().zip(digits.chunks_exact(2)) {
        let (Some(hi), Some(lo)) = (hex_value(pair[0]), hex_value(pair[1])) else {
            return Err(format("a character is not a hexadecimal digit"));
        };
        *byte = hi << 4 | lo;
    }
    Ok(FleetKey::from_bytes(key))
}

fn hex_value(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

/// Write a new random fleet key to `path` with mode 600. Refuses to overwrite a file.
pub fn keygen(path: &Path) -> Result<FleetKey, KeyFileError> {
    let mut bytes = [0u8; KEY_LEN];
    getrandom::fill(&mut bytes).map_err(|e| KeyFileError::Random(e.to_string()))?;
    let key = FleetKey::from_bytes(bytes);
    write_key_file(path, &key)?;
    Ok(key)
}

/// Write `key` to a new file at `path` with mode 600. Refuses to overwrite a file.
pub fn write_key_file(path: &Path, key: &FleetKey) -> Result<(), KeyFileError> {
    let mut options = OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o600);
    }
    let mut file = options.open(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::AlreadyExists => KeyFileError::Exists { path: path.to_path_buf() },
        _ => KeyFileError::Io { path: path.to_path_buf(), source },
    })?;
    let mut text = String::with_capacity(2 * KEY_LEN + 1);
    for byte in key.expose() {
        text.push(char::from(b"0123456789abcdef"[usize::from(byte >> 4)]));
        text.push(char::from(b"0123456789abcdef"[usize::from(byte & 0xF)]));
    }
    text.push('\n');
    file.write_all(text.as_bytes())
        .and_then(|()| file.sync_all())
        .map_err(|source| KeyFileError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keygen_writes_mode_600_and_the_key_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fleet.key");
        let key = keygen(&path).unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o600);
        }
        assert_eq!(load_key_file(&path).unwrap(), key);
        assert_eq!(std::fs::read(&path).unwrap().len(), 65);
        assert!(matches!(keygen(&path), Err(KeyFileError::Exists { .. })));
    }

    #[cfg(unix)]
    #[test]
    fn a_group_or_world_readable_file_is_refused_with_its_path_and_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fleet.key");
        keygen(&path).unwrap();
        for mode in [0o640, 0o604, 0o660, 0o644] {
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).unwrap();
            let err = load_key_file(&path).unwrap_err();
            assert!(matches!(err, KeyFileError::TooOpen { mode: m, .. } if m == mode), "{err}");
            let text = err.to_string();
            assert!(text.contains(&path.display().to_string()) && text.contains(&format!("{mode:03o}")), "{text}");
        }
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o400)).unwrap();
        assert!(load_key_file(&path).is_ok());
    }

    #[test]
    fn content_that_is_not_64_hex_digits_is_refused_without_echoing_it() {
        let path = Path::new("fleet.key");
        let good = "00112233445566778899aabbccddeeff00112233445566778899AABBCCDDEEFF";
        assert!(parse_key(path, good.as_bytes()).is_ok());
        assert!(parse_key(path, format!("{good}\r\n").as_bytes()).is_ok());
        for bad in [&good[..62], &format!("{good}00"), &format!("{}zz", &good[..62]), &format!("{good}\n\n")] {
            let err = parse_key(path, bad.as_bytes()).unwrap_err();
            assert!(matches!(err, KeyFileError::Format { .. }));
            assert!(!err.to_string().contains("0011"), "{err}");
        }
    }
}

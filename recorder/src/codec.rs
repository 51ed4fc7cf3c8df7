//! The core-input encoding: postcard of the serde-serialised Rust value.
//!
//! Why postcard rather than JSON: replay compares a core's outputs with the recorded ones
//! bit for bit, so the encoding must carry every `f64` exactly (NaN and infinities included,
//! which JSON cannot) and cost little on the vehicle: a planning window is 90 000 cell
//! bytes, which postcard writes as 90 000 bytes and JSON as an array of numbers several
//! times larger. Postcard is not self-describing; the schema record names the Rust type and
//! the file's `glide.build` metadata the binary that wrote it, and replay decodes with the
//! same types. Views, which people read, are JSON.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::channel::Schema;
use crate::error::CodecError;

/// The MCAP message encoding of core-input channels.
pub const MESSAGE_ENCODING: &str = "postcard";

/// The MCAP schema encoding of core-input channels: the schema data names the Rust type.
pub const SCHEMA_ENCODING: &str = "rust-serde";

/// The schema record of a core-input channel carrying `type_name`.
pub fn schema(type_name: &str) -> Schema {
    Schema {
        name: type_name.to_owned(),
        encoding: SCHEMA_ENCODING.to_owned(),
        data: format!("{type_name}, serde via postcard 1, glide {}", crate::build::VERSION).into_bytes(),
    }
}

/// `value` as a core-input message.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, CodecError> {
    Ok(postcard::to_stdvec(value)?)
}

/// `value` appended to `buf` (cleared first), reusing its allocation.
pub fn encode_into<T: Serialize + ?Sized>(value: &T, buf: &mut Vec<u8>) -> Result<(), CodecError> {
    buf.clear();
    let taken = std::mem::take(buf);
    *buf = postcard::to_extend(value, taken)?;
    Ok(())
}

/// A core-input message as a value.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CodecError> {
    Ok(postcard::from_bytes(bytes)?)
}

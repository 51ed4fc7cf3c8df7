//! What binary wrote a recording.

/// The crate version of the binary (`CARGO_PKG_VERSION`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The commit it was built from (`git rev-parse` at build time), `unknown` outside a checkout.
pub const COMMIT: &str = match option_env!("GLIDE_COMMIT") {
    Some(c) => c,
    None => "unknown",
};

//! What binary wrote a recording.

/// The crate version of the binary (`CARGO_PKG_VERSION`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The commit it was built from (`git rev-parse` at build time), `unknown` outside a checkout.
pub const COMMIT: &str = match option_env!("GLIDE_COMMIT") {
    Some(c) => c,
    None => "unknown",
};

/// The target triple it was built for (`x86_64-unknown-linux-gnu`): a recording replays bit
/// for bit on its own target, and within tolerances on another (libm differs).
pub const TARGET: &str = match option_env!("GLIDE_TARGET") {
    Some(t) => t,
    None => "unknown",
};

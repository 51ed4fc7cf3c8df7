//! Shared by the link's integration tests: a seeded random source, message factories and
//! the lock-step simulation of a fleet over a lossy medium.

#![allow(dead_code, unreachable_pub)]

pub mod messages;
pub mod pair;
pub mod rng;
pub mod sim;

//! Helpers shared by the runtime's integration tests: a module of each test, not a test
//! target of its own.

#![allow(dead_code)]

pub(crate) mod shm;
pub(crate) mod supervisor;

//! Figures a reader looks at: a table as grouped bars ([`bars`]: success with its interval
//! and mean distance per cell, ours beside the paper's) and the settings' trajectories on one
//! world ([`tracks`], as the paper's figure shows them). Plain SVG text, like [`crate::svg`].

pub mod bars;
pub mod tracks;

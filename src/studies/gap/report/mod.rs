//! The gap's reports: gap.json and gap.md with their plots, and the self-test's selftest.json
//! and selftest.md. A reader gets the verdict from the first line of gap.md and the evidence
//! from its tables and three pictures.

mod gap;
#[cfg(feature = "plots")]
mod plots;
mod selftest;

pub use gap::{normalised, write_gap};
pub use selftest::write_selftest;

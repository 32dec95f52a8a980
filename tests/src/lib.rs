//! Workspace-level integration tests of gairl: checks that span the three crates and so
//! belong to none of them. The tests live in `tests/tests/`:
//!
//! - `pipeline.rs`: the trainer trains GAIRL, MixGan and OptionGan, writes model files, and
//!   the `no_std` runtime replays them bit for bit against the trainer's own outputs.
//!
//! This library is empty on purpose; it only gives the test files a package to live in.

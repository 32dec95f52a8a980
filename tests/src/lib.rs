//! Workspace-level integration tests of gairl: checks that span the three crates and so
//! belong to none of them. The tests live in `tests/tests/`:
//!
//! - `pipeline.rs`: the trainer trains (a TRPO expert from scratch, then GAIRL on its
//!   demonstrations; and GAIRL, MixGan and OptionGan on the committed expert's), writes
//!   model files, and the `no_std` runtime, reading each file in place, replays the
//!   trainer's golden records (probabilities, actions, rewards, gates, states) bit for bit.
//! - `spec_reference.rs`: `runtime/spec/reference.py`, written from `runtime/FORMAT.md`
//!   alone, reproduces gairl-core's arithmetic and every committed fixture's golden file.
//!
//! This library is empty on purpose; it only gives the test files a package to live in.

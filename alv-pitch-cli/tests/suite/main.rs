//! The integration tests of alv-pitch-cli, one binary: each module below is one
//! concept (a binary per file compiled and linked every shared generic again).

mod support;

mod analysis;
mod bad_input;
mod campaign;
mod errors;
mod hardening;
mod lanes;
mod margins;
mod presentation;
mod scenarios_and_tables;
mod study;

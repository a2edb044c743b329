//! # alv-pitch-cli
//!
//! The command-line tool of the ALV pitch autopilot study (binary
//! `alv-pitch`) and what it writes: the study library ([`alv_pitch`]) gives
//! the flights, metrics, analyses, campaigns and sweeps as values and texts;
//! this crate puts them in files and figures. Its modules:
//! - [`output`]: single-file outputs (atomic writes, `-` for standard
//!   output, a file replaced only by an output of its kind) and directories
//!   written as sets under a lock ([`output::fs`]);
//! - [`campaign`]: the campaign directory (`campaign.json`, `runs.csv`,
//!   `traces.csv`, the summary and its figures) and the verified merge of
//!   shards;
//! - [`sweep`]: the sweep directory;
//! - [`plot`]: the figures (SVG and PNG, fonts shipped with the crate).
//!
//! The arguments, their flags and the error messages' flag names are the
//! binary's (`src/cli`).
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod campaign;
pub mod output;
pub mod plot;
pub mod sweep;

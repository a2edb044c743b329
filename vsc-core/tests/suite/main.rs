//! The integration tests of vsc-core, one binary: each module below is one
//! concept (a binary per file compiled and linked every shared generic again).

#[cfg(feature = "campaign")]
mod campaign;
mod core;
mod dual;
#[cfg(feature = "faer")]
mod margins;
mod scalar;

//! The integration tests of vsc-plants, one binary: each module below is one
//! concept (a binary per file compiled and linked every shared generic again).

mod lanes;
mod plants;

//! GPU plumbing: context creation, struct mirrors, growable buffers, pass timing, readback.

pub mod budget;
pub mod buffer;
pub mod context;
pub mod readback;
pub(crate) mod scope;
pub mod target;
pub mod tiles;
pub mod timer;
pub mod types;
pub mod upload;

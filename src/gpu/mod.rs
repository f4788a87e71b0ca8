//! GPU plumbing: context creation, struct mirrors, readback.

pub mod context;
pub mod readback;
pub mod types;

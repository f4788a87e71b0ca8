//! The GPU memory a renderer holds for its frames, and the most it may hold
//! (`RenderSettings::memory_budget`). Every buffer and texture a frame grows
//! (the light, tile and list buffers, the G-buffer and HDR targets, the
//! staging rings) is charged here while it lives; a growth past the budget is
//! refused before that resource is made, as an [`Error::OutOfMemory`] naming
//! it, and the frame fails (what grew before it in the same `prepare` stays,
//! and the next frame rebinds and resends what it must). Real
//! out-of-memory is not safely reachable on a software adapter with 24 GiB,
//! so the budget is also how the tests inject allocation failures.
//!
//! Not charged: the scene's meshes and images (`load_scene`), readback
//! buffers, timestamp queries and the few fixed uniforms (kilobytes).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};

#[derive(Default)]
struct State {
    held: AtomicU64,
    /// 0: no budget.
    limit: AtomicU64,
    /// Bytes held per resource name, for [`Budget::by_resource`] (a memory figure that
    /// does not come back should say what holds it).
    by: Mutex<BTreeMap<&'static str, u64>>,
}

/// A renderer's account of its GPU memory (cheap to clone: shared).
#[derive(Clone, Default)]
pub struct Budget(Arc<State>);

/// Bytes charged to a [`Budget`] while this lives.
pub struct Charge {
    budget: Budget,
    what: &'static str,
    bytes: u64,
}

impl Drop for Charge {
    fn drop(&mut self) {
        self.budget.0.held.fetch_sub(self.bytes, Ordering::Relaxed);
        let mut by = self.budget.0.by.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(b) = by.get_mut(self.what) {
            *b -= self.bytes;
            if *b == 0 {
                by.remove(self.what);
            }
        }
    }
}

impl Budget {
    /// Bytes held now.
    pub fn held(&self) -> u64 {
        self.0.held.load(Ordering::Relaxed)
    }

    /// The most it may hold (None: no limit).
    pub fn set_limit(&self, limit: Option<u64>) {
        self.0.limit.store(limit.unwrap_or(0), Ordering::Relaxed);
    }

    /// Whether `what` may grow from `old` to `new` bytes.
    pub fn check(&self, what: &str, old: u64, new: u64) -> Result<()> {
        let limit = self.0.limit.load(Ordering::Relaxed);
        let held = self.held();
        // A remake that does not grow is always let through (a budget lowered below what is held).
        if new <= old {
            return Ok(());
        }
        if limit != 0 && held.saturating_sub(old) + new > limit {
            return Err(Error::OutOfMemory { resource: what.to_string(), bytes: new, held, budget: limit });
        }
        Ok(())
    }

    /// Charges `bytes` to `what` until the returned charge is dropped.
    pub fn charge(&self, what: &'static str, bytes: u64) -> Charge {
        self.0.held.fetch_add(bytes, Ordering::Relaxed);
        *self.0.by.lock().unwrap_or_else(|p| p.into_inner()).entry(what).or_default() += bytes;
        Charge { budget: self.clone(), what, bytes }
    }

    /// Bytes held now per resource name (they sum to [`Self::held`]).
    pub fn by_resource(&self) -> Vec<(&'static str, u64)> {
        self.0.by.lock().unwrap_or_else(|p| p.into_inner()).iter().map(|(k, v)| (*k, *v)).collect()
    }
}

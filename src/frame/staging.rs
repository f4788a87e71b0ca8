//! The light pass's writes into staging memory, the only unsafe code of the
//! frame: non-temporal stores, the fence that orders them, a prefetch hint,
//! and the `Send` wrapper that hands a chunk's slots to its thread.
//!
//! Why it is sound, in one place: every store goes through a `WriteOnly`
//! slot of exactly the record's size, obtained by splitting the mapped
//! staging range (so no two threads ever hold the same byte); nothing is read
//! back through those slots; each thread fences its streaming stores
//! ([`stream_fence`]) before it hands its chunk back, and the join that
//! follows orders them before the unmap and the GPU copy. A prefetch is a hint
//! and cannot fault.

use wgpu::WriteOnly;

/// Writes one record into its staging slot. On x86-64 with non-temporal
/// stores: they fill whole cache lines without reading them first, where a
/// plain store reads each line of the 144 MB of records at a million lights
/// before writing it; [`stream_fence`] must follow before the memory is handed on.
#[inline]
pub(super) fn stream<const N: usize>(mut slot: WriteOnly<'_, [u8; N]>, bytes: [u8; N]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{__m128i, _mm_loadu_si128, _mm_stream_si128};
        let dst = slot.as_raw_ptr().as_ptr().cast::<u8>();
        if N.is_multiple_of(16) && (dst as usize).is_multiple_of(16) {
            for k in (0..N).step_by(16) {
                // SAFETY: `dst` is valid for writes of N bytes (the slot) and
                // 16-byte aligned, and k + 16 ≤ N; `bytes` is read in bounds.
                // Nothing is read through `dst`, as `WriteOnly` requires.
                unsafe {
                    let v = _mm_loadu_si128(bytes.as_ptr().add(k).cast::<__m128i>());
                    _mm_stream_si128(dst.add(k).cast::<__m128i>(), v);
                }
            }
            return;
        }
    }
    slot.write(bytes);
}

/// Orders the calling thread's non-temporal stores before what follows (the
/// join that hands its chunk back, the unmap and the GPU copy).
#[inline]
pub(super) fn stream_fence() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of the x86-64 baseline.
    #[allow(unused_unsafe)]
    unsafe {
        std::arch::x86_64::_mm_sfence();
    }
}

/// Asks for a light's cache lines ahead of use: the pass reads lights in
/// order, but each takes long enough (validation, transforms, radii) that the
/// hardware prefetcher leaves the first load of every light missing.
#[inline]
pub(super) fn prefetch<T>(v: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = (v as *const T).cast::<i8>();
        for offset in (0..std::mem::size_of::<T>()).step_by(64) {
            // SAFETY: a prefetch is a hint and never faults; the address is within `v`.
            #[allow(unused_unsafe)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(offset));
            }
        }
    }
}

/// A chunk's staging slots, to hand to its thread.
pub(super) struct Slots<'a>(pub(super) WriteOnly<'a, [u8]>);

// SAFETY: a `WriteOnly<[u8]>` is an exclusive, write-only reference to bytes,
// like `&mut [u8]`, which is `Send`; wgpu 30 implements `Send` for
// `WriteOnly<T>` only where `T: Send + Sized`, which leaves slices out.
unsafe impl Send for Slots<'_> {}

//! The allocator's freed pages: kept within a stage, handed back when a stage ends.
//!
//! The binary's allocator is mimalloc (src/main.rs). Within the sim stage its freed pages
//! are kept for reuse ([`keep_freed_pages`]): the step's large per-pair arrays (neighbour
//! lists, matrices) are allocated anew every step, and pages handed back to the kernel are
//! faulted in, zeroed, again; for a 140,000-particle scene that page clearing takes longer
//! than the neighbour search itself. Kept after the sim, those pages would stay in the
//! process while the mesher and the renderer allocate their own, so that the peak of
//! `pipeline all` would be the sim's and the renderer's together. The sim's state is
//! therefore dropped by [`drop_handing_back`]: what it frees, and every page freed before
//! it, goes back to the kernel.

use libmimalloc_sys as mi;

/// mimalloc's `mi_option_purge_delay` (its `mimalloc.h`): milliseconds before freed pages
/// go back to the kernel. mimalloc marks a page for the hand-back when it is freed, with
/// the delay in force then: -1 never marks it (and no later call hands it back), 0 hands
/// it back at once, a positive delay marks it to go at its expiry or at a forced collection
/// (`mi_collect(true)`), whichever comes first.
const MI_OPTION_PURGE_DELAY: mi::mi_option_t = 15;

/// The delay that keeps freed pages (ms, about eleven days: longer than any run): they
/// are marked, so that [`drop_handing_back`] can still hand them back.
const KEEP_MS: std::os::raw::c_long = 1_000_000_000;

/// Freed pages are kept for reuse (set before any thread is started, and again after
/// [`drop_handing_back`]).
pub fn keep_freed_pages() {
    // SAFETY: mimalloc reads and writes its options atomically.
    unsafe { mi::mi_option_set(MI_OPTION_PURGE_DELAY, KEEP_MS) };
}

/// Drops `value` and hands back to the kernel every freed page: the delay set to a
/// millisecond, the value dropped, every thread's heap collected by force (the calling
/// thread's and each of rayon's workers', which hold what they allocated), which hands
/// back all marked pages (those the value held and those the run freed before), then
/// freed pages kept again. Without mimalloc as the global allocator (the library's tests)
/// it is a plain drop.
pub fn drop_handing_back<T>(value: T) {
    // SAFETY: as above; `mi_collect` frees only memory no allocation holds.
    unsafe { mi::mi_option_set(MI_OPTION_PURGE_DELAY, 1) };
    drop(value);
    rayon::broadcast(|_| unsafe { mi::mi_collect(true) });
    unsafe { mi::mi_collect(true) };
    keep_freed_pages();
}

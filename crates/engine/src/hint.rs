//! Hints to the processor that change no result.

/// Asks for the cache line that holds `x`, ahead of its use. Only a hint: it reads nothing
/// into the program and never faults (a no-op where the instruction is not available).
#[inline(always)]
pub(crate) fn prefetch<T>(x: &T) {
    #[cfg(all(
        any(target_arch = "x86", target_arch = "x86_64"),
        target_feature = "sse"
    ))]
    safe_arch::prefetch_t0(x);
    #[cfg(not(all(
        any(target_arch = "x86", target_arch = "x86_64"),
        target_feature = "sse"
    )))]
    let _ = x;
}

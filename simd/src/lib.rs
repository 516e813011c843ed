//! Run-time choice of the AVX2 copies of the hot loops. Each entry point (perception's DIS flow,
//! variational refinement and grayscale box filter; the MDN's minibatch gradient; the
//! renderer's ray casting and camera noise) is compiled
//! twice from the same `#[inline(always)]` body: for the baseline x86-64 (SSE2) and with AVX2
//! enabled, where the compiler vectorises the same loops four or eight lanes wide. Both copies
//! do the same IEEE-754 operations in the same order per element (Rust never fuses a multiply
//! and an add, and no reduction is reordered), so the results are bit for bit the same; the
//! tests check it.
//!
//! [`dispatch`] is the one place that picks a copy: once per call of an entry point, never in
//! its loops.

/// Whether this CPU runs the AVX2 copies (x86-64 with AVX2; detected once, then cached).
#[inline]
pub fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs `body` in its AVX2 copy ([`with_avx2`]) when the CPU has it, else in the baseline one.
/// `body` must be an `#[inline(always)]` closure calling `#[inline(always)]` code, so that the
/// whole of it is compiled into both copies.
#[inline(always)]
pub fn dispatch<R>(body: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time just above).
        return unsafe { with_avx2(body) };
    }
    body()
}

/// Runs `body` compiled with AVX2 (inlined here, as [`dispatch`] requires).
///
/// # Safety
///
/// The CPU must support AVX2 ([`avx2`]); elsewhere its instructions fault.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub fn with_avx2<R>(body: impl FnOnce() -> R) -> R {
    body()
}

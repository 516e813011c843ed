//! Run-time choice of the AVX2 copies of perception's hot loops. Each entry point (the DIS flow,
//! the variational refinement, the grayscale box filter) is compiled twice from the same
//! `#[inline(always)]` body: for the baseline x86-64 (SSE2) and with AVX2 enabled, where the
//! compiler vectorises the same loops eight lanes wide. Both copies do the same IEEE-754
//! operations in the same order per element (Rust never fuses a multiply and an add, and no
//! reduction is reordered), so the results are bit for bit the same; the tests check it.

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

//! The process-wide switch of the AVX2 copies of the sweep and the passes.

/// Whether the contact sweeps and the per-grain passes of a step may use their AVX2 copies (when
/// the processor has AVX2); on by default. See [`set_avx2`].
pub(super) static AVX2_ALLOWED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Allow (the default) or forbid the AVX2 copies of the contact sweeps and of the per-grain passes
/// (integrator halves, checks, views), for the whole process.
/// The copies perform the same IEEE operations as the SSE2 baseline (Rust fuses no multiply-add
/// unless asked), so results are the same bits either way: the switch exists for the test that
/// checks this and for `sablier bench skip`, which shows what the copies save.
pub fn set_avx2(allowed: bool) {
    AVX2_ALLOWED.store(allowed, std::sync::atomic::Ordering::Relaxed);
}

/// Whether this process runs the AVX2 copies: allowed and supported by the processor.
pub fn uses_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        AVX2_ALLOWED.load(std::sync::atomic::Ordering::Relaxed) && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

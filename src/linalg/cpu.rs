//! What the CPU can do, checked at run time, and a safe way to run code
//! compiled for it.

/// Whether the CPU has AVX2 (checked at run time; for code compiled for it).
#[inline]
pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the CPU has AVX2 and FMA.
#[inline]
pub(crate) fn has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        has_avx2() && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs `f`, compiled with AVX2 enabled when the CPU has it (else as is).
///
/// For element-wise loops that vectorise wider with AVX2: `f`'s body (and
/// what it inlines) is compiled into an AVX2 function. No operation is fused
/// or reordered (AVX2 alone brings no FMA), so the results are the same bits
/// either way. The caller writes no `unsafe`: the feature check is here.
#[inline(always)]
pub(crate) fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn run<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if has_avx2() {
            // SAFETY: the CPU has AVX2, the only feature `run` is compiled for.
            return unsafe { run(f) };
        }
    }
    f()
}

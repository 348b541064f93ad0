//! Runtime SIMD dispatch: the one place the processor's features are read, and the macro
//! that compiles a kernel once per SIMD level.

/// The SIMD copies a kernel has, best last: the one place the processor's features are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// The baseline target's instructions only (SSE2 on x86_64).
    Portable,
    /// AVX2 (eight lanes).
    Avx2,
    /// AVX-512F (sixteen lanes), for the kernels marked `wide`.
    Avx512,
}

pub(super) static PORTABLE_ONLY: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Run every kernel's portable copy even where the processor has more: for testing the path
/// other processors take. Global to the process.
pub fn use_portable_kernels(on: bool) {
    PORTABLE_ONLY.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// The best SIMD level this processor runs, or [`SimdLevel::Portable`] when forced.
#[inline]
pub fn simd_level() -> SimdLevel {
    if PORTABLE_ONLY.load(std::sync::atomic::Ordering::Relaxed) {
        return SimdLevel::Portable;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return SimdLevel::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return SimdLevel::Avx2;
        }
    }
    SimdLevel::Portable
}

/// Define a kernel once and compile it for the baseline target and for AVX2, chosen at run
/// time by [`simd_level`]. The body must be branch-free straight-line loops for the AVX2 copy
/// to pay. No FMA is enabled, so every copy rounds identically. A kernel marked `wide` gets
/// an AVX-512 copy too, for the loops that measured faster with sixteen lanes.
macro_rules! simd_kernel {
    (wide $(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::sim::kernels::lanes::{simd_level, SimdLevel};
                #[target_feature(enable = "avx512f")]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                match simd_level() {
                    // SAFETY: the processor supports AVX-512F, as `simd_level` read.
                    SimdLevel::Avx512 => return unsafe { avx512($($arg),*) },
                    // SAFETY: the processor supports AVX2, as `simd_level` read.
                    SimdLevel::Avx2 => return unsafe { avx2($($arg),*) },
                    SimdLevel::Portable => {}
                }
            }
            body($($arg),*)
        }
    };
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::sim::kernels::lanes::{simd_level, SimdLevel};
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                if simd_level() >= SimdLevel::Avx2 {
                    // SAFETY: the processor supports AVX2 (AVX-512F implies it), as
                    // `simd_level` read.
                    return unsafe { avx2($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}
pub(crate) use simd_kernel;

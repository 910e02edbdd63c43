//! Run-time choice of the vector instruction set for the transition build's hot loop
//! ([`Draws::movement`](super::sampling::Draws::movement)).
//!
//! The crate is built for the x86-64 baseline (SSE2); the same pure-arithmetic closure is also compiled
//! inside a `#[target_feature]` function for AVX2 and for AVX-512, and the widest the CPU has runs.
//! This module and the sweep's kernels [`super::sweep`] hold **the only `unsafe` code of
//! planner-host** (the crate denies `unsafe_code` elsewhere): calling a `#[target_feature]` function is `unsafe` because it would be undefined on a
//! CPU without the feature, so each call is guarded by a run-time check that the CPU has it.
//!
//! Why the results do not depend on the CPU: the closures are IEEE arithmetic without fused
//! multiply-adds (Rust never fuses on its own), which gives bit-identical results at any vector width.
//! The speed depends on the closure — and everything it calls, across crates (`policy_runtime::
//! sector_key`) — being `#[inline(always)]`: a call that is not inlined runs as built, at baseline
//! speed, and gives the same numbers, so only the per-variant bench (`movement/*` in
//! `benches/mdp.rs`) would notice.

/// A vector instruction set the transition build can be compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// As built (SSE2's 4 lanes of `f32` on x86-64).
    Baseline,
    /// AVX2, 8 lanes.
    Avx2,
    /// AVX-512 F and BW, 16 lanes.
    Avx512,
}

impl Simd {
    /// Every variant, narrowest first.
    pub const ALL: [Simd; 3] = [Simd::Baseline, Simd::Avx2, Simd::Avx512];

    /// Whether this CPU can run `self` (checked once, then a cached flag).
    pub fn available(self) -> bool {
        match self {
            Simd::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512bw")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest this CPU has.
    pub fn best() -> Simd {
        [Simd::Avx512, Simd::Avx2].into_iter().find(|s| s.available()).unwrap_or(Simd::Baseline)
    }
}

/// Runs `f` compiled for the widest vector unit the CPU has ([`Simd::best`]).
#[inline(always)]
pub(crate) fn with_simd<R>(f: impl FnOnce() -> R) -> R {
    dispatch(Simd::best(), f)
}

/// Runs `f` compiled for `level`, or returns `None` if the CPU lacks it (so that a comparison of the
/// variants cannot run the baseline twice and call it AVX-512). `f` must be `#[inline(always)]` to be
/// compiled into the variant, and pure arithmetic (see the module doc).
#[inline(always)]
pub(crate) fn with_simd_at<R>(level: Simd, f: impl FnOnce() -> R) -> Option<R> {
    level.available().then(|| dispatch(level, f))
}

/// Runs `f` compiled for `level` if the CPU has it, else as built.
#[inline(always)]
fn dispatch<R>(level: Simd, f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f,avx512bw")]
        unsafe fn avx512<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if level == Simd::Avx512 && level.available() {
            // SAFETY: `avx512` only needs AVX-512 F and BW, which the CPU was just seen to have.
            return unsafe { avx512(f) };
        }
        if level == Simd::Avx2 && level.available() {
            // SAFETY: `avx2` only needs AVX2, which the CPU was just seen to have.
            return unsafe { avx2(f) };
        }
    }
    let _ = level;
    f()
}

//! Run-time selection of AVX2 builds of plain loops.
//!
//! A hot loop is written once, as an `#[inline(always)]` function of plain arithmetic that
//! the compiler vectorizes. [`with_avx2`] wraps it in a function that runs the loop
//! compiled for AVX2 where the CPU has it and the baseline (SSE2) build elsewhere. Rust
//! never fuses a multiply and an add on its own, so both builds perform the same IEEE
//! operations in the same order and give the same bits: results do not depend on the CPU
//! or on how many values are processed together.

/// Defines `pub(crate) fn $name(args) [-> ret]` (or `$name<const N: usize>`, generic over one
/// dimension), which runs `$body` (an
/// `#[inline(always)]` function of the same arguments) compiled for AVX2 where the CPU has
/// it and in the baseline build elsewhere. The body's arithmetic is the same in both (no
/// fused multiply-add), and so are its results.
macro_rules! with_avx2 {
    ($(#[$doc:meta])* $name:ident => $body:ident($($arg:ident: $ty:ty),*)) => {
        with_avx2!($(#[$doc])* $name => $body($($arg: $ty),*) -> ());
    };
    ($(#[$doc:meta])* $name:ident<const $g:ident: usize> => $body:ident($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        $(#[$doc])*
        pub(crate) fn $name<const $g: usize>($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2<const $g: usize>($($arg: $ty),*) -> $ret {
                    $body::<$g>($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2, checked just above.
                    return unsafe { avx2::<$g>($($arg),*) };
                }
            }
            $body::<$g>($($arg),*)
        }
    };
    ($(#[$doc:meta])* $name:ident<const $g:ident: usize> => $body:ident($($arg:ident: $ty:ty),*)) => {
        with_avx2!($(#[$doc])* $name<const $g: usize> => $body($($arg: $ty),*) -> ());
    };
    ($(#[$doc:meta])* $name:ident => $body:ident($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        $(#[$doc])*
        pub(crate) fn $name($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) -> $ret {
                    $body($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2, checked just above.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}

pub(crate) use with_avx2;

/// Asks the CPU to bring every cache line of `value` toward the core (a hint: no effect on
/// results, nothing on targets without a prefetch instruction). A batch step calls it a few
/// environments ahead, so that the lines of large per-environment structs arrive while the
/// one before is computed instead of when it is first read.
#[inline(always)]
pub(crate) fn prefetch<T: ?Sized>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        const LINE: usize = 64;
        let start = value as *const T as *const u8 as usize;
        let end = start + std::mem::size_of_val(value);
        let mut line = start & !(LINE - 1);
        while line < end {
            // SAFETY: a prefetch never faults and reads nothing the program sees.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(line as *const i8) };
            line += LINE;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

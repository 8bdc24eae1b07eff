//! Which build of the lane kernels (muscles, element paths) and of Radau's state-length loops
//! runs: AVX-512, AVX2 or portable.
//! All three run the same operations without fused multiply-add, so their results are bit for
//! bit the same; the wider builds only keep more values in registers.

/// A vector instruction set the lane kernels are compiled for, narrowest first (the order
/// `detect_up_to` compares by).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    Portable,
    /// x86-64 AVX2 (256-bit vectors, 16 registers).
    Avx2,
    /// x86-64 AVX-512 F + VL (the same 256-bit vectors, 32 registers).
    Avx512,
}

impl Simd {
    /// The widest build this CPU runs (std caches the CPU's answer).
    #[inline]
    pub fn detect() -> Self {
        Self::detect_up_to(Self::Avx512)
    }

    /// The widest build this CPU runs up to `widest`. Loops over whole state vectors take
    /// [`Simd::Avx2`]: under AVX-512 the compiler widens them to 512 bits, which measured slower
    /// (docs/decisions.md).
    #[inline]
    pub fn detect_up_to(widest: Self) -> Self {
        [Self::Avx512, Self::Avx2]
            .into_iter()
            .find(|&s| s <= widest && s.is_supported())
            .unwrap_or(Self::Portable)
    }

    /// Every build this CPU runs, widest first (for tests that compare them).
    pub fn supported() -> Vec<Self> {
        [Self::Avx512, Self::Avx2, Self::Portable]
            .into_iter()
            .filter(|s| s.is_supported())
            .collect()
    }

    /// Whether this CPU runs the build.
    #[inline]
    pub fn is_supported(self) -> bool {
        match self {
            Self::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// Defines the method `$name(&self or &mut self, simd, args…)` of a type (spelled `$this` for
/// the inner functions, lifetimes elided): the `#[inline(always)]` method `$portable(args…)`
/// compiled once per [`Simd`] build, run in the build asked for, or the portable one where the
/// CPU lacks it.
macro_rules! dispatch {
    (
        $(#[$doc:meta])*
        $vis:vis fn $name:ident(&mut $s:tt: $this:ty, simd $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)?
        => $portable:ident
    ) => {
        $crate::simd::dispatch!(@emit [$(#[$doc])*] $vis $name $s [&mut $s] [&mut $this]
            [$($arg: $ty),*] [$($ret)?] $portable);
    };
    (
        $(#[$doc:meta])*
        $vis:vis fn $name:ident(&$s:tt: $this:ty, simd $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)?
        => $portable:ident
    ) => {
        $crate::simd::dispatch!(@emit [$(#[$doc])*] $vis $name $s [&$s] [&$this]
            [$($arg: $ty),*] [$($ret)?] $portable);
    };
    (@emit [$($doc:tt)*] $vis:vis $name:ident $s:tt [$($recv:tt)*] [$inner:ty]
        [$($arg:ident: $ty:ty),*] [$($ret:ty)?] $portable:ident) => {
        $($doc)*
        $vis fn $name($($recv)*, simd: $crate::simd::Simd $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2(this: $inner $(, $arg: $ty)*) $(-> $ret)? {
                    this.$portable($($arg),*)
                }
                #[target_feature(enable = "avx2,avx512f,avx512vl")]
                unsafe fn avx512(this: $inner $(, $arg: $ty)*) $(-> $ret)? {
                    this.$portable($($arg),*)
                }
                if simd.is_supported() {
                    match simd {
                        // SAFETY: the CPU supports the build, checked just above.
                        $crate::simd::Simd::Avx512 => return unsafe { avx512($s $(, $arg)*) },
                        // SAFETY: as above.
                        $crate::simd::Simd::Avx2 => return unsafe { avx2($s $(, $arg)*) },
                        $crate::simd::Simd::Portable => {}
                    }
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            let _ = simd;
            $s.$portable($($arg),*)
        }
    };
}
pub(crate) use dispatch;

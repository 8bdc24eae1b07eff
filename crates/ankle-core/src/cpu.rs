//! What this build asks of the CPU. On x86-64 the workspace compiles for the x86-64-v3 level
//! (AVX2, FMA, BMI…: `.cargo/config.toml`, docs/decisions.md), so a CPU below it would stop
//! with an illegal instruction; the CLI and the Python module check first and name what is
//! missing instead.

/// a·b + c with one rounding where the build targets a CPU with fused multiply-add (x86-64-v3,
/// aarch64), else with two. A kernel and its scalar twin both call this, so the builds of one
/// binary still agree bit for bit; a build without FMA gives results that differ by round-off.
#[inline(always)]
pub fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(any(target_feature = "fma", target_arch = "aarch64")) {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[cfg(target_arch = "x86_64")]
macro_rules! levels {
    ($($f:tt),* $(,)?) => {
        /// The x86-64 features above the baseline (those of levels v2 and v3), each with
        /// whether this build was compiled to use it.
        pub const COMPILED_FEATURES: &[(&str, bool)] = &[$(($f, cfg!(target_feature = $f))),*];

        fn detected(name: &str) -> bool {
            match name {
                $($f => std::arch::is_x86_feature_detected!($f),)*
                _ => true,
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
levels!(
    "cmpxchg16b",
    "popcnt",
    "sse3",
    "ssse3",
    "sse4.1",
    "sse4.2",
    "avx",
    "avx2",
    "bmi1",
    "bmi2",
    "f16c",
    "fma",
    "lzcnt",
    "movbe",
    "xsave",
);

/// The names of the features this build was compiled to use, comma-separated, in `N` bytes
/// padded with NUL (for a symbol another language reads before running any of our code).
pub const fn compiled_feature_list<const N: usize>() -> [u8; N] {
    let mut out = [0u8; N];
    #[cfg(target_arch = "x86_64")]
    {
        let mut n = 0;
        let mut i = 0;
        while i < COMPILED_FEATURES.len() {
            let (name, compiled) = COMPILED_FEATURES[i];
            if compiled {
                if n > 0 {
                    out[n] = b',';
                    n += 1;
                }
                let bytes = name.as_bytes();
                let mut j = 0;
                while j < bytes.len() {
                    out[n] = bytes[j];
                    n += 1;
                    j += 1;
                }
            }
            i += 1;
        }
        // The last byte stays NUL (a longer list fails the build: index out of bounds).
        assert!(n < N);
    }
    out
}

/// The features this build was compiled to use that this CPU lacks (empty when it can run).
pub fn missing_features() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        COMPILED_FEATURES
            .iter()
            .filter(|&&(name, compiled)| compiled && !detected(name))
            .map(|&(name, _)| name)
            .collect()
    }
    #[cfg(not(target_arch = "x86_64"))]
    Vec::new()
}

/// The error to report when [`missing_features`] is not empty: what is missing and how to build
/// for this CPU.
pub fn requirement_error(missing: &[&str]) -> String {
    format!(
        "this build of ankle needs the x86-64-v3 instruction set (AVX2, FMA, BMI2; Intel \
         Haswell or AMD Excavator and later), and this CPU lacks {}. Rebuild it for the \
         baseline x86-64 level: RUSTFLAGS=\"-C target-cpu=x86-64\" (cargo build, or pip \
         install . for Python); results agree to round-off, at lower speed",
        missing.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mul_add_is_the_product_plus_the_addend() {
        assert_eq!(mul_add(3.0, 4.0, 5.0), 17.0);
        // One rounding where fused: (1 + ε)(1 − ε) − 1 = −ε², which two roundings lose.
        let e = f64::EPSILON;
        let fused = mul_add(1.0 + e, 1.0 - e, -1.0);
        if cfg!(any(target_feature = "fma", target_arch = "aarch64")) {
            assert_eq!(fused, -e * e);
        } else {
            assert_eq!(fused, 0.0);
        }
    }

    #[test]
    fn the_compiled_list_names_the_compiled_features() {
        let raw: [u8; 160] = compiled_feature_list();
        let text = std::str::from_utf8(&raw).unwrap().trim_end_matches('\0');
        #[cfg(target_arch = "x86_64")]
        {
            let want: Vec<&str> = COMPILED_FEATURES
                .iter()
                .filter(|f| f.1)
                .map(|f| f.0)
                .collect();
            assert_eq!(text, want.join(","));
            assert_eq!(cfg!(target_feature = "fma"), want.contains(&"fma"));
        }
        #[cfg(not(target_arch = "x86_64"))]
        assert_eq!(text, "");
    }

    #[test]
    fn the_cpu_running_the_tests_has_every_compiled_feature() {
        // The tests run on the machine they were built for, so nothing can be missing; and
        // the message names what is missing and the way out.
        assert!(missing_features().is_empty(), "{:?}", missing_features());
        let e = requirement_error(&["avx2", "fma"]);
        assert!(
            e.contains("avx2, fma") && e.contains("target-cpu=x86-64"),
            "{e}"
        );
    }
}

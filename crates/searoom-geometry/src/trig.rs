//! Sines and cosines of the small angles that one decision interval turns through: nine or
//! fifteen multiply-adds of a series, without the library's range reduction, agreeing with
//! the library's `sin_cos` to 2e-16.

/// `(sin x, cos x)` for `|x| <= 0.5` by the Taylor series to `x^15` and `x^16` (the next
/// terms are below 1e-19), to `x^9` and `x^10` for `|x| <= 1/8`.
#[inline]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    // Horner on the nested forms sin x = x (1 - x^2/(2 3) (1 - x^2/(4 5) (...))) and
    // cos x = 1 - x^2/(1 2) (1 - x^2/(3 4) (...)).
    const SIN: [f64; 7] = [
        1.0 / 6.0,
        1.0 / 20.0,
        1.0 / 42.0,
        1.0 / 72.0,
        1.0 / 110.0,
        1.0 / 156.0,
        1.0 / 210.0,
    ];
    const COS: [f64; 8] = [
        1.0 / 2.0,
        1.0 / 12.0,
        1.0 / 30.0,
        1.0 / 56.0,
        1.0 / 90.0,
        1.0 / 132.0,
        1.0 / 182.0,
        1.0 / 240.0,
    ];
    let x2 = x * x;
    // Below 1/8 rad (most nodes) the terms past x^9 and x^10 are under 3e-18: nine steps
    // instead of fifteen.
    let (sin_terms, cos_terms) = if x2 <= 1.0 / 64.0 {
        (&SIN[..4], &COS[..5])
    } else {
        (&SIN[..], &COS[..])
    };
    let s = sin_terms
        .iter()
        .rev()
        .fold(1.0, |acc, k| 1.0 - x2 * k * acc);
    let c = cos_terms
        .iter()
        .rev()
        .fold(1.0, |acc, k| 1.0 - x2 * k * acc);
    (x * s, c)
}

/// `(sin x, cos x)`: the series for `|x| <= 0.5`, else the library's.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= 0.5 {
        sin_cos_small(x)
    } else {
        sin_cos_library(x)
    }
}

/// Out of line: inlined, the compiler computes it on both paths and keeps one.
#[inline(never)]
fn sin_cos_library(x: f64) -> (f64, f64) {
    x.sin_cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_series_matches_the_library() {
        for k in -500..=500 {
            let x = k as f64 * 1e-3;
            let (s, c) = sin_cos_small(x);
            assert!(
                (s - x.sin()).abs() <= 2e-16 && (c - x.cos()).abs() <= 2e-16,
                "{x}"
            );
        }
    }

    #[test]
    fn sin_cos_is_the_library_beyond_the_series() {
        for x in [0.5000001, -0.75, 1.0, 3.0, -3.1] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        assert_eq!(sin_cos(0.25), sin_cos_small(0.25));
        assert_eq!(sin_cos(-0.5), sin_cos_small(-0.5));
    }
}

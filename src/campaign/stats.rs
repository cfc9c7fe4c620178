//! Exact binomial confidence bounds (Clopper & Pearson 1934) and order statistics.
//!
//! For `k` successes in `n` trials the exact two-sided interval at confidence `1 − α` is
//! `[B(α/2; k, n − k + 1), B(1 − α/2; k + 1, n − k)]`, with `B(p; a, b)` the `p`-quantile of the
//! beta distribution (lower end 0 when `k = 0`, upper end 1 when `k = n`); the one-sided upper
//! bound at confidence `1 − α` is `B(1 − α; k + 1, n − k)`. The beta quantile inverts the
//! regularized incomplete beta function `I_x(a, b)` by bisection; `I_x` is evaluated with the
//! continued fraction of Numerical Recipes (3rd ed., §6.4, eq. 6.4.5) and `ln Γ` with the
//! Lanczos approximation (g = 7, 9 coefficients), both accurate to about 1e-14 here.

/// `ln Γ(x)` for `x > 0`, Lanczos approximation (g = 7, n = 9).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (Numerical Recipes `betacf`, modified
/// Lentz's method).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const EPS: f64 = 1e-16;
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..100_000 {
        let m = f64::from(m);
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// Regularized incomplete beta function `I_x(a, b)` for `a, b > 0`, `x` in `[0, 1]`: the CDF
/// of the beta distribution.
pub fn beta_cdf(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// The `p`-quantile of the beta distribution `Beta(a, b)`, by bisection of [`beta_cdf`] to
/// 1e-15.
pub fn beta_quantile(p: f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if beta_cdf(mid, a, b) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Exact two-sided Clopper–Pearson interval `[lower, upper]` for `k` successes in `n` trials
/// at confidence `confidence` (e.g. 0.95). `n = 0` gives `[0, 1]`.
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let alpha = 1.0 - confidence;
    let (k, nf) = (k.min(n) as f64, n as f64);
    let lower = if k == 0.0 {
        0.0
    } else {
        beta_quantile(alpha / 2.0, k, nf - k + 1.0)
    };
    let upper = if k == nf {
        1.0
    } else {
        beta_quantile(1.0 - alpha / 2.0, k + 1.0, nf - k)
    };
    (lower, upper)
}

/// Exact one-sided Clopper–Pearson upper bound on the rate for `k` events in `n` trials at
/// confidence `confidence`: `B(confidence; k + 1, n − k)` (1 when `k = n` or `n = 0`).
/// For `k = 0` it is `1 − (1 − confidence)^(1/n)`.
pub fn upper_bound(k: u64, n: u64, confidence: f64) -> f64 {
    if n == 0 || k >= n {
        return 1.0;
    }
    beta_quantile(confidence, k as f64 + 1.0, (n - k) as f64)
}

/// Quantile `q` in `[0, 1]` of `sorted` (ascending), linear interpolation between order
/// statistics (Hyndman & Fan 1996 type 7, the default of R and NumPy); `None` when empty.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let i = h.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    Some(sorted[i] + (h - i as f64) * (sorted[j] - sorted[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials() {
        for (n, f) in [(1.0, 1.0f64), (5.0, 24.0), (11.0, 3_628_800.0)] {
            assert!((ln_gamma(n) - f.ln()).abs() < 1e-12);
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn beta_cdf_of_uniform_and_symmetry() {
        // GIVEN Beta(1, 1) (uniform) THEN I_x = x; and I_x(a, b) = 1 − I_{1−x}(b, a).
        assert!((beta_cdf(0.3, 1.0, 1.0) - 0.3).abs() < 1e-14);
        let (a, b, x) = (3.5, 7.0, 0.2);
        assert!((beta_cdf(x, a, b) - (1.0 - beta_cdf(1.0 - x, b, a))).abs() < 1e-13);
        // Beta(2, 1): CDF x².
        assert!((beta_cdf(0.6, 2.0, 1.0) - 0.36).abs() < 1e-13);
    }

    #[test]
    fn quantile_interpolates() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 0.05), Some(1.2));
        assert_eq!(quantile(&[], 0.5), None);
    }
}

//! The statistics of the experiments: the mean of a sample with its 95% confidence interval by
//! Student's t (used at every n: it is exact for normal data and tends to the normal interval
//! as n grows, so small samples get the wider interval they need), and a proportion's 95%
//! interval by Wilson's score method (a success rate of 250 out of 250 still gets an interval,
//! where the t interval would collapse to a point). Pure arithmetic: no IO, no randomness.

use serde::Serialize;

/// The confidence level of every interval here.
pub const CONFIDENCE: f64 = 0.95;

/// A sample's mean and the 95% confidence interval of it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// The number of values (for a proportion, of trials).
    pub n: usize,
    /// Their mean (0 for no values).
    pub mean: f64,
    /// Their sample standard deviation (n - 1 in the denominator; 0 below two values).
    pub sd: f64,
    /// The interval's lower end (a proportion's is never below 0).
    pub low: f64,
    /// The interval's upper end (a proportion's is never above 1).
    pub high: f64,
}

impl Summary {
    /// Half the interval's width.
    pub fn half_width(&self) -> f64 {
        (self.high - self.low) / 2.0
    }

    /// `mean ± half-width` with `decimals` decimals; `-` for no values, the mean alone for one.
    pub fn display(&self, decimals: usize) -> String {
        match self.n {
            0 => "-".to_string(),
            1 => format!("{:.decimals$}", self.mean),
            _ => format!("{:.decimals$} ± {:.decimals$}", self.mean, self.half_width()),
        }
    }
}

/// The mean of `values` with its 95% confidence interval by Student's t with n - 1 degrees of
/// freedom: `mean ± t(0.975, n-1) · sd / √n`. With one value the interval is that value; with
/// none, everything is 0 and `n` says so.
pub fn mean_ci(values: &[f64]) -> Summary {
    let n = values.len();
    if n == 0 {
        return Summary { n, mean: 0.0, sd: 0.0, low: 0.0, high: 0.0 };
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return Summary { n, mean, sd: 0.0, low: mean, high: mean };
    }
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    let sd = (ss / (n - 1) as f64).sqrt();
    let half = t_quantile(0.5 + CONFIDENCE / 2.0, (n - 1) as f64) * sd / (n as f64).sqrt();
    Summary { n, mean, sd, low: mean - half, high: mean + half }
}

/// A proportion `successes / n` with its 95% Wilson score interval:
/// `(p + z²/2n ± z·√(p(1-p)/n + z²/4n²)) / (1 + z²/n)`, z the normal's 0.975 quantile.
/// `sd` is the binomial one, `√(p(1-p))`.
pub fn proportion_ci(successes: usize, n: usize) -> Summary {
    if n == 0 {
        return Summary { n, mean: 0.0, sd: 0.0, low: 0.0, high: 0.0 };
    }
    let k = successes.min(n) as f64;
    let nf = n as f64;
    let p = k / nf;
    let z = normal_quantile(0.5 + CONFIDENCE / 2.0);
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let centre = (p + z2 / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / denom;
    Summary {
        n,
        mean: p,
        sd: (p * (1.0 - p)).sqrt(),
        low: (centre - half).max(0.0),
        high: (centre + half).min(1.0),
    }
}

/// The median of `values` (the mean of the middle two for an even count; 0 for none).
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 { v[m] } else { (v[m - 1] + v[m]) / 2.0 }
}

/// The standard normal quantile (Acklam's rational approximation, refined by one Halley step
/// on the error function: about 1e-15 relative error).
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return if p <= 0.0 { f64::NEG_INFINITY } else { f64::INFINITY };
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] =
        [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
    let low = 0.024_25;
    let x = if p < low {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - low {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // One Halley step against the normal CDF.
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

/// The standard normal CDF, through the complementary error function.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// The complementary error function, as the regularised upper incomplete gamma function
/// Q(1/2, x²) (its series and continued fraction, as in Numerical Recipes): about 1e-15.
fn erfc(x: f64) -> f64 {
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    // erfc(x) = Q(1/2, x²), the regularised upper incomplete gamma function.
    upper_gamma_half(x * x)
}

/// Q(1/2, x) for x >= 0.
fn upper_gamma_half(x: f64) -> f64 {
    let a = 0.5;
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        // Series for P(a, x).
        let mut sum = 1.0 / a;
        let mut del = sum;
        let mut ap = a;
        for _ in 0..500 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - gln).exp()
    } else {
        // Continued fraction for Q(a, x) (modified Lentz).
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = 1.0 / not_tiny(an * d + b);
            c = not_tiny(b + an / c);
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (-x + a * x.ln() - gln).exp() * h
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms: about 1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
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
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function I_x(a, b) (continued fraction, modified Lentz).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front = (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    // The continued fraction converges fast for x < (a + 1) / (a + b + 2).
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let mut c = 1.0;
    let mut d = 1.0 / not_tiny(1.0 - (a + b) * x / (a + 1.0));
    let mut h = d;
    for m in 1..1000 {
        let m = m as f64;
        // Each m has an even and an odd term of the fraction.
        h *= lentz_step(m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)), &mut c, &mut d);
        let del =
            lentz_step(-(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)), &mut c, &mut d);
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    front * h / a
}

/// The modified Lentz method's stand-in for 0.
const TINY: f64 = 1e-300;

/// Lentz's guard: a value closer to 0 than [`TINY`] is taken as `TINY`, so the next division
/// stays finite.
fn not_tiny(v: f64) -> f64 {
    if v.abs() < TINY { TINY } else { v }
}

/// One term `num` of a continued fraction `1 + num / (1 + ...)` in the modified Lentz method:
/// updates `c` and `d` and gives the factor the fraction's value is multiplied by.
fn lentz_step(num: f64, c: &mut f64, d: &mut f64) -> f64 {
    *d = 1.0 / not_tiny(1.0 + num * *d);
    *c = not_tiny(1.0 + num / *c);
    *d * *c
}

/// Student's t CDF with `df` degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let x = df / (df + t * t);
    let tail = 0.5 * incomplete_beta(x, df / 2.0, 0.5);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// Student's t quantile: the `t` with `t_cdf(t, df) = p`, found by bisection on the CDF to
/// 1e-12 (from the normal quantile's bracket outwards).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && df > 0.0) {
        return f64::NAN;
    }
    if p < 0.5 {
        return -t_quantile(1.0 - p, df);
    }
    let mut lo = 0.0;
    let mut hi = normal_quantile(p).max(1.0);
    while t_cdf(hi, df) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = (lo + hi) / 2.0;
        if t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    (lo + hi) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn t_quantiles_match_the_printed_table() {
        // Two-sided 95% critical values, as printed in every table of Student's t.
        for (df, t) in [
            (1.0, 12.706_204_736),
            (2.0, 4.302_652_730),
            (4.0, 2.776_445_105),
            (7.0, 2.364_624_252),
            (9.0, 2.262_157_163),
            (29.0, 2.045_229_642),
            (249.0, 1.969_536_868),
        ] {
            let q = t_quantile(0.975, df);
            assert!(close(q, t, 1e-7), "df {df}: {q} against {t}");
        }
        assert!(close(normal_quantile(0.975), 1.959_963_985, 1e-9));
    }

    #[test]
    fn mean_and_interval_of_a_small_sample_by_hand() {
        // 2 4 4 4 5 5 7 9: mean 5; squares of the deviations 9+1+1+1+0+0+4+16 = 32;
        // sd = √(32/7) = 2.138090; se = sd/√8 = 0.755929; t(0.975, 7) = 2.364624;
        // half-width = 0.755929 · 2.364624 = 1.787488.
        let s = mean_ci(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.n, 8);
        assert!(close(s.mean, 5.0, 1e-12));
        assert!(close(s.sd, 2.138_090, 1e-6), "{}", s.sd);
        assert!(close(s.half_width(), 1.787_488, 1e-6), "{}", s.half_width());
        assert!(close(s.low, 3.212_512, 1e-6) && close(s.high, 6.787_488, 1e-6), "{s:?}");
        assert_eq!(s.display(2), "5.00 ± 1.79");
    }

    #[test]
    fn two_values_use_twelve_point_seven() {
        // 1 and 3: mean 2, sd √2, se 1, half-width t(0.975, 1) = 12.706205.
        let s = mean_ci(&[1.0, 3.0]);
        assert!(close(s.half_width(), 12.706_205, 1e-6), "{s:?}");
    }

    #[test]
    fn no_value_and_one_value_are_said_plainly() {
        let none = mean_ci(&[]);
        assert_eq!((none.n, none.display(1)), (0, "-".to_string()));
        let one = mean_ci(&[4.25]);
        assert_eq!((one.low, one.high, one.display(2)), (4.25, 4.25, "4.25".to_string()));
    }

    #[test]
    fn wilson_intervals_by_hand() {
        // 0 of 10: z² = 3.841459, denominator 1.384146, centre = 0.192073/1.384146 = 0.138767,
        // half = 1.959964·√(3.841459/400)/1.384146 = 0.138767: [0, 0.277533].
        let s = proportion_ci(0, 10);
        assert!(close(s.low, 0.0, 1e-12) && close(s.high, 0.277_533, 1e-6), "{s:?}");
        // 5 of 10: centre 0.5, half = 1.959964·√(0.025 + 0.009604)/1.384146
        // = 1.959964·0.186020/1.384146 = 0.263407: [0.236593, 0.763407].
        let s = proportion_ci(5, 10);
        assert!(close(s.low, 0.236_593, 1e-6) && close(s.high, 0.763_407, 1e-6), "{s:?}");
        // 250 of 250 still has an interval below 1: denominator 1.015366, centre
        // 1.007683/1.015366 = 0.992433, half 1.959964·√(3.841459/250000)/1.015366 = 0.007567.
        let s = proportion_ci(250, 250);
        assert!(s.mean == 1.0 && close(s.high, 1.0, 1e-12) && close(s.low, 0.984_867, 1e-6), "{s:?}");
    }

    #[test]
    fn medians_by_hand() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[]), 0.0);
    }
}

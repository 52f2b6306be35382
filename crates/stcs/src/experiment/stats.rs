//! Summary statistics and Welch's two-sample t-test.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Mean and sample standard deviation of a set of values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean (`NaN` for no values).
    pub mean: f64,
    /// Sample standard deviation, divisor `n - 1` (`0` for one value, `NaN` for none).
    pub sd: f64,
}

/// Mean and sample standard deviation of `values`.
pub fn mean_sd(values: &[f64]) -> MeanSd {
    let n = values.len();
    if n == 0 {
        return MeanSd {
            n,
            mean: f64::NAN,
            sd: f64::NAN,
        };
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let sd = if n < 2 {
        0.0
    } else {
        let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
        (ss / (n - 1) as f64).sqrt()
    };
    MeanSd { n, mean, sd }
}

/// The result of Welch's unequal-variance t-test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WelchTest {
    /// The t statistic (mean of `a` minus mean of `b`, over its standard error).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-tailed p-value.
    pub p: f64,
}

/// Welch's two-tailed t-test of `a` against `b`.
///
/// `None` when either sample has fewer than two values. When both samples
/// have zero variance the test is degenerate: `p = 1` for equal means and
/// `p = 0` otherwise.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<WelchTest> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (sa, sb) = (mean_sd(a), mean_sd(b));
    let va = sa.sd * sa.sd / a.len() as f64;
    let vb = sb.sd * sb.sd / b.len() as f64;
    let diff = sa.mean - sb.mean;
    let se2 = va + vb;
    if se2 == 0.0 {
        let (t, p) = if diff == 0.0 {
            (0.0, 1.0)
        } else {
            (diff.signum() * f64::INFINITY, 0.0)
        };
        return Some(WelchTest { t, df: f64::NAN, p });
    }
    let t = diff / se2.sqrt();
    let df = se2 * se2 / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    let p = (2.0 * dist.cdf(-t.abs())).min(1.0);
    Some(WelchTest { t, df, p })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_sd() {
        let s = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.mean, 5.0);
        assert!((s.sd - 2.138_089_935_299_395).abs() < 1e-12);
        assert_eq!(mean_sd(&[3.0]).sd, 0.0);
        assert!(mean_sd(&[]).mean.is_nan());
    }

    /// R: `t.test(c(1,2,3,4,5), c(2,4,6,8,10))` gives t = -1.8974,
    /// df = 5.8824, p-value = 0.1075 (p recomputed by numerical integration
    /// of the t density: 0.107531195).
    #[test]
    fn welch_matches_r() {
        let w = welch_t_test(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 4.0, 6.0, 8.0, 10.0]).unwrap();
        assert!((w.t + 1.897_366_596_101_027_5).abs() < 1e-12, "{w:?}");
        assert!((w.df - 5.882_352_941_176_471).abs() < 1e-12, "{w:?}");
        assert!((w.p - 0.107_531_195).abs() < 1e-6, "{w:?}");
        let back = welch_t_test(&[2.0, 4.0, 6.0, 8.0, 10.0], &[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert!((back.p - w.p).abs() < 1e-15 && back.t == -w.t);
    }

    #[test]
    fn welch_degenerate_cases() {
        assert!(welch_t_test(&[1.0], &[1.0, 2.0]).is_none());
        assert_eq!(welch_t_test(&[1.0, 1.0], &[1.0, 1.0]).unwrap().p, 1.0);
        assert_eq!(welch_t_test(&[1.0, 1.0], &[2.0, 2.0]).unwrap().p, 0.0);
    }
}

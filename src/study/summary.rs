//! What a study's table says, in a few numbers: quantiles of the nonlinear critical speed
//! `V_nl`, the fraction of points (for a sample: the probability) with `V_nl` below each
//! operating speed with its 95 % Wilson score interval, and the worst points.
//!
//! Only points whose `V_nl` is resolved count ([`Summary::resolved`]); failed and unresolved
//! points are counted apart, never silently dropped. A quantile is an order statistic (the
//! inverse empirical CDF, no interpolation), so it is one point's `V_nl` with that point's own
//! error estimate and digits. A fraction and its interval are given to the decimal place of
//! the interval's half-width (the interval ends rounded outwards), nothing finer.

use super::evaluate::Row;
use crate::engine::accuracy::{decimals, round_to};
use serde::Serialize;

/// The standard normal's 97.5 % quantile: the 95 % two-sided Wilson interval.
pub const Z95: f64 = 1.959963984540054;

/// Quantile levels reported.
pub const LEVELS: [f64; 7] = [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0];

/// How many of the lowest `V_nl` points are listed.
pub const WORST: usize = 5;

/// One point's nonlinear critical speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSpeed {
    /// The point's index.
    pub index: usize,
    /// Its varied parameters' values (their units).
    pub values: Vec<f64>,
    /// `V_nl` (m/s), to its digits.
    pub speed: f64,
    /// Its error estimate (m/s), when it has one.
    pub error: Option<f64>,
}

/// A quantile of `V_nl`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantile {
    /// The level `p ∈ [0, 1]`.
    pub level: f64,
    /// The point at that level: the `⌈p·n⌉`-th smallest `V_nl` (the smallest for `p = 0`).
    pub point: PointSpeed,
}

/// How many points have `V_nl` below an operating speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Below {
    /// The operating speed (m/s).
    pub speed: f64,
    /// Points with `V_nl < speed`.
    pub count: usize,
    /// Points counted (those with a resolved `V_nl`).
    pub of: usize,
    /// `count / of`, to the interval's digits.
    pub fraction: f64,
    /// The 95 % Wilson score interval of the fraction, its ends rounded outwards.
    pub interval: [f64; 2],
    /// Points whose `V_nl` lies within its error estimate of `speed` (or has none and is
    /// within 1e-6 relative): their side is not certain. Zero means the count is exact.
    pub uncertain: usize,
}

/// A study's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Points in the table.
    pub points: usize,
    /// Points that failed (no result).
    pub failed: usize,
    /// Points whose nonlinear critical speed is unresolved.
    pub unresolved: usize,
    /// Points with a resolved `V_nl`: what the quantiles and fractions count.
    pub resolved: usize,
    /// Quantiles at [`LEVELS`] (empty without a resolved point).
    pub quantiles: Vec<Quantile>,
    /// One per operating speed.
    pub below: Vec<Below>,
    /// The [`WORST`] lowest `V_nl`, lowest first.
    pub worst: Vec<PointSpeed>,
}

/// The 95 % Wilson score interval of `k` successes in `n ≥ 1` trials.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// `x` rounded down (`up = false`) or up to `d` decimals.
fn round_out(x: f64, d: usize, up: bool) -> f64 {
    let s = 10f64.powi(d as i32);
    let y = if up {
        (x * s * (1.0 - 1e-15)).ceil()
    } else {
        (x * s * (1.0 + 1e-15)).floor()
    };
    round_to(y / s, d)
}

/// The summary of `rows` at the operating speeds `speeds` (m/s).
pub fn summarise(rows: &[Row], speeds: &[f64]) -> Summary {
    let mut resolved: Vec<PointSpeed> = Vec::new();
    let (mut failed, mut unresolved) = (0, 0);
    for r in rows {
        match &r.outcome {
            Err(_) => failed += 1,
            Ok(res) => match res.nonlinear {
                None => unresolved += 1,
                Some(v) => resolved.push(PointSpeed {
                    index: r.index,
                    values: r.values.clone(),
                    speed: v,
                    error: res.nonlinear_error,
                }),
            },
        }
    }
    resolved.sort_by(|a, b| a.speed.total_cmp(&b.speed).then(a.index.cmp(&b.index)));
    let n = resolved.len();
    let quantiles = if n == 0 {
        Vec::new()
    } else {
        LEVELS
            .iter()
            .map(|&p| {
                let k = ((p * n as f64).ceil() as usize).clamp(1, n) - 1;
                Quantile {
                    level: p,
                    point: resolved[k].clone(),
                }
            })
            .collect()
    };
    let below = speeds
        .iter()
        .filter(|_| n > 0)
        .map(|&v| {
            let count = resolved.iter().filter(|p| p.speed < v).count();
            let uncertain = resolved
                .iter()
                .filter(|p| (p.speed - v).abs() <= p.error.unwrap_or(1e-6 * v))
                .count();
            let [lo, hi] = wilson(count, n);
            let d = decimals((hi - lo) / 2.0);
            Below {
                speed: v,
                count,
                of: n,
                fraction: round_to(count as f64 / n as f64, d),
                interval: [round_out(lo, d, false), round_out(hi, d, true)],
                uncertain,
            }
        })
        .collect();
    Summary {
        points: rows.len(),
        failed,
        unresolved,
        resolved: n,
        quantiles,
        below,
        worst: resolved.iter().take(WORST).cloned().collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_its_closed_form_values() {
        // Wilson (1927) / Newcombe (1998) table: 0 of 10 → [0, 0.2775], 1 of 29 → [0.0061,
        // 0.1718]; and it is symmetric under k → n − k
        let [lo, hi] = wilson(0, 10);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.277_533).abs() < 1e-6, "{hi}");
        let [lo, hi] = wilson(1, 29);
        assert!(
            (lo - 0.006_1).abs() < 1e-4 && (hi - 0.171_8).abs() < 1e-4,
            "{lo} {hi}"
        );
        let [a, b] = wilson(7, 40);
        let [c, d] = wilson(33, 40);
        assert!((a - (1.0 - d)).abs() < 1e-15 && (b - (1.0 - c)).abs() < 1e-15);
    }

    #[test]
    fn rounding_outwards_keeps_the_interval() {
        assert_eq!(round_out(0.12345, 2, false), 0.12);
        assert_eq!(round_out(0.12345, 2, true), 0.13);
        assert_eq!(round_out(0.5, 1, true), 0.5);
    }
}

//! The points of a study's design: grid axes with linear or log spacing, and distributions
//! sampled by Monte Carlo, Latin hypercube or a shifted Halton sequence. Numerics only.
//!
//! **Determinism.** Every number here is a function of the design and the point's index alone.
//! The random bits come from ChaCha8 ([`rand_chacha::ChaCha8Rng`], a fixed, documented stream
//! that is the same on every platform) keyed by the seed, one stream per point (Monte Carlo, the
//! Latin hypercube's jitter) or per dimension (the Latin hypercube's permutations, the Halton
//! shift); a 64-bit word `w` becomes the uniform `((w >> 11) + ½)·2⁻⁵³` in `(0, 1)`. Uniforms
//! become parameter values through the inverse CDF with musl's `ln`, `exp` and `erfc`
//! ([`libm`], pure Rust: the same bits everywhere, unlike the platform's libm).
//!
//! **Bounds** truncate a law: the uniform `u` is mapped into `[F(lower), F(upper)]` before the
//! inverse CDF, so the Latin hypercube's strata and the low-discrepancy structure survive
//! truncation (no rejection).

use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How the values of a grid axis are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    /// Equal steps in the value.
    Linear,
    /// Equal steps in the value's logarithm (both ends positive).
    Log,
}

/// One axis of a grid: `n` values of the parameter `name` from `from` to `to` (both included,
/// exactly; the parameter's unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The parameter's name in [`crate::config::PARAMS`].
    pub name: String,
    /// First value (the parameter's unit).
    pub from: f64,
    /// Last value (the parameter's unit).
    pub to: f64,
    /// Number of values (≥ 1; with 1 only `from`).
    pub n: usize,
    /// Spacing.
    pub spacing: Spacing,
}

impl Axis {
    /// The `k`-th value (`k < n`): `from + (to − from)·k/(n − 1)`, or the same in `ln` for
    /// [`Spacing::Log`]; `k = 0` is `from` and `k = n − 1` is `to`, bit for bit.
    pub fn value(&self, k: usize) -> f64 {
        if k == 0 || self.n <= 1 {
            return self.from;
        }
        if k + 1 == self.n {
            return self.to;
        }
        let t = k as f64 / (self.n - 1) as f64;
        match self.spacing {
            Spacing::Linear => self.from + (self.to - self.from) * t,
            Spacing::Log => {
                let (a, b) = (libm::log(self.from), libm::log(self.to));
                libm::exp(a + (b - a) * t)
            }
        }
    }
}

/// A probability law of one parameter (its unit; log-normal: of the parameter's logarithm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case")]
pub enum Law {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end (the parameter's unit).
        low: f64,
        /// Upper end (the parameter's unit), `> low`.
        high: f64,
    },
    /// Normal with mean `mean` and standard deviation `sd > 0` (the parameter's unit).
    Normal {
        /// Mean (the parameter's unit).
        mean: f64,
        /// Standard deviation (the parameter's unit).
        sd: f64,
    },
    /// Log-normal: `ln X` is normal with mean `mu` and standard deviation `sigma > 0`
    /// (both nondimensional, of the logarithm of the value in the parameter's unit).
    LogNormal {
        /// Mean of `ln X`.
        mu: f64,
        /// Standard deviation of `ln X`.
        sigma: f64,
    },
}

/// A parameter's distribution: its law, truncated to `[lower, upper]` where given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// The parameter's name in [`crate::config::PARAMS`].
    pub name: String,
    /// The law.
    #[serde(flatten)]
    pub law: Law,
    /// Lower bound (the parameter's unit), if any.
    pub lower: Option<f64>,
    /// Upper bound (the parameter's unit), if any.
    pub upper: Option<f64>,
}

impl Distribution {
    /// The law's CDF at `x`.
    pub fn cdf(&self, x: f64) -> f64 {
        match self.law {
            Law::Uniform { low, high } => ((x - low) / (high - low)).clamp(0.0, 1.0),
            Law::Normal { mean, sd } => normal_cdf((x - mean) / sd),
            Law::LogNormal { mu, sigma } => {
                if x <= 0.0 {
                    0.0
                } else {
                    normal_cdf((libm::log(x) - mu) / sigma)
                }
            }
        }
    }

    /// The law's inverse CDF at `u ∈ (0, 1)`, without the bounds.
    fn quantile_untruncated(&self, u: f64) -> f64 {
        match self.law {
            Law::Uniform { low, high } => low + (high - low) * u,
            Law::Normal { mean, sd } => mean + sd * normal_quantile(u),
            Law::LogNormal { mu, sigma } => libm::exp(mu + sigma * normal_quantile(u)),
        }
    }

    /// The probability mass `[F(lower), F(upper)]` that the bounds keep.
    pub fn kept(&self) -> (f64, f64) {
        let lo = self.lower.map_or(0.0, |b| self.cdf(b));
        let hi = self.upper.map_or(1.0, |b| self.cdf(b));
        (lo, hi)
    }

    /// The value at the uniform `u ∈ (0, 1)`: the truncated law's inverse CDF, clamped into
    /// the bounds (round-off at a bound's CDF cannot step outside it).
    pub fn quantile(&self, u: f64) -> f64 {
        let (lo, hi) = self.kept();
        let mut v = if lo == 0.0 && hi == 1.0 {
            self.quantile_untruncated(u)
        } else {
            let w = (lo + (hi - lo) * u).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
            self.quantile_untruncated(w)
        };
        if let Some(b) = self.lower {
            v = v.max(b);
        }
        if let Some(b) = self.upper {
            v = v.min(b);
        }
        v
    }
}

/// How a sample's points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampler {
    /// Independent uniforms per point and dimension.
    MonteCarlo,
    /// Latin hypercube: in each dimension the `count` points fall one in each of `count`
    /// equal-probability strata (a seeded permutation), uniformly within it.
    LatinHypercube,
    /// The Halton sequence (dimension `d` in the `d`-th prime base, point `i` at index `i + 1`)
    /// shifted modulo 1 by a seeded uniform per dimension (Cranley–Patterson rotation).
    Halton,
}

/// The first primes, the Halton bases (at most this many sampled parameters).
pub const HALTON_BASES: [u64; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];

/// The stream of a point's own draws is its index; the per-dimension draws use streams from here.
const DIMENSION_STREAMS: u64 = 1 << 63;

/// The uniform in `(0, 1)` of a 64-bit word: `((w >> 11) + ½)·2⁻⁵³`.
pub fn unit(word: u64) -> f64 {
    ((word >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// The ChaCha8 stream `stream` of `seed`.
fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// A uniform integer in `0..n` (`n ≥ 1`) by rejection, without bias.
fn below(r: &mut ChaCha8Rng, n: u64) -> u64 {
    let zone = u64::MAX - (u64::MAX - n + 1) % n;
    loop {
        let w = r.next_u64();
        if w <= zone {
            return w % n;
        }
    }
}

/// The radical inverse of `i` in `base`: its digits mirrored about the point.
pub fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let (mut x, mut f) = (0.0, 1.0 / base as f64);
    while i > 0 {
        x += (i % base) as f64 * f;
        i /= base;
        f /= base as f64;
    }
    x
}

/// The uniforms of a sample: point `i`'s `d`-th coordinate in `(0, 1)` is a function of the
/// sampler, seed, count and `(i, d)` only. Built once per study (the Latin hypercube's
/// permutations, `dims × count` integers, and the Halton shifts).
#[derive(Debug, Clone)]
pub struct Uniforms {
    sampler: Sampler,
    seed: u64,
    count: usize,
    /// Latin hypercube: `strata[d][i]`, point `i`'s stratum in dimension `d`.
    strata: Vec<Vec<u32>>,
    /// Halton: the shift of each dimension.
    shifts: Vec<f64>,
}

impl Uniforms {
    /// The uniforms of `count` points in `dims` dimensions (`count < 2³²`; Halton: `dims ≤`
    /// [`HALTON_BASES`]`.len()`, checked by the spec).
    pub fn new(sampler: Sampler, seed: u64, count: usize, dims: usize) -> Self {
        let mut strata = Vec::new();
        let mut shifts = Vec::new();
        match sampler {
            Sampler::MonteCarlo => {}
            Sampler::LatinHypercube => {
                for d in 0..dims {
                    let mut r = stream(seed, DIMENSION_STREAMS + d as u64);
                    let mut p: Vec<u32> = (0..count as u32).collect();
                    for k in (1..p.len()).rev() {
                        let j = below(&mut r, k as u64 + 1) as usize;
                        p.swap(k, j);
                    }
                    strata.push(p);
                }
            }
            Sampler::Halton => {
                for d in 0..dims {
                    shifts.push(unit(stream(seed, DIMENSION_STREAMS + d as u64).next_u64()));
                }
            }
        }
        Self {
            sampler,
            seed,
            count,
            strata,
            shifts,
        }
    }

    /// Point `i`'s uniforms, one per dimension, each in `(0, 1)`.
    pub fn point(&self, i: usize, dims: usize) -> Vec<f64> {
        let mut own = stream(self.seed, i as u64);
        (0..dims)
            .map(|d| match self.sampler {
                Sampler::MonteCarlo => unit(own.next_u64()),
                Sampler::LatinHypercube => {
                    (self.strata[d][i] as f64 + unit(own.next_u64())) / self.count as f64
                }
                Sampler::Halton => {
                    let h = radical_inverse(i as u64 + 1, HALTON_BASES[d]) + self.shifts[d];
                    let u = h - h.floor();
                    // a shifted point exactly at 0 (measure zero) is moved inside
                    if u > 0.0 {
                        u
                    } else {
                        unit(0)
                    }
                }
            })
            .collect()
    }
}

/// The standard normal CDF `Φ(x) = erfc(−x/√2)/2`.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// The standard normal quantile `Φ⁻¹(u)`, `u ∈ (0, 1)`: Acklam's rational approximation
/// (relative error below 1.2e-9) refined by one Halley step on `Φ(x) − u` with musl's `erfc`,
/// which brings it to round-off.
pub fn normal_quantile(u: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if u < LOW {
        tail(libm::sqrt(-2.0 * libm::log(u)))
    } else if u > 1.0 - LOW {
        -tail(libm::sqrt(-2.0 * libm::log(1.0 - u)))
    } else {
        let q = u - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley: e = Φ(x) − u, Φ'(x) = φ(x), Φ'' = −x φ
    let e = normal_cdf(x) - u;
    let step = e * libm::sqrt(2.0 * std::f64::consts::PI) * libm::exp(x * x / 2.0);
    x - step / (1.0 + x * step / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_ends_are_exact_and_log_steps_are_equal_ratios() {
        let a = Axis {
            name: "p3".into(),
            from: 1e5,
            to: 5e6,
            n: 50,
            spacing: Spacing::Log,
        };
        assert_eq!(a.value(0), 1e5);
        assert_eq!(a.value(49), 5e6);
        // closed form: value k = from·(to/from)^(k/(n−1)), every ratio (to/from)^(1/49)
        let ratio = (5e6f64 / 1e5).powf(1.0 / 49.0);
        for k in 0..49 {
            let r = a.value(k + 1) / a.value(k);
            assert!((r / ratio - 1.0).abs() < 1e-13, "{k}: {r} vs {ratio}");
            let want = 1e5 * (50f64).powf(k as f64 / 49.0);
            assert!((a.value(k) / want - 1.0).abs() < 1e-13, "{k}");
        }
        let l = Axis {
            spacing: Spacing::Linear,
            from: 5e6,
            to: 3e7,
            n: 6,
            ..a
        };
        assert_eq!(l.value(0), 5e6);
        assert_eq!(l.value(5), 3e7);
        assert_eq!(l.value(2), 1.5e7);
    }

    #[test]
    fn normal_quantile_matches_known_quantiles_and_inverts_the_cdf() {
        // Φ⁻¹ to round-off at tabulated points (Abramowitz & Stegun 26.2; 0.975: 1.959963984540054)
        let known = [
            (0.975, 1.959963984540054),
            (0.5, 0.0),
            (0.8413447460685429, 1.0),
            (0.001, -3.090232306167814),
            (1e-10, -6.361340902404056),
        ];
        for (u, x) in known {
            let q = normal_quantile(u);
            assert!((q - x).abs() <= 4e-15 * x.abs().max(1.0), "{u}: {q} vs {x}");
        }
        for k in 1..1000 {
            let u = k as f64 / 1000.0;
            let back = normal_cdf(normal_quantile(u));
            assert!((back - u).abs() <= 4e-16 * u.max(1e-3) * 8.0, "{u}: {back}");
        }
    }

    #[test]
    fn latin_hypercube_puts_one_point_in_each_stratum() {
        let n = 97;
        let s = Uniforms::new(Sampler::LatinHypercube, 7, n, 3);
        for d in 0..3 {
            let mut seen = vec![0; n];
            for i in 0..n {
                let u = s.point(i, 3)[d];
                assert!(u > 0.0 && u < 1.0);
                seen[(u * n as f64).floor() as usize] += 1;
            }
            assert!(seen.iter().all(|&c| c == 1), "dimension {d}: {seen:?}");
        }
        // the permutations differ between dimensions and seeds
        assert_ne!(s.strata[0], s.strata[1]);
        assert_ne!(
            s.strata[0],
            Uniforms::new(Sampler::LatinHypercube, 8, n, 3).strata[0]
        );
    }

    #[test]
    fn a_large_normal_sample_has_the_law_s_mean_and_variance() {
        // 40 000 Monte Carlo points of N(3, 0.5²): the sample mean's standard error is
        // 0.5/200 = 0.0025 and the sample variance's sd is σ²·√(2/(n−1)) ≈ 0.00177; both are
        // checked at 5 standard errors (a false failure has probability below 1e-6)
        let d = Distribution {
            name: "x".into(),
            law: Law::Normal { mean: 3.0, sd: 0.5 },
            lower: None,
            upper: None,
        };
        let n = 40_000;
        let s = Uniforms::new(Sampler::MonteCarlo, 42, n, 1);
        let x: Vec<f64> = (0..n).map(|i| d.quantile(s.point(i, 1)[0])).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!((mean - 3.0).abs() < 5.0 * 0.0025, "{mean}");
        assert!(
            (var - 0.25).abs() < 5.0 * 0.25 * (2.0 / (n - 1) as f64).sqrt(),
            "{var}"
        );
    }

    #[test]
    fn bounds_truncate_and_the_halton_points_are_shifted_radical_inverses() {
        let d = Distribution {
            name: "x".into(),
            law: Law::LogNormal {
                mu: 14.5,
                sigma: 1.0,
            },
            lower: Some(1e6),
            upper: Some(3e6),
        };
        let s = Uniforms::new(Sampler::Halton, 1, 200, 2);
        for i in 0..200 {
            let u = s.point(i, 2);
            let v = d.quantile(u[1]);
            assert!((1e6..=3e6).contains(&v), "{v}");
            // the truncated CDF maps the value back to its uniform
            let (lo, hi) = d.kept();
            assert!(((d.cdf(v) - lo) / (hi - lo) - u[1]).abs() < 1e-12);
            let h0 = radical_inverse(i as u64 + 1, 2) + s.shifts[0];
            assert_eq!(u[0], h0 - h0.floor());
        }
        assert_eq!(radical_inverse(6, 2), 0.375); // 110₂ → 0.011₂
                                                  // 12₃ → 0.21₃ = 7/9, to round-off (1/3 and 1/9 are not exact in binary)
        assert!((radical_inverse(5, 3) - 7.0 / 9.0).abs() <= f64::EPSILON);
    }
}

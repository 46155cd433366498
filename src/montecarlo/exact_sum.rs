//! An exact, mergeable, serialisable sum of f64 values: a small Kulisch-style superaccumulator.
//!
//! Why: a floating-point sum folded in different groupings gives different bits, so a reduction
//! over stars split across threads, MPI ranks or job-array parts would depend on the
//! partition. An exact sum does not: the sum of any multiset of finite f64 values is one real
//! number, and [`ExactSum::to_f64`] rounds it once, correctly (to nearest, ties to even). So
//! adding values in any order and merging partial sums in any grouping give the same bits.
//!
//! Representation. Every finite f64 is m 2^e with an integer |m| < 2^53 and e in [-1074, 971].
//! The accumulator holds the exact integer sum in units of 2^-1074 as `LIMBS` signed 64-bit limbs
//! of radix 2^32: value = sum_k limb_k 2^(32 k - 1074). A value is added by shifting |m| left
//! by (e + 1074) mod 32 (at most 84 bits) and adding its three 32-bit pieces to three adjacent
//! limbs, so each add changes a limb by less than 2^32 and 2^30 adds can be made before any limb
//! could approach 2^63; after that many the limbs are normalised (carries propagated so that
//! limbs 0..LIMBS-2 lie in [0, 2^32) and the top limb carries the sign). The largest finite value
//! needs bit 2045 + 84 < 32 * 67, and the top limb's 31 spare bits hold carries of up to 2^31
//! values near f64::MAX, whose sum then correctly rounds to +-inf.
//!
//! Non-finite inputs (inf, NaN) are kept apart in `special`, summed in IEEE arithmetic (inf + -inf
//! is NaN); if any was added, `to_f64` returns `special`, as a naive sum would.
//!
//! The `xsum` crate (Neal 2015, arXiv:1505.05571) sums exactly and fast, but has neither a merge
//! of two partial sums nor serde, which the reduction needs; this is the simple variant of the
//! same idea (Neal's "large" accumulator without his small-accumulator speedups), fast enough for
//! the few thousand adds per star the ensemble makes.

use serde::{Deserialize, Serialize};

/// Limbs of 32 bits from 2^-1074 up: 2^(32 * 67 - 1074) = 2^1070 > 2^1024 * 2^31 headroom.
const LIMBS: usize = 67;
/// Adds between normalisations: each moves a limb by < 2^32, so 2^30 of them stay < 2^62.
const ADDS_BEFORE_NORMALISE: u32 = 1 << 30;

/// The exact sum of the f64 values added (see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(into = "ExactSumRecord", from = "ExactSumRecord")]
pub struct ExactSum {
    limbs: [i64; LIMBS],
    /// Adds since the limbs were last normalised.
    pending: u32,
    /// The IEEE sum of the non-finite values added (None if none).
    special: Option<f64>,
}

impl Default for ExactSum {
    fn default() -> Self {
        Self::new()
    }
}

impl PartialEq for ExactSum {
    /// Equal exact values (and equal non-finite parts, NaN equal to NaN).
    fn eq(&self, other: &Self) -> bool {
        let same_special = match (self.special, other.special) {
            (None, None) => true,
            (Some(a), Some(b)) => a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            _ => false,
        };
        same_special && self.normalised().limbs == other.normalised().limbs
    }
}

impl ExactSum {
    /// Zero.
    pub fn new() -> Self {
        Self {
            limbs: [0; LIMBS],
            pending: 0,
            special: None,
        }
    }

    /// Add `value` exactly.
    #[inline]
    pub fn add(&mut self, value: f64) {
        if !value.is_finite() {
            self.special = Some(self.special.map_or(value, |s| s + value));
            return;
        }
        if value == 0.0 {
            return;
        }
        if self.pending >= ADDS_BEFORE_NORMALISE {
            self.normalise();
        }
        let bits = value.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as i64;
        let fraction = bits & ((1u64 << 52) - 1);
        // value = mantissa 2^(position - 1074), position = e + 1074 >= 0
        let (mantissa, position) = if biased == 0 {
            (fraction, 0i64)
        } else {
            (fraction | (1u64 << 52), biased - 1)
        };
        let limb = (position / 32) as usize;
        let shifted = (mantissa as u128) << (position % 32);
        let pieces = [
            (shifted & 0xffff_ffff) as i64,
            ((shifted >> 32) & 0xffff_ffff) as i64,
            (shifted >> 64) as i64,
        ];
        if value < 0.0 {
            for (k, p) in pieces.iter().enumerate() {
                self.limbs[limb + k] -= p;
            }
        } else {
            for (k, p) in pieces.iter().enumerate() {
                self.limbs[limb + k] += p;
            }
        }
        self.pending += 1;
    }

    /// Add every value of `other` (exact: the result is the sum of both multisets).
    pub fn merge(&mut self, other: &Self) {
        self.normalise();
        let o = other.normalised();
        for (a, b) in self.limbs.iter_mut().zip(o.limbs.iter()) {
            *a += b;
        }
        // both were normalised (limbs < 2^32 in magnitude): the sum counts as two adds
        self.pending = 2;
        self.special = match (self.special, other.special) {
            (None, s) | (s, None) => s,
            (Some(a), Some(b)) => Some(a + b),
        };
    }

    /// Propagate carries: limbs 0..LIMBS-2 in [0, 2^32), the top limb signed.
    fn normalise(&mut self) {
        for k in 0..LIMBS - 1 {
            let carry = self.limbs[k] >> 32; // floor division by 2^32
            self.limbs[k] -= carry << 32;
            self.limbs[k + 1] += carry;
        }
        self.pending = 0;
    }

    fn normalised(&self) -> Self {
        let mut c = self.clone();
        c.normalise();
        c
    }

    /// The sum correctly rounded to the nearest f64 (ties to even); +-inf beyond f64::MAX; the
    /// IEEE sum of the non-finite values if any was added.
    pub fn to_f64(&self) -> f64 {
        if let Some(s) = self.special {
            return s;
        }
        let mut c = self.normalised();
        let negative = c.limbs[LIMBS - 1] < 0;
        if negative {
            for l in c.limbs.iter_mut() {
                *l = -*l;
            }
            c.normalise();
        }
        // now every limb is in [0, 2^32): an unsigned integer in radix 2^32
        let Some(top) = c.limbs.iter().rposition(|&l| l != 0) else {
            return 0.0;
        };
        // the top three digits exactly, the rest as a sticky bit
        let low = top.saturating_sub(2);
        let mut head: u128 = 0;
        for k in (low..=top).rev() {
            head = (head << 32) | c.limbs[k] as u128;
        }
        let sticky = c.limbs[..low].iter().any(|&l| l != 0);
        // value = head 2^exponent (+ a sticky remainder below 2^exponent)
        let exponent = 32 * low as i64 - 1074;
        let bits = 128 - head.leading_zeros() as i64;
        let lead = exponent + bits - 1; // binary exponent of the leading bit
        // bits to drop so that the kept integer has 53 bits, or its unit is 2^-1074 (subnormal)
        let drop = if lead < -1022 {
            -1074 - exponent
        } else {
            bits - 53
        };
        let magnitude = if drop <= 0 {
            // exact: only possible when everything fits (no sticky bits below)
            libm::ldexp(head as f64, exponent as i32)
        } else {
            let drop = drop as u32;
            let kept = head >> drop;
            let rest = head & ((1u128 << drop) - 1);
            let half = 1u128 << (drop - 1);
            let up = rest > half || (rest == half && (sticky || kept & 1 == 1));
            let m = kept + up as u128; // <= 2^53, exactly representable
            libm::ldexp(m as f64, (exponent + drop as i64) as i32)
        };
        if negative { -magnitude } else { magnitude }
    }
}

/// The serialised form: the normalised limbs from the lowest non-zero one (most of the 67 are
/// zero for values of one scale), and the non-finite part.
#[derive(Serialize, Deserialize)]
struct ExactSumRecord {
    /// Index of the first limb stored.
    first_limb: usize,
    limbs: Vec<i64>,
    special: Option<f64>,
}

impl From<ExactSum> for ExactSumRecord {
    fn from(s: ExactSum) -> Self {
        let n = s.normalised();
        let first = n.limbs.iter().position(|&l| l != 0).unwrap_or(LIMBS);
        let last = n
            .limbs
            .iter()
            .rposition(|&l| l != 0)
            .map_or(first, |k| k + 1);
        Self {
            first_limb: first,
            limbs: n.limbs[first..last].to_vec(),
            special: s.special,
        }
    }
}

impl From<ExactSumRecord> for ExactSum {
    fn from(r: ExactSumRecord) -> Self {
        let mut s = ExactSum::new();
        // a malformed record (too many limbs) keeps what fits rather than panicking; a limb out of
        // the normalised range is normalised on the next add or merge
        for (k, l) in r.limbs.iter().enumerate() {
            if let Some(slot) = s.limbs.get_mut(r.first_limb + k) {
                *slot = *l;
            }
        }
        s.pending = 2;
        s.special = r.special;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::star_stream;
    use rand::RngExt;

    fn sum(values: &[f64]) -> f64 {
        let mut s = ExactSum::new();
        values.iter().for_each(|&v| s.add(v));
        s.to_f64()
    }

    #[test]
    fn integer_multiples_of_a_power_of_two_sum_exactly_then_round_once() {
        // k_i 2^-40 with random |k_i| < 2^62: the exact sum is (sum k_i) 2^-40, an i128, whose
        // conversion `as f64` is correctly rounded (ties to even); the sums exceed 2^53 so the
        // rounding is exercised, and signs are mixed so cancellation is too.
        let mut rng = star_stream(1, 0);
        let scale = 2f64.powi(-40);
        for trial in 0..200 {
            let n = 1 + trial * 7;
            let ks: Vec<i64> = (0..n)
                .map(|_| {
                    (rng.random::<u64>() >> 2) as i64 * if rng.random::<bool>() { 1 } else { -1 }
                })
                .collect();
            // each k_i needs at most 62 bits: k_i as f64 is exact only below 2^53, so use
            // multiples of 2^9 to keep every value exact
            let ks: Vec<i64> = ks.iter().map(|k| (k >> 9) << 9).collect();
            let values: Vec<f64> = ks.iter().map(|&k| k as f64 * scale).collect();
            let exact: i128 = ks.iter().map(|&k| k as i128).sum();
            assert_eq!(sum(&values), exact as f64 * scale, "trial {trial}");
        }
    }

    #[test]
    fn cancellation_and_extremes() {
        assert_eq!(sum(&[1e300, 1.0, -1e300]), 1.0);
        assert_eq!(sum(&[1e-300, 1e300, -1e300]), 1e-300);
        let tiny = f64::from_bits(1); // 2^-1074
        assert_eq!(sum(&[tiny, tiny, tiny]), 3.0 * tiny);
        assert_eq!(sum(&[f64::MAX, f64::MAX]), f64::INFINITY);
        assert_eq!(sum(&[f64::MAX, f64::MAX, -f64::MAX]), f64::MAX);
        assert_eq!(sum(&[-f64::MAX, -f64::MAX]), f64::NEG_INFINITY);
        // the doubles 0.1 + 0.2 - 0.3 sum exactly to 2^-55 (Python: Fraction(0.1) + Fraction(0.2) - Fraction(0.3))
        assert_eq!(sum(&[0.1, 0.2, -0.3]), 2f64.powi(-55));
        assert_eq!(sum(&[]), 0.0);
        assert!(sum(&[1.0, f64::NAN]).is_nan());
        assert!(sum(&[f64::INFINITY, f64::NEG_INFINITY]).is_nan());
        assert_eq!(sum(&[1.0, f64::INFINITY]), f64::INFINITY);
        // ties to even: 2^53 + 1 is halfway between 2^53 and 2^53 + 2
        assert_eq!(sum(&[2f64.powi(53), 1.0]), 2f64.powi(53));
        assert_eq!(
            sum(&[2f64.powi(53), 1.0, 2f64.powi(-60)]),
            2f64.powi(53) + 2.0
        );
        assert_eq!(sum(&[2f64.powi(53) + 2.0, 1.0]), 2f64.powi(53) + 4.0);
    }

    #[test]
    fn merges_in_any_grouping_give_the_same_bits() {
        // values of mixed scale and sign; random split points, partial sums merged in random
        // groupings, must give the one-pass bits (and differ from a naive sum, so the test sees
        // a grouping-dependent case)
        let mut rng = star_stream(2, 0);
        let values: Vec<f64> = (0..3000)
            .map(|_| {
                let e = rng.random_range(-30..30);
                (rng.random::<f64>() - 0.5) * 2f64.powi(e)
            })
            .collect();
        let whole = sum(&values);
        let mut naive_differs = false;
        for _ in 0..50 {
            let mut cuts: Vec<usize> = (0..rng.random_range(1..20))
                .map(|_| rng.random_range(0..values.len()))
                .collect();
            cuts.extend([0, values.len()]);
            cuts.sort_unstable();
            let mut parts: Vec<ExactSum> = cuts
                .windows(2)
                .map(|w| {
                    let mut s = ExactSum::new();
                    values[w[0]..w[1]].iter().for_each(|&v| s.add(v));
                    s
                })
                .collect();
            // merge random neighbours until one is left
            while parts.len() > 1 {
                let i = rng.random_range(0..parts.len() - 1);
                let right = parts.remove(i + 1);
                parts[i].merge(&right);
            }
            assert_eq!(parts[0].to_f64().to_bits(), whole.to_bits());
            let naive: f64 = cuts
                .windows(2)
                .map(|w| values[w[0]..w[1]].iter().sum::<f64>())
                .sum();
            naive_differs |= naive.to_bits() != whole.to_bits();
        }
        assert!(
            naive_differs,
            "no grouping changed the naive sum: weak test"
        );
    }

    #[test]
    fn many_adds_trigger_normalisation_without_overflow() {
        let mut s = ExactSum::new();
        s.pending = ADDS_BEFORE_NORMALISE - 3;
        // the limbs are zero, so pretending to be near the limit only forces a normalisation
        for _ in 0..10 {
            s.add(f64::MAX / 4.0);
        }
        assert_eq!(s.to_f64(), f64::INFINITY);
        let mut s = ExactSum::new();
        for _ in 0..10 {
            s.add(0.75);
            s.add(-0.25);
        }
        assert_eq!(s.to_f64(), 5.0);
    }

    #[test]
    fn serde_round_trip_keeps_the_value() {
        let mut s = ExactSum::new();
        for v in [1e-200, -3.5, 7e150, 1e-320, 2.0] {
            s.add(v);
        }
        let text = serde_json::to_string(&s).unwrap();
        let back: ExactSum = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.to_f64().to_bits(), s.to_f64().to_bits());
        let mut more = back.clone();
        more.add(-7e150);
        assert_eq!(more.to_f64(), 1e-200 - 3.5 + 2.0 + 1e-320);
    }
}

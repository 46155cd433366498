//! Random streams: one portable generator (PCG XSL RR 128/64, `rand_pcg::Pcg64`) per star.
//!
//! Derivation, so another program can reproduce any star's stream: with `seed` (u64) and
//! `star` (u64, the star's index in the ensemble),
//!
//! ```text
//! s0 = splitmix64(seed), s1 = splitmix64(s0)         // Steele, Lea & Flood (2014) finaliser
//! state     = (s0 as u128) << 64 | s1 as u128
//! increment = star as u128                           // the PCG stream selector
//! rng       = Pcg64::new(state, increment)
//! ```
//!
//! `Pcg64::new(state, stream)` (rand_pcg 0.10) sets the LCG increment to `2 * stream + 1` and
//! advances once, as the reference PCG `pcg64_srandom_r` does. Distinct stars therefore get
//! distinct LCG increments (statistically independent streams), independent of thread count.
//! The generator state is serialisable (`serde`), so a checkpoint can store it and a restart
//! continues the stream bit for bit.

pub use rand_pcg::Pcg64;

/// The 64-bit finaliser of SplitMix64 (Steele, Lea & Flood 2014; Vigna's `splitmix64.c`).
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The random stream of star number `star` in an ensemble run with `seed`.
pub fn star_stream(seed: u64, star: u64) -> Pcg64 {
    let s0 = splitmix64(seed);
    let s1 = splitmix64(s0);
    let state = ((s0 as u128) << 64) | s1 as u128;
    Pcg64::new(state, star as u128)
}

/// A stream for work that is not tied to a star (e.g. a validation draw), kept apart from every
/// star stream by using the top of the stream-selector range.
pub fn auxiliary_stream(seed: u64, purpose: u64) -> Pcg64 {
    star_stream(seed, u64::MAX - purpose)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(star_stream(7, 3), |r, _| Some(r.next_u64()))
            .collect();
        let b: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(star_stream(7, 3), |r, _| Some(r.next_u64()))
            .collect();
        let c: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(star_stream(7, 4), |r, _| Some(r.next_u64()))
            .collect();
        let d: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(star_stream(8, 3), |r, _| Some(r.next_u64()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}

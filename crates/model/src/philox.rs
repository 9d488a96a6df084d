//! Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11), the
//! counter-based generator shared by the CPU and the WGSL shaders (`shaders/philox.wgsl`): the
//! same (key, counter) gives the same four words on every engine and thread count.
//!
//! Monte Carlo draws are keyed by (seed, trial, draw): key = (seed low, seed high),
//! counter = (trial low, trial high, draw / 4, 0), word draw % 4.

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

#[inline(always)]
fn mulhilo(a: u32, b: u32) -> (u32, u32) {
    let p = a as u64 * b as u64;
    ((p >> 32) as u32, p as u32)
}

/// One Philox4x32 block with 10 rounds ([`philox4x32_10_lanes`] of one lane).
#[inline]
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    philox4x32_10_lanes(counter.map(|w| [w]), key).map(|[w]| w)
}

/// Philox4x32-10 of `N` counters side by side: `counter[w][j]` is word w of lane j's counter,
/// and so is the result. Written lane by lane so that the vectoriser maps the lanes to SIMD
/// lanes (32 x 32 -> 64-bit multiplies); each lane is [`philox4x32_10`] of its counter.
#[inline(always)]
pub fn philox4x32_10_lanes<const N: usize>(counter: [[u32; N]; 4], key: [u32; 2]) -> [[u32; N]; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let mut next = [[0u32; N]; 4];
        for j in 0..N {
            let (hi0, lo0) = mulhilo(M0, c[0][j]);
            let (hi1, lo1) = mulhilo(M1, c[2][j]);
            next[0][j] = hi1 ^ c[1][j] ^ k[0];
            next[1][j] = lo1;
            next[2][j] = hi0 ^ c[3][j] ^ k[1];
            next[3][j] = lo0;
        }
        c = next;
    }
    c
}

/// The key of a seed.
pub fn seed_key(seed: u64) -> [u32; 2] {
    [seed as u32, (seed >> 32) as u32]
}

/// The counter of block `block` of trial `trial`.
pub fn trial_counter(trial: u64, block: u32) -> [u32; 4] {
    [trial as u32, (trial >> 32) as u32, block, 0]
}

/// A u32 word to a uniform number in (0, 1): (x + 0.5) / 2^32 (never 0 or 1).
#[inline]
pub fn unit_f64(x: u32) -> f64 {
    (x as f64 + 0.5) * (1.0 / 4_294_967_296.0)
}

/// A u32 word to a uniform number in (0, 1) in f32, as the shaders map it (`unit_f32` of
/// `shaders/philox.wgsl`): the top 23 bits, (floor(x / 2^9) + 0.5) / 2^23, exact in f32 and
/// never 0 or 1; within 2^-24 of [`unit_f64`].
#[inline]
pub fn unit_f32(x: u32) -> f32 {
    ((x >> 9) as f32 + 0.5) * (1.0 / 8_388_608.0)
}

/// The draws of one trial, generated block by block.
#[derive(Debug, Clone)]
pub struct TrialStream {
    key: [u32; 2],
    trial: u64,
    block: u32,
    words: [u32; 4],
    next: usize,
}

impl TrialStream {
    /// The stream of `trial` under `seed`, from draw 0.
    pub fn new(seed: u64, trial: u64) -> TrialStream {
        TrialStream {
            key: seed_key(seed),
            trial,
            block: 0,
            words: [0; 4],
            next: 4,
        }
    }

    /// The next raw word.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if self.next == 4 {
            self.words = philox4x32_10(trial_counter(self.trial, self.block), self.key);
            self.block += 1;
            self.next = 0;
        }
        let w = self.words[self.next];
        self.next += 1;
        w
    }

    /// The next uniform in (0, 1).
    #[inline]
    pub fn next_unit(&mut self) -> f64 {
        unit_f64(self.next_u32())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lane form equals one call per lane, on counters that carry across every word.
    #[test]
    fn lanes_equal_single_calls() {
        let key = seed_key(0x0123_4567_89AB_CDEF);
        for t0 in [0u64, 0xFFFF_FFFC, u64::MAX - 7] {
            let counters: [[u32; 4]; 8] =
                std::array::from_fn(|j| trial_counter(t0.wrapping_add(j as u64), 5));
            let lanes: [[u32; 8]; 4] =
                std::array::from_fn(|w| std::array::from_fn(|j| counters[j][w]));
            let got = philox4x32_10_lanes(lanes, key);
            for (j, c) in counters.iter().enumerate() {
                let want = philox4x32_10(*c, key);
                for w in 0..4 {
                    assert_eq!(got[w][j], want[w], "t0 {t0} lane {j} word {w}");
                }
            }
        }
    }

    // Known-answer vectors of Random123 (kat_vectors, philox4x32_10).
    #[test]
    fn known_answers() {
        assert_eq!(
            philox4x32_10([0, 0, 0, 0], [0, 0]),
            [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]
        );
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0]
            ),
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]
        );
    }

    #[test]
    fn stream_matches_blocks() {
        let mut s = TrialStream::new(0x1234_5678_9abc_def0, 77);
        for b in 0..3u32 {
            let w = philox4x32_10(trial_counter(77, b), seed_key(0x1234_5678_9abc_def0));
            for x in w {
                assert_eq!(s.next_u32(), x);
            }
        }
    }
}

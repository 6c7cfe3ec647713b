//! Seeded random streams. A stream is keyed by (seed, domain, index): the ChaCha20 key is
//! derived from (seed, domain) by SplitMix64 and the index selects the ChaCha stream, so draw i
//! of a sweep is the same on any thread and in any order.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rand_distr::StandardNormal;

/// Domains keep generators with the same user seed independent of each other.
pub(crate) mod domain {
    pub const WHITE_NOISE: u64 = 0x5748_4954_454e_4f49; // "WHITENOI"
    pub const BAND_LIMITED: u64 = 0x4241_4e44_4c49_4d49;
    pub const BOUNDED: u64 = 0x424f_554e_4445_4452;
    pub const MULTISINE: u64 = 0x4d55_4c54_4953_494e;
    pub const SENSOR: u64 = 0x5345_4e53_4f52_4e4f;
    pub const PARAMETERS: u64 = 0x5041_5241_4d45_5445;
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The random stream for (seed, domain, index).
pub(crate) fn stream(seed: u64, domain: u64, index: u64) -> ChaCha20Rng {
    let mut key = [0u8; 32];
    let mut s = seed ^ domain.rotate_left(17);
    for chunk in key.chunks_mut(8) {
        s = splitmix64(s);
        chunk.copy_from_slice(&s.to_le_bytes());
    }
    let mut rng = ChaCha20Rng::from_seed(key);
    rng.set_stream(index);
    rng
}

pub(crate) fn normal(rng: &mut ChaCha20Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// Uniform on [-1, 1].
pub(crate) fn symmetric_unit(rng: &mut ChaCha20Rng) -> f64 {
    rng.random_range(-1.0..=1.0)
}

/// Uniform on [0, 2 pi).
pub(crate) fn phase(rng: &mut ChaCha20Rng) -> f64 {
    rng.random_range(0.0..std::f64::consts::TAU)
}

//! Random numbers from a hash of (pixel, sample, dimension, seed), not from a stream: every
//! pixel's samples are the same whatever thread renders it (pbrt-v4's
//! `Sampler::StartPixelSample`).
//!
//! The two dimensions that matter most get stratified samples instead: the position in
//! the pixel (antialiasing of the checker seen through the water) and the first water
//! hit's choice between reflection and refraction. Both come from the Sobol
//! (0, 2)-sequence, Owen-scrambled per pixel by hashing (Burley 2020, "Practical
//! hash-based Owen scrambling", JCGT 9(4)); the choice is its first dimension taken at a
//! shuffled index, so that it is stratified over the pixel's samples but independent of
//! the position. Any prefix of 2^k samples is stratified in every elementary interval
//! (pbrt-v4's `ZSobolSampler` and `PaddedSobolSampler` are built the same way).

/// A 64-bit mix (the splitmix64 finaliser).
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Laine and Karras' hash, as Burley (2020) uses it: `x + seed`, then four multiply-xor
/// rounds whose low bits depend only on lower bits of `x`.
#[inline]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Nested uniform (Owen) scrambling of a 32-bit fraction (Burley 2020, listing 4).
#[inline]
fn owen(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// Dimension 1 of the Sobol sequence (dimension 0 is `i.reverse_bits()`): direction
/// numbers of the primitive polynomial x + 1.
#[inline]
fn sobol_1(mut i: u32) -> u32 {
    let (mut v, mut x) = (1u32 << 31, 0u32);
    while i != 0 {
        if i & 1 != 0 {
            x ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    x
}

#[inline]
fn unit(x: u32) -> f32 {
    // 24 bits: every value is exact in f32 and below 1.
    (x >> 8) as f32 / (1u32 << 24) as f32
}

/// The stratified samples of one pixel: sample `s`'s position in the pixel and its first
/// reflect-or-refract choice, each in [0, 1).
pub struct PixelPattern {
    seeds: [u32; 4],
}

impl PixelPattern {
    pub fn new(pixel: u64, seed: u64) -> Self {
        let h = mix(mix(pixel ^ mix(seed ^ 0x5851_f42d_4c95_7f2d)));
        let g = mix(h);
        Self { seeds: [h as u32, (h >> 32) as u32, g as u32, (g >> 32) as u32] }
    }

    /// Sample `s`'s position in the pixel, (x, y) in [0, 1)^2.
    #[inline]
    pub fn position(&self, s: u32) -> (f32, f32) {
        (unit(owen(s.reverse_bits(), self.seeds[0])), unit(owen(sobol_1(s), self.seeds[1])))
    }

    /// Sample `s`'s number for the first water hit's choice, in [0, 1).
    #[inline]
    pub fn first_choice(&self, s: u32) -> f32 {
        let shuffled = owen(s, self.seeds[2]);
        unit(owen(shuffled.reverse_bits(), self.seeds[3]))
    }
}

/// The random numbers of one pixel sample.
pub struct PixelSampler {
    state: u64,
    dim: u64,
}

impl PixelSampler {
    pub fn new(pixel: u64, sample: u64, seed: u64) -> Self {
        Self { state: mix(mix(pixel ^ mix(seed)) ^ sample.wrapping_mul(0x9e37_79b9_7f4a_7c15)), dim: 0 }
    }

    /// The next uniform number in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        self.dim += 1;
        let v = mix(self.state ^ self.dim.wrapping_mul(0xd6e8_feb8_6659_fd93));
        (v >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_mean_and_range() {
        let mut s = PixelSampler::new(7, 3, 1);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let v = s.uniform();
            assert!((0.0..1.0).contains(&v));
            sum += v as f64;
        }
        assert!((sum / n as f64 - 0.5).abs() < 0.005);
    }

    /// The first 2^k positions of a pixel put one sample in each of the 2^k elementary
    /// intervals of every shape (the (0, 2)-net property, kept by Owen scrambling), and
    /// the first choices one in each of 2^k equal slices of [0, 1).
    #[test]
    fn patterns_are_stratified() {
        for pixel in [0u64, 17, 123_456] {
            let p = PixelPattern::new(pixel, 3);
            for k in [2u32, 3, 4] {
                let n = 1u32 << k;
                for a in 0..=k {
                    let (nx, ny) = (1u32 << a, 1u32 << (k - a));
                    let mut hit = vec![false; n as usize];
                    for s in 0..n {
                        let (x, y) = p.position(s);
                        let cell = (x * nx as f32) as u32 + nx * (y * ny as f32) as u32;
                        assert!(!hit[cell as usize], "pixel {pixel}, {n} samples, {nx} x {ny} intervals: two in one");
                        hit[cell as usize] = true;
                    }
                }
                let mut slice = vec![false; n as usize];
                for s in 0..n {
                    let c = (p.first_choice(s) * n as f32) as usize;
                    assert!(!slice[c], "pixel {pixel}, {n} choices: two in one slice");
                    slice[c] = true;
                }
            }
        }
    }

    #[test]
    fn same_inputs_same_numbers() {
        let a: Vec<f32> = { let mut s = PixelSampler::new(1, 2, 3); (0..5).map(|_| s.uniform()).collect() };
        let b: Vec<f32> = { let mut s = PixelSampler::new(1, 2, 3); (0..5).map(|_| s.uniform()).collect() };
        let c: Vec<f32> = { let mut s = PixelSampler::new(1, 3, 3); (0..5).map(|_| s.uniform()).collect() };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}

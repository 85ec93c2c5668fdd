//! Random numbers from a hash of (pixel, sample, dimension, seed), not from a stream: every
//! pixel's samples are the same whatever thread renders it (pbrt-v4's
//! `Sampler::StartPixelSample`).

/// A 64-bit mix (the splitmix64 finaliser).
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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

    #[test]
    fn same_inputs_same_numbers() {
        let a: Vec<f32> = { let mut s = PixelSampler::new(1, 2, 3); (0..5).map(|_| s.uniform()).collect() };
        let b: Vec<f32> = { let mut s = PixelSampler::new(1, 2, 3); (0..5).map(|_| s.uniform()).collect() };
        let c: Vec<f32> = { let mut s = PixelSampler::new(1, 3, 3); (0..5).map(|_| s.uniform()).collect() };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}

//! The one deterministic generator of the builder (SplitMix64, Steele, Lea and Flood 2014):
//! palm-neighbourhood samples, the fitter's sample points and the test meshes' jitter all
//! draw from it, so a seed means the same stream everywhere.

use nalgebra::Point3;

/// SplitMix64: 64-bit state, one add and three xor-shift-multiplies per draw.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform in the axis-aligned box [lo, hi), x drawn first, then y, then z: the
    /// Monte-Carlo volume estimates sample their bounding box with it.
    pub fn in_box(&mut self, lo: &Point3<f64>, hi: &Point3<f64>) -> Point3<f64> {
        Point3::new(
            self.uniform(lo.x, hi.x),
            self.uniform(lo.y, hi.y),
            self.uniform(lo.z, hi.z),
        )
    }
}

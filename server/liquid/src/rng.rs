//! A small seeded generator for emission jitter: SplitMix64, which is fast, has no state
//! beyond one word, and gives the same stream on every platform (determinism), and standard
//! normals from it by the ziggurat method, which draws one word per normal nearly always.

use std::sync::OnceLock;

#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
    /// The ziggurat's tables, looked up once.
    ziggurat: &'static Ziggurat,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 {
            state: seed,
            ziggurat: ziggurat(),
        }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1): never exactly 0, so `ln` below is finite.
    pub fn next_open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal (Marsaglia and Tsang's ziggurat, in Doornik's form): one word picks
    /// a layer (its low 8 bits) and a point across it (its high 52 bits, signed); a point
    /// within the part of the layer wholly under the curve, which is nearly every point, is
    /// the answer. Otherwise the point is kept with the probability that it lies under the
    /// curve, or the base layer's tail is drawn beyond `R`, and else a new word is drawn.
    pub fn next_normal(&mut self) -> f64 {
        let Ziggurat { x, f } = self.ziggurat;
        loop {
            let bits = self.next_u64();
            let layer = (bits & 0xff) as usize;
            // Uniform in [-1, 1) from the high 52 bits: [1, 2) by the exponent, then stretched.
            let u = 2.0 * f64::from_bits((bits >> 12) | 0x3ff0_0000_0000_0000) - 3.0;
            let point = u * x[layer];
            if point.abs() < x[layer + 1] {
                return point;
            }
            if layer == 0 {
                return self.normal_tail(u < 0.0);
            }
            if f[layer + 1] + (f[layer] - f[layer + 1]) * self.next_open01() < density(point) {
                return point;
            }
        }
    }

    /// A normal beyond `R` (below `-R` when `negative`), by Marsaglia's tail method.
    fn normal_tail(&mut self, negative: bool) -> f64 {
        loop {
            let x = -self.next_open01().ln() / ZIGGURAT_R;
            let y = -self.next_open01().ln();
            if 2.0 * y >= x * x {
                return if negative {
                    -ZIGGURAT_R - x
                } else {
                    ZIGGURAT_R + x
                };
            }
        }
    }
}

/// The normal density without its constant factor.
fn density(x: f64) -> f64 {
    (-0.5 * x * x).exp()
}

/// Layers of the ziggurat, and where its base layer's tail starts, for 256 layers of equal
/// area `ZIGGURAT_V` under `density`.
const LAYERS: usize = 256;
const ZIGGURAT_R: f64 = 3.654_152_885_361_009;
const ZIGGURAT_V: f64 = 0.004_928_673_233_99;

/// The layers' right edges `x` (falling from the base layer's stretched width to 0) and the
/// density there.
struct Ziggurat {
    x: [f64; LAYERS + 1],
    f: [f64; LAYERS + 1],
}

impl std::fmt::Debug for Ziggurat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Ziggurat({LAYERS} layers)")
    }
}

/// The tables, worked out once: each layer's top edge is where the density has grown by the
/// layer's area over its width.
fn ziggurat() -> &'static Ziggurat {
    static TABLES: OnceLock<Ziggurat> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut x = [0.0; LAYERS + 1];
        x[0] = ZIGGURAT_V / density(ZIGGURAT_R);
        x[1] = ZIGGURAT_R;
        for i in 1..LAYERS - 1 {
            x[i + 1] = (-2.0 * (density(x[i]) + ZIGGURAT_V / x[i]).ln()).sqrt();
        }
        let f = x.map(density);
        Ziggurat { x, f }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_gives_same_stream() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
            assert_eq!(a.next_normal().to_bits(), b.next_normal().to_bits());
        }
    }

    #[test]
    fn the_ziggurat_tables_are_those_of_256_layers() {
        let Ziggurat { x, f } = ziggurat();
        // Published with the method (Doornik 2005; as in rand_distr's tables).
        assert!((x[0] - 3.910_757_959_537_09).abs() < 1e-12, "{}", x[0]);
        assert!((x[2] - 3.449_278_298_560_964).abs() < 1e-12, "{}", x[2]);
        assert!(
            (x[255] - 0.215_241_895_913_273_8).abs() < 1e-9,
            "{}",
            x[255]
        );
        assert_eq!((x[256], f[256]), (0.0, 1.0));
        assert!(x.windows(2).all(|w| w[0] > w[1]));
    }

    #[test]
    fn normals_are_standard_normal_in_the_body_and_the_tails() {
        let mut rng = SplitMix64::new(3);
        let n = 400_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        let mut within = [0usize; 3];
        let mut beyond_r = 0;
        for _ in 0..n {
            let x = rng.next_normal();
            sum += x;
            sum_sq += x * x;
            for (k, count) in within.iter_mut().enumerate() {
                *count += usize::from(x.abs() < (k + 1) as f64);
            }
            beyond_r += usize::from(x.abs() > ZIGGURAT_R);
        }
        let mean = sum / n as f64;
        let variance = sum_sq / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((variance - 1.0).abs() < 0.01, "variance {variance}");
        // P(|x| < 1), P(|x| < 2), P(|x| < 3) of the standard normal, to about 5 standard errors.
        for (count, p) in within.iter().zip([0.682_689, 0.954_500, 0.997_300]) {
            let got = *count as f64 / n as f64;
            assert!(
                (got - p).abs() < 5.0 * (p * (1.0 - p) / n as f64).sqrt(),
                "{got} vs {p}"
            );
        }
        // P(|x| > R) = 2.58e-4: about 103 of 400,000, drawn by the tail method.
        assert!((60..150).contains(&beyond_r), "{beyond_r} beyond R");
    }
}

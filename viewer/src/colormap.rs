//! Colour scales for scalar fields (speed, diameter): perceptually uniform viridis, so that
//! equal steps in value look like equal steps in colour, as in ParaView's default maps.

/// Viridis sampled at nine equidistant points (matplotlib's table), interpolated linearly.
const VIRIDIS: [[f32; 3]; 9] = [
    [0.267_004, 0.004_874, 0.329_415],
    [0.278_826, 0.175_490, 0.483_397],
    [0.229_739, 0.322_361, 0.545_706],
    [0.172_719, 0.448_791, 0.557_885],
    [0.127_568, 0.566_949, 0.550_556],
    [0.157_851, 0.683_765, 0.501_686],
    [0.369_214, 0.788_888, 0.382_914],
    [0.678_489, 0.863_742, 0.189_503],
    [0.993_248, 0.906_157, 0.143_936],
];

/// A linear map of `[min, max]` onto viridis; values outside are clamped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorScale {
    pub min: f64,
    pub max: f64,
}

impl ColorScale {
    /// A scale over `[min, max]`; a degenerate range maps everything to the low colour.
    pub fn new(min: f64, max: f64) -> ColorScale {
        ColorScale { min, max }
    }

    /// The RGBA colour of `value`.
    pub fn color(&self, value: f64) -> [u8; 4] {
        let span = self.max - self.min;
        let t = if span > 0.0 && value.is_finite() {
            ((value - self.min) / span).clamp(0.0, 1.0) as f32
        } else {
            0.0
        };
        let x = t * (VIRIDIS.len() - 1) as f32;
        let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
        let f = x - i as f32;
        let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
        let channel = |k: usize| ((a[k] + f * (b[k] - a[k])) * 255.0).round() as u8;
        [channel(0), channel(1), channel(2), 255]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_clamping_follow_the_table() {
        let s = ColorScale::new(0.0, 10.0);
        assert_eq!(s.color(0.0), [68, 1, 84, 255]);
        assert_eq!(s.color(10.0), [253, 231, 37, 255]);
        assert_eq!(s.color(-5.0), s.color(0.0));
        assert_eq!(s.color(50.0), s.color(10.0));
        assert_eq!(s.color(f64::NAN), s.color(0.0));
        // The midpoint is the table's middle sample.
        assert_eq!(s.color(5.0), [33, 145, 140, 255]);
    }

    #[test]
    fn brightness_grows_monotonically() {
        let s = ColorScale::new(1.0, 2.0);
        let luma = |c: [u8; 4]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let samples: Vec<f64> = (0..=100)
            .map(|i| luma(s.color(1.0 + i as f64 / 100.0)))
            .collect();
        assert!(
            samples.windows(2).all(|w| w[1] >= w[0] - 0.5),
            "{samples:?}"
        );
    }
}

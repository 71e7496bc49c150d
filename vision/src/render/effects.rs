//! What the camera adds to the scene's colours: lighting, sensor noise and motion blur.
//!
//! - Lighting: one factor per frame in [`LIGHTING`], multiplying every material's shade (the
//!   product clamped to the calibration's 0.8–1.05). [`lighting`] is a slow, seeded drift: two
//!   sines of 37 s and 11 s periods with seeded phases.
//! - Noise: a texture of Gaussian samples (σ = [`NOISE_SIGMA`] levels, clamped at 3σ) made once
//!   from a fixed seed; each frame row adds it from a seeded random offset, as two saturating
//!   byte operations (positive and negative parts), to every Y, U and V byte.
//! - Motion blur: a horizontal box filter of the smear's width in pixels ([`smear`]: the
//!   exposure times how fast the image moves, from the turn rate and the sideways walking
//!   speed), applied where the colour changes.
//!
//! Guarantees: deterministic for the seeds; no allocation after construction.

/// Range of the lighting factor.
pub const LIGHTING: [f64; 2] = [0.94, 1.05];
/// σ of the sensor noise per byte, levels (the default calibration covers σ = 4).
pub const NOISE_SIGMA: f64 = 3.0;
/// Exposure time of a frame, s (for the motion blur).
pub const EXPOSURE: f64 = 0.01;

/// What the camera does to one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    /// The light level (see [`LIGHTING`]); 1 is the palette.
    pub lighting: f64,
    /// Horizontal motion smear, pixels (below 2: none).
    pub blur: f64,
    /// Whether to add sensor noise, and the frame's noise seed.
    pub noisy: bool,
    pub noise_seed: u64,
}

impl Effects {
    /// No lighting change, blur or noise.
    pub const CLEAN: Effects = Effects { lighting: 1.0, blur: 0.0, noisy: false, noise_seed: 0 };
}

/// The light level at time `t` (s) for the lighting seed `seed`: a slow drift within [`LIGHTING`].
pub fn lighting(seed: u64, t: f64) -> f64 {
    let mut rng = SplitMix::new(seed);
    let (p1, p2) = (rng.uniform() * std::f64::consts::TAU, rng.uniform() * std::f64::consts::TAU);
    let mid = 0.5 * (LIGHTING[0] + LIGHTING[1]);
    let half = 0.5 * (LIGHTING[1] - LIGHTING[0]);
    let wave =
        0.7 * (std::f64::consts::TAU * t / 37.0 + p1).sin() + 0.3 * (std::f64::consts::TAU * t / 11.0 + p2).sin();
    (mid + half * wave).clamp(LIGHTING[0], LIGHTING[1])
}

/// The horizontal smear, pixels, of a camera with `fx` pixels per radian on a robot turning at
/// `turn_rate` (rad/s) and walking sideways at `sideways` (m/s): what a point 1 m away sweeps
/// during [`EXPOSURE`].
pub fn smear(fx: f64, turn_rate: f64, sideways: f64) -> f64 {
    EXPOSURE * fx * (turn_rate.abs() + sideways.abs())
}

/// splitmix64: the small deterministic generator of the effects (and of `synth.rs`).
#[derive(Clone, Debug)]
pub struct SplitMix(u64);

impl SplitMix {
    pub fn new(seed: u64) -> SplitMix {
        SplitMix(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn byte(&mut self) -> u8 {
        (self.next_u64() >> 56) as u8
    }

    /// A standard normal sample (Box–Muller).
    pub fn gaussian(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Length of the noise texture's random start range, bytes.
const NOISE_SPAN: usize = 1 << 16;
/// Longest row the texture serves, bytes (a row of 2048 pixels).
const MAX_ROW: usize = 4096;

/// Gaussian noise as positive and negative byte parts.
#[derive(Debug)]
pub struct NoiseTexture {
    plus: Vec<u8>,
    minus: Vec<u8>,
}

impl NoiseTexture {
    /// Samples of N(0, σ²), rounded and clamped to ±3σ, from a fixed seed.
    pub fn new(sigma: f64) -> NoiseTexture {
        let mut rng = SplitMix::new(0x6E62_685F_6E6F_6973);
        let (mut plus, mut minus) = (vec![0; NOISE_SPAN + MAX_ROW], vec![0; NOISE_SPAN + MAX_ROW]);
        for (p, m) in plus.iter_mut().zip(minus.iter_mut()) {
            let n = (sigma * rng.gaussian()).round().clamp(-3.0 * sigma, 3.0 * sigma);
            *p = n.max(0.0) as u8;
            *m = (-n).max(0.0) as u8;
        }
        NoiseTexture { plus, minus }
    }

    /// `out = clean + noise`, saturating, with the texture read from `offset`; rows longer than
    /// 4096 bytes get noise on their first 4096 bytes only.
    pub fn add(&self, clean: &[u8], out: &mut [u8], offset: usize) {
        let len = clean.len().min(out.len());
        let n = len.min(MAX_ROW);
        let at = offset % NOISE_SPAN;
        let (plus, minus) = (&self.plus[at..at + n], &self.minus[at..at + n]);
        for (((o, &c), &p), &m) in out[..n].iter_mut().zip(&clean[..n]).zip(plus).zip(minus) {
            *o = c.saturating_add(p).saturating_sub(m);
        }
        out[n..len].copy_from_slice(&clean[n..len]);
    }
}

/// Seeded random row offsets into the noise texture.
pub struct RowOffsets(SplitMix);

impl RowOffsets {
    pub fn new(seed: u64) -> RowOffsets {
        RowOffsets(SplitMix::new(seed))
    }

    pub fn next_offset(&mut self) -> usize {
        (self.0.next_u64() >> 40) as usize
    }
}

/// A horizontal box filter of `k` pixels on the YUYV row `src`, written to `dst` for the pixels
/// `x0..x1`: each luma is the mean of the `k` lumas around it, each pair's chroma the mean of the
/// `k / 2` pairs around it (at least one); windows are cut at the row's ends. Running sums: a
/// constant cost per pixel whatever `k`.
pub fn box_filter(src: &[u8], dst: &mut [u8], x0: usize, x1: usize, k: usize) {
    let width = src.len() / 2;
    slide(src, dst, 0, 2, x0, x1.min(width), k, width);
    let (pairs, kp) = (width / 2, (k / 2).max(1));
    let (p0, p1) = (x0 / 2, x1.div_ceil(2).min(pairs));
    slide(src, dst, 1, 4, p0, p1, kp, pairs);
    slide(src, dst, 3, 4, p0, p1, kp, pairs);
}

/// For each `x` in `x0..x1`, `dst[first + stride·x]` = the rounded mean of `src[first +
/// stride·i]` over the window `x − k/2 .. x − k/2 + k` cut to `0..len`.
#[allow(clippy::too_many_arguments)]
fn slide(src: &[u8], dst: &mut [u8], first: usize, stride: usize, x0: usize, x1: usize, k: usize, len: usize) {
    if x0 >= x1 {
        return;
    }
    let half = k / 2;
    let at = |i: usize| u32::from(src[first + stride * i]);
    let (mut a, mut b) = (x0.saturating_sub(half), (x0 + k - half).min(len));
    let mut sum: u32 = (a..b).map(at).sum();
    for x in x0..x1 {
        // The window moves by at most one at each end per pixel.
        let (na, nb) = (x.saturating_sub(half), (x + k - half).min(len));
        if na > a {
            sum -= at(a);
            a = na;
        }
        if nb > b {
            sum += at(b);
            b = nb;
        }
        let n = (b - a) as u32;
        dst[first + stride * x] = ((sum + n / 2) / n) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_texture_has_its_sigma_and_saturates() {
        let t = NoiseTexture::new(3.0);
        let n = t.plus.len() as f64;
        let mean: f64 = t.plus.iter().zip(&t.minus).map(|(&p, &m)| f64::from(p) - f64::from(m)).sum::<f64>() / n;
        let var: f64 =
            t.plus.iter().zip(&t.minus).map(|(&p, &m)| (f64::from(p) - f64::from(m) - mean).powi(2)).sum::<f64>() / n;
        assert!(mean.abs() < 0.05 && (var.sqrt() - 3.0).abs() < 0.1, "mean {mean}, σ {}", var.sqrt());
        let (clean, mut out) = ([0u8, 255, 128, 128], [0u8; 4]);
        t.add(&clean, &mut out, 12345);
        assert!(out.iter().zip(&clean).all(|(o, c)| (i32::from(*o) - i32::from(*c)).abs() <= 9));
    }

    #[test]
    fn lighting_drifts_slowly_within_its_range() {
        let values: Vec<f64> = (0..2000).map(|i| lighting(7, i as f64 * 0.05)).collect();
        assert!(values.iter().all(|l| (LIGHTING[0]..=LIGHTING[1]).contains(l)));
        let largest_step = values.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
        assert!(largest_step < 0.002, "{largest_step}");
        assert!(values.iter().cloned().fold(0.0, f64::max) - values.iter().cloned().fold(2.0, f64::min) > 0.05);
        assert_ne!(lighting(7, 3.0), lighting(8, 3.0));
    }

    #[test]
    fn the_box_filter_ramps_an_edge() {
        // 16 pixels: dark then bright luma, chroma 128.
        let mut src = vec![128u8; 32];
        for x in 0..16 {
            src[2 * x] = if x < 8 { 0 } else { 200 };
        }
        let mut dst = src.clone();
        box_filter(&src, &mut dst, 0, 16, 4);
        let lumas: Vec<u8> = (0..16).map(|x| dst[2 * x]).collect();
        assert_eq!(&lumas[..7], &[0; 7]);
        assert_eq!(&lumas[7..10], &[50, 100, 150]);
        assert_eq!(&lumas[10..], &[200; 6]);
        assert_eq!(smear(307.76, 1.0, 0.0).round(), 3.0);
    }
}

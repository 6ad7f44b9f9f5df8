//! Images as the servers read them: RGB as JPEG, depth as a 16-bit grayscale PNG of metres × 10000 (InternNav
//! divides by 10000 after `convert('I')`), clipped to 0–65535, so depths past 6.5535 m saturate.

/// Depth PNG scale [units per metre].
pub const DEPTH_PNG_UNITS_PER_M: f32 = 10_000.0;

/// `rgb` (H×W×3, row-major) as a baseline JPEG at `quality` (1–100), chroma subsampled 4:2:0.
///
/// 4:2:0 is what PIL's `Image.save(..., "JPEG")` and OpenCV's `imencode` write by default, so the servers see the
/// JPEGs their own Python clients send; it also encodes in about 60 % of the time of 4:4:4.
pub fn jpeg(rgb: &[u8], width: u32, height: u32, quality: u8) -> Result<Vec<u8>, String> {
    let (w, h) = (dims(width)?, dims(height)?);
    let mut out = Vec::with_capacity(rgb.len() / 8);
    let mut encoder = jpeg_encoder::Encoder::new(&mut out, quality);
    encoder.set_sampling_factor(jpeg_encoder::SamplingFactor::F_2_2);
    encoder
        .encode(rgb, w, h, jpeg_encoder::ColorType::Rgb)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

fn dims(side: u32) -> Result<u16, String> {
    u16::try_from(side).map_err(|_| format!("image side {side} px is too large for JPEG"))
}

/// Encodes depth images as 16-bit grayscale PNGs, keeping its 2 bytes-a-pixel sample buffer between frames (a
/// fresh one at 640×480 is 600 KiB of new pages every decision).
#[derive(Debug, Default)]
pub struct DepthPngEncoder {
    samples: Vec<u8>,
}

impl DepthPngEncoder {
    /// `depth_m` (H×W, row-major, metres) as a 16-bit grayscale PNG of round(metres × 10000), clipped to 0–65535
    /// (non-finite depths become 0, "no reading").
    pub fn encode(&mut self, depth_m: &[f32], width: u32, height: u32) -> Result<Vec<u8>, String> {
        if depth_m.len() != width as usize * height as usize {
            return Err(format!(
                "depth has {} values for a {width}x{height} image",
                depth_m.len()
            ));
        }
        self.samples.resize(2 * depth_m.len(), 0);
        for (sample, &d) in self.samples.chunks_exact_mut(2).zip(depth_m) {
            // PNG stores 16-bit samples big-endian.
            sample.copy_from_slice(&depth_units(d).to_be_bytes());
        }
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Sixteen);
        // Fast compression: the PNG is on the critical path of every decision, loopback bandwidth is not.
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer
            .write_image_data(&self.samples)
            .map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
        Ok(out)
    }
}

/// round(metres × 10000) clipped to 0–65535, 0 for a non-finite depth.
///
/// Rounds half away from zero exactly as `f32::round` does, without it: `round` is a libm call per pixel that
/// cost half the PNG's time at 640×480. The clamped product is ≥ 0, so its fraction (itself less its truncation)
/// is exact in f32 and comparing that with 0.5 rounds without error.
#[inline]
fn depth_units(depth_m: f32) -> u16 {
    let units = (depth_m * DEPTH_PNG_UNITS_PER_M).clamp(0.0, 65_535.0);
    // `as` saturates and maps NaN to 0; in 0–65535 it truncates.
    let whole = units as u16;
    let half_up = u16::from(units - f32::from(whole) >= 0.5);
    if depth_m.is_finite() {
        whole + half_up
    } else {
        0
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn depth_png_round_trips_to_a_tenth_of_a_millimetre_and_saturates() {
        let depth = [0.5f32, 1.23456, 6.5, 9.0, f32::NAN, 0.0];
        let bytes = DepthPngEncoder::default().encode(&depth, 3, 2).unwrap();
        let mut reader = png::Decoder::new(&bytes[..]).read_info().unwrap();
        let mut buf = vec![0u8; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(info.bit_depth, png::BitDepth::Sixteen);
        let back: Vec<f32> = buf[..info.buffer_size()]
            .chunks_exact(2)
            .map(|b| f32::from(u16::from_be_bytes([b[0], b[1]])) / DEPTH_PNG_UNITS_PER_M)
            .collect();
        for (d, b) in depth[..3].iter().zip(&back) {
            assert!((d - b).abs() <= 0.5e-4 + 1e-6, "{d} -> {b}");
        }
        assert_eq!(back[3], 6.5535);
        assert_eq!(back[4], 0.0);
        assert!(DepthPngEncoder::default()
            .encode(&depth, 4, 2)
            .unwrap_err()
            .contains("6 values"));
    }

    /// The reference the PNG's units are defined by.
    fn units_by_round(d: f32) -> u16 {
        if d.is_finite() {
            (d * DEPTH_PNG_UNITS_PER_M).round().clamp(0.0, 65_535.0) as u16
        } else {
            0
        }
    }

    #[test]
    fn depth_units_round_as_f32_round_does_at_every_half_unit() {
        let special = [
            0.0f32,
            -0.0,
            0.499_999_97,
            0.5,
            0.000_05,
            0.000_049_99,
            0.000_15,
            1e-30,
            -1.0,
            6.5535,
            6.553_55,
            7.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            f32::MIN_POSITIVE,
        ];
        for d in special {
            assert_eq!(depth_units(d), units_by_round(d), "{d:e}");
        }
        // Every half unit from 0 to past the clip, and the four floats either side of it.
        for k in 0..66_000u32 {
            let half = (k as f32 + 0.5) / DEPTH_PNG_UNITS_PER_M;
            for offset in -4i32..=4 {
                let d = f32::from_bits(half.to_bits().wrapping_add_signed(offset));
                assert_eq!(depth_units(d), units_by_round(d), "{d:e} (k = {k})");
            }
        }
    }

    #[test]
    fn a_reused_encoder_writes_the_bytes_a_fresh_one_does() {
        let first: Vec<f32> = (0..12).map(|i| 0.37 * i as f32).collect();
        let second: Vec<f32> = (0..6).map(|i| 1.0 + 0.1 * i as f32).collect();
        let mut encoder = DepthPngEncoder::default();
        assert_eq!(
            encoder.encode(&first, 4, 3).unwrap(),
            DepthPngEncoder::default().encode(&first, 4, 3).unwrap()
        );
        // A smaller frame after a larger one: no stale samples.
        assert_eq!(
            encoder.encode(&second, 3, 2).unwrap(),
            DepthPngEncoder::default().encode(&second, 3, 2).unwrap()
        );
    }
}

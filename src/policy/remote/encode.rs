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

/// `depth_m` (H×W, row-major, metres) as a 16-bit grayscale PNG of round(metres × 10000), clipped to 0–65535
/// (non-finite depths become 0, "no reading").
pub fn depth_png(depth_m: &[f32], width: u32, height: u32) -> Result<Vec<u8>, String> {
    if depth_m.len() != width as usize * height as usize {
        return Err(format!(
            "depth has {} values for a {width}x{height} image",
            depth_m.len()
        ));
    }
    let mut samples = Vec::with_capacity(2 * depth_m.len());
    for &d in depth_m {
        let units = if d.is_finite() {
            (d * DEPTH_PNG_UNITS_PER_M).round().clamp(0.0, 65_535.0) as u16
        } else {
            0
        };
        // PNG stores 16-bit samples big-endian.
        samples.extend_from_slice(&units.to_be_bytes());
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Sixteen);
    // Fast compression: the PNG is on the critical path of every decision, loopback bandwidth is not.
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer
        .write_image_data(&samples)
        .map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn depth_png_round_trips_to_a_tenth_of_a_millimetre_and_saturates() {
        let depth = [0.5f32, 1.23456, 6.5, 9.0, f32::NAN, 0.0];
        let bytes = depth_png(&depth, 3, 2).unwrap();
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
        assert!(depth_png(&depth, 4, 2).unwrap_err().contains("6 values"));
    }
}

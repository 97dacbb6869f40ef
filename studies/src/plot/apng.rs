//! PNG and animated PNG (APNG) encoding of RGB frames, by the `png` crate (the encoder that
//! plotters' bitmap backend already pulls in). One frame is a plain PNG; several are an APNG
//! that loops forever, which every current browser shows as an animation and a viewer
//! without APNG support shows as its first frame.

/// Encodes `frames` (RGB, 8 bits a channel, each `size.0 x size.1`) as a PNG, animated at
/// `delay_ms` per frame when there are several.
pub fn encode(size: (u32, u32), frames: &[Vec<u8>], delay_ms: u16) -> Result<Vec<u8>, String> {
    let e = |e: png::EncodingError| format!("PNG encoding: {e}");
    let want = 3 * size.0 as usize * size.1 as usize;
    if frames.is_empty() || frames.iter().any(|f| f.len() != want) {
        return Err(format!(
            "PNG encoding: expected at least one frame of {want} bytes ({} x {} RGB)",
            size.0, size.1
        ));
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        if frames.len() > 1 {
            let n = u32::try_from(frames.len()).map_err(|_| "too many frames".to_string())?;
            enc.set_animated(n, 0).map_err(e)?;
            enc.set_frame_delay(delay_ms, 1000).map_err(e)?;
        }
        let mut w = enc.write_header().map_err(e)?;
        for f in frames {
            w.write_image_data(f).map_err(e)?;
        }
        w.finish().map_err(e)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::encode;

    /// Two 2 x 1 frames decode back to their pixels, as an animation of two frames.
    #[test]
    fn frames_round_trip() {
        let frames = vec![vec![255, 0, 0, 0, 255, 0], vec![0, 0, 255, 9, 9, 9]];
        let bytes = encode((2, 1), &frames, 100).unwrap();
        let mut dec = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        assert_eq!(dec.info().animation_control().unwrap().num_frames, 2);
        let mut buf = vec![0; dec.output_buffer_size()];
        for f in &frames {
            let info = dec.next_frame(&mut buf).unwrap();
            assert_eq!(&buf[..info.buffer_size()], &f[..]);
        }
        assert!(encode((2, 1), &[vec![0; 5]], 0).is_err());
    }
}

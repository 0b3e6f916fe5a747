//! PNG encoding of RGBA pixels with the resolution (pHYs) and text metadata chunks.

use super::{Bitmap, MM_PER_INCH};

/// The rendered figure as an 8-bit RGBA PNG carrying `dpi` (pHYs, in pixels per metre) and
/// one text chunk per `(keyword, text)` pair; see [`png_rgba`].
pub fn png_bytes(image: &Bitmap, dpi: Option<f64>, text: &[(&str, &str)]) -> Vec<u8> {
    png_rgba(image.width(), image.height(), image.pixels(), dpi, text)
}

/// `w` x `h` RGBA8 pixels (row-major, top row first; missing bytes are transparent) as a
/// PNG, with the resolution `dpi` if given and one text chunk per `(keyword, text)` pair:
/// tEXt for ASCII text, iTXt (UTF-8) otherwise. Keywords are made valid for PNG (printable
/// Latin-1 without leading, trailing or double spaces, 1 to 79 characters, "Comment" if
/// nothing is left) and NUL characters in texts become '?', so encoding cannot fail.
pub fn png_rgba(w: u32, h: u32, rgba: &[u8], dpi: Option<f64>, text: &[(&str, &str)]) -> Vec<u8> {
    let (w, h) = (w.max(1), h.max(1));
    let mut data = rgba.to_vec();
    data.resize(4 * w as usize * h as usize, 0);
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    if let Some(dpi) = dpi.filter(|d| d.is_finite() && *d > 0.0) {
        let per_metre = (dpi / MM_PER_INCH * 1000.0).round() as u32;
        enc.set_pixel_dims(Some(png::PixelDimensions {
            xppu: per_metre,
            yppu: per_metre,
            unit: png::Unit::Meter,
        }));
    }
    for &(key, value) in text {
        let (key, value) = (keyword(key), value.replace('\0', "?"));
        // Both calls only queue the chunk (they always return Ok); it is encoded, and its
        // keyword checked, by write_header.
        let queued = if value.is_ascii() {
            enc.add_text_chunk(key, value)
        } else {
            enc.add_itxt_chunk(key, value)
        };
        queued.expect("queuing a PNG text chunk");
    }
    // Writing into a Vec cannot fail on I/O, the image is at least 1 x 1 and holds exactly
    // w * h RGBA pixels, and keywords and texts were made valid above.
    let mut writer = enc.write_header().expect("PNG header of a valid image");
    writer
        .write_image_data(&data)
        .expect("PNG data of a valid image");
    writer.finish().expect("PNG end of a valid image");
    out
}

/// `key` as a valid PNG keyword.
fn keyword(key: &str) -> String {
    let printable = |c: &char| matches!(*c as u32, 0x20..=0x7e | 0xa1..=0xff);
    let cleaned: String = key.chars().filter(printable).collect();
    let words: Vec<&str> = cleaned.split(' ').filter(|w| !w.is_empty()).collect();
    let joined: String = words.join(" ").chars().take(79).collect();
    let joined = joined.trim_end().to_string();
    if joined.is_empty() {
        "Comment".to_string()
    } else {
        joined
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the png crate's decoder reads back the size, the pixels, the resolution
    /// (600 dpi = 23622 pixels per metre) and every chunk.
    #[test]
    fn png_round_trip_keeps_size_pixels_dpi_and_text() {
        let mut px = [10u8, 20, 30, 255].repeat(7 * 3);
        px[4 * 20..].copy_from_slice(&[200, 0, 0, 255]);
        let scene = "title = \"\u{3bb} sweep\"\nkp = 2.5\n";
        let bytes = png_rgba(
            7,
            3,
            &px,
            Some(600.0),
            &[
                ("Software", "maglev-bif 0.1.0"),
                ("maglev-bif.scene", scene),
            ],
        );
        let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
            .read_info()
            .unwrap();
        let info = reader.info();
        assert_eq!((info.width, info.height), (7, 3));
        let dims = info.pixel_dims.unwrap();
        assert_eq!(
            (dims.xppu, dims.yppu, dims.unit),
            (23622, 23622, png::Unit::Meter)
        );
        assert_eq!(info.uncompressed_latin1_text.len(), 1);
        assert_eq!(info.uncompressed_latin1_text[0].keyword, "Software");
        assert_eq!(info.uncompressed_latin1_text[0].text, "maglev-bif 0.1.0");
        let itxt = &info.utf8_text[0];
        assert_eq!(itxt.keyword, "maglev-bif.scene");
        assert_eq!(itxt.get_text().unwrap(), scene);
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        assert_eq!(&buf[..4], &[10, 20, 30, 255]);
        assert_eq!(&buf[buf.len() - 4..], &[200, 0, 0, 255]);
    }

    /// Oracle: the PNG keyword rules (1-79 printable Latin-1 characters, single spaces).
    #[test]
    fn keywords_are_made_valid() {
        assert_eq!(keyword("  a  b\n"), "a b");
        assert_eq!(keyword(""), "Comment");
        assert_eq!(keyword(&"k".repeat(100)).len(), 79);
    }
}

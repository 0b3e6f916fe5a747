//! NumPy `.npy` (format version 1.0) encoding of 2-D arrays, little-endian, C order.

use crate::{Error, Result};

/// A `rows` x `cols` array of u32 (`<u4`) as `.npy` bytes.
///
/// # Errors
/// [`Error::Invalid`] if `data.len() != rows * cols`.
pub fn npy_bytes_u32(rows: usize, cols: usize, data: &[u32]) -> Result<Vec<u8>> {
    let mut out = header("<u4", rows, cols, data.len())?;
    out.extend(data.iter().flat_map(|v| v.to_le_bytes()));
    Ok(out)
}

/// A `rows` x `cols` array of f64 (`<f8`) as `.npy` bytes.
///
/// # Errors
/// [`Error::Invalid`] if `data.len() != rows * cols`.
pub fn npy_bytes_f64(rows: usize, cols: usize, data: &[f64]) -> Result<Vec<u8>> {
    let mut out = header("<f8", rows, cols, data.len())?;
    out.extend(data.iter().flat_map(|v| v.to_le_bytes()));
    Ok(out)
}

/// Magic, version 1.0, header length and the header dict, padded with spaces and ended by
/// a newline so that the data start at a multiple of 64 bytes.
fn header(descr: &str, rows: usize, cols: usize, len: usize) -> Result<Vec<u8>> {
    if rows.checked_mul(cols) != Some(len) {
        return Err(Error::invalid(
            "npy data",
            format!("{len} values do not fill a {rows} x {cols} array; pass rows * cols values"),
        ));
    }
    let mut dict =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    dict.push('\n');
    let hlen = u16::try_from(dict.len())
        .map_err(|_| Error::invalid("npy shape", "header longer than 65535 bytes"))?;
    let mut out = Vec::with_capacity(10 + dict.len() + len * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&hlen.to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splits `.npy` bytes into (header dict text, data), checking magic, version and the
    /// 64-byte alignment required by the format (NumPy's format.py, version 1.0).
    fn parse(bytes: &[u8]) -> (&str, &[u8]) {
        assert_eq!(&bytes[..6], b"\x93NUMPY");
        assert_eq!(&bytes[6..8], &[1, 0]);
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let dict = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(dict.ends_with('\n'));
        (dict.trim_end(), &bytes[10 + hlen..])
    }

    /// Oracle: the format specification; the header text and little-endian bytes by hand.
    #[test]
    fn u32_array_header_and_data() {
        let b = npy_bytes_u32(2, 3, &[1, 2, 3, 4, 5, 0x0102_0304]).unwrap();
        let (dict, data) = parse(&b);
        assert_eq!(
            dict,
            "{'descr': '<u4', 'fortran_order': False, 'shape': (2, 3), }"
        );
        assert_eq!(data.len(), 24);
        assert_eq!(&data[..4], &[1, 0, 0, 0]);
        assert_eq!(&data[20..], &[4, 3, 2, 1]);
    }

    /// Oracle: IEEE 754 bits of 1.5 (0x3FF8000000000000), little-endian.
    #[test]
    fn f64_array_header_and_data() {
        let b = npy_bytes_f64(1, 2, &[1.5, f64::NAN]).unwrap();
        let (dict, data) = parse(&b);
        assert_eq!(
            dict,
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }"
        );
        assert_eq!(&data[..8], &[0, 0, 0, 0, 0, 0, 0xf8, 0x3f]);
        assert!(f64::from_le_bytes(data[8..].try_into().unwrap()).is_nan());
    }

    #[test]
    fn wrong_length_is_an_error() {
        let e = npy_bytes_u32(2, 2, &[1, 2, 3]).unwrap_err();
        assert!(e.to_string().contains("2 x 2"), "{e}");
    }
}

//! LZF decompression (Marc Lehmann's liblzf format), as PCL's `DATA binary_compressed` uses it.
//!
//! The stream is a run of chunks, each starting with a control byte `c`: `c < 32` is a literal run of
//! `c + 1` bytes that follow; otherwise `c >> 5` is a length (7 means "7 plus the next byte") and the
//! chunk copies `length + 2` bytes from `((c & 31) << 8) + next byte + 1` bytes back in the output
//! (overlapping copies repeat, as in every LZ77).

/// Decompresses `input`, which must expand to exactly `expected` bytes; the error says what is wrong.
pub(crate) fn lzf_decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    let past_end = || "the compressed data ends inside a chunk".to_string();
    let too_long = || format!("the data expands past the declared {expected} bytes");
    // LZF rarely expands more than a few times; a declared size is not trusted for the allocation.
    let mut out = Vec::with_capacity(expected.min(input.len().saturating_mul(8)));
    let mut i = 0;
    while let Some(&control) = input.get(i) {
        i += 1;
        let control = usize::from(control);
        if control < 32 {
            let run = input.get(i..i + control + 1).ok_or_else(past_end)?;
            if out.len() + run.len() > expected {
                return Err(too_long());
            }
            out.extend_from_slice(run);
            i += run.len();
            continue;
        }
        let mut len = control >> 5;
        if len == 7 {
            len += usize::from(*input.get(i).ok_or_else(past_end)?);
            i += 1;
        }
        len += 2;
        let back = ((control & 31) << 8) + usize::from(*input.get(i).ok_or_else(past_end)?) + 1;
        i += 1;
        let Some(start) = out.len().checked_sub(back) else {
            return Err(format!(
                "a back-reference {back} bytes back at output byte {} reaches before the start",
                out.len()
            ));
        };
        if out.len() + len > expected {
            return Err(too_long());
        }
        for k in start..start + len {
            let byte = out[k];
            out.push(byte);
        }
    }
    if out.len() != expected {
        return Err(format!(
            "the data expands to {} bytes, not the declared {expected}",
            out.len()
        ));
    }
    Ok(out)
}

/// Encodes `data` as LZF literal runs only: valid LZF that any decoder reads (for tests).
#[cfg(test)]
pub(crate) fn lzf_literals(data: &[u8]) -> Vec<u8> {
    data.chunks(32)
        .flat_map(|run| std::iter::once(run.len() as u8 - 1).chain(run.iter().copied()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_and_overlapping_back_references() {
        // "abc", then 9 bytes from 3 back: length 7 + extension 0 + 2, offset 2 + 1.
        let stream = [2, b'a', b'b', b'c', 0xE0, 0, 2];
        assert_eq!(lzf_decompress(&stream, 12).unwrap(), b"abcabcabcabc");
        // A short back-reference: length 1 + 2 from 1 back.
        assert_eq!(lzf_decompress(&[0, b'x', 0x20, 0], 4).unwrap(), b"xxxx");
        let data: Vec<u8> = (0..100u8).collect();
        assert_eq!(lzf_decompress(&lzf_literals(&data), 100).unwrap(), data);
    }

    #[test]
    fn bad_streams_are_errors() {
        assert!(lzf_decompress(&[5, 1, 2], 6).unwrap_err().contains("ends inside a chunk"));
        assert!(lzf_decompress(&[0x20, 0], 3).unwrap_err().contains("before the start"));
        assert!(lzf_decompress(&[1, 1, 2], 1).unwrap_err().contains("past the declared 1"));
        assert!(lzf_decompress(&[1, 1, 2], 3).unwrap_err().contains("expands to 2 bytes"));
        assert!(lzf_decompress(&[0, 7, 0xE0], 300).unwrap_err().contains("ends inside"));
    }
}

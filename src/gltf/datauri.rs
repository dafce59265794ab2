//! `data:` URIs (RFC 2397) as glTF uses them: `data:<mime>;base64,<payload>`.
//!
//! curvbake only decodes them (buffers); it never writes new data URIs (see `write` for the
//! policy on where baked data goes).

use crate::{bail, Result};

/// Decodes the payload of a base64 `data:` URI.
///
/// Requires the `;base64` marker (glTF buffers are always base64). Whitespace is not allowed;
/// padding is optional. Cost: one pass, output allocated once at its exact decoded size, which
/// is bounded by the URI's own length (so a hostile URI cannot make it allocate more).
pub fn decode(uri: &str) -> Result<Vec<u8>> {
    let Some(rest) = uri.strip_prefix("data:") else {
        bail!("not a data: URI")
    };
    let Some(comma) = rest.find(',') else {
        bail!("data: URI has no ',' before its payload")
    };
    let (header, payload) = (&rest[..comma], &rest[comma + 1..]);
    if !header.ends_with(";base64") {
        bail!("data: URI is not base64-encoded (header '{header}')");
    }
    base64_decode(payload.as_bytes())
}

/// Standard-alphabet base64 (RFC 4648 section 4), optional `=` padding.
pub fn base64_decode(s: &[u8]) -> Result<Vec<u8>> {
    let s = match s.iter().rposition(|&c| c != b'=') {
        Some(last) if s.len() - last - 1 <= 2 => &s[..=last],
        Some(_) => bail!("base64 payload has too much '=' padding"),
        None => &s[..0],
    };
    if s.len() % 4 == 1 {
        bail!("base64 payload has an impossible length {}", s.len());
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 2);
    let mut acc: u32 = 0;
    let mut bits = 0;
    for (i, &c) in s.iter().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => bail!("base64 payload has an invalid character at offset {i}"),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_rfc4648_vectors() {
        let cases: [(&str, &[u8]); 7] = [
            ("", b""),
            ("Zg==", b"f"),
            ("Zm8=", b"fo"),
            ("Zm9v", b"foo"),
            ("Zm9vYg==", b"foob"),
            ("Zm9vYmE", b"fooba"),
            ("Zm9vYmFy", b"foobar"),
        ];
        for (enc, dec) in cases {
            assert_eq!(base64_decode(enc.as_bytes()).unwrap(), dec, "{enc}");
        }
        assert_eq!(
            decode("data:application/octet-stream;base64,AAECAw==").unwrap(),
            vec![0, 1, 2, 3]
        );
        assert!(decode("data:text/plain,hello").is_err());
        assert!(base64_decode(b"Zm9v!").is_err());
        assert!(base64_decode(b"Z").is_err());
    }
}

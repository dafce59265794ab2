//! The GLB binary container (glTF 2.0 spec, section "Binary glTF Layout").
//!
//! Layout: 12-byte header (`glTF`, version 2, total length), a JSON chunk padded with spaces to
//! 4 bytes, then an optional BIN chunk padded with zeros to 4 bytes. Each chunk: u32 length,
//! u32 type, data. All integers little-endian.
//!
//! The one GLB reader and writer of the project: [`crate::gltf::read`] and
//! [`crate::gltf::write`] use it, and so do the tests and the bench to make their inputs.

use crate::{bail, Result};

/// The header's magic, `glTF` read as a little-endian u32.
pub const MAGIC: u32 = 0x4654_6C67;
/// Chunk type of the JSON chunk (`JSON`).
pub const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the BIN chunk (`BIN\0`).
pub const CHUNK_BIN: u32 = 0x004E_4942;

/// The two chunks of a GLB, borrowed from the file bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Glb<'a> {
    /// The JSON chunk, padding included (trailing spaces are valid JSON whitespace).
    pub json: &'a [u8],
    /// The BIN chunk, padding included, when there is one.
    pub bin: Option<&'a [u8]>,
    /// Chunks after BIN with unknown types (ignored, as the spec allows; counted for reports).
    pub unknown_chunks: usize,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// True when the bytes start with the GLB magic.
pub fn is_glb(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && u32_at(bytes, 0) == MAGIC
}

/// Splits a GLB into its chunks, checking every length against the data before slicing.
///
/// Requires version 2 and a first chunk of type JSON. The header's total length may not exceed
/// the file. Cost: O(number of chunks); no copies.
pub fn parse(bytes: &[u8]) -> Result<Glb<'_>> {
    if bytes.len() < 20 {
        bail!(
            "GLB is {} bytes, shorter than a header and one chunk header",
            bytes.len()
        );
    }
    if u32_at(bytes, 0) != MAGIC {
        bail!("not a GLB (bad magic)");
    }
    let version = u32_at(bytes, 4);
    if version != 2 {
        bail!("GLB version {version} is not supported (only 2)");
    }
    let total = u32_at(bytes, 8) as usize;
    if total > bytes.len() {
        bail!(
            "GLB header claims {total} bytes but the file has {}",
            bytes.len()
        );
    }
    let bytes = &bytes[..total];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut unknown_chunks = 0;
    let mut index = 0;
    while at < bytes.len() {
        if bytes.len() - at < 8 {
            bail!("GLB chunk {index} header is truncated at byte {at}");
        }
        let len = u32_at(bytes, at) as usize;
        let kind = u32_at(bytes, at + 4);
        let start = at + 8;
        if len > bytes.len() - start {
            bail!(
                "GLB chunk {index} claims {len} bytes but only {} remain",
                bytes.len() - start
            );
        }
        let data = &bytes[start..start + len];
        match (index, kind) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, _) => bail!("GLB first chunk is not JSON (type 0x{kind:08x})"),
            (1, CHUNK_BIN) => bin = Some(data),
            (_, CHUNK_JSON) | (_, CHUNK_BIN) => {
                bail!("GLB has a second JSON or misplaced BIN chunk")
            }
            _ => unknown_chunks += 1,
        }
        at = start + len;
        // Chunks are 4-byte aligned; tolerate a missing final padding but not misalignment.
        at = (at + 3) & !3;
        index += 1;
    }
    let Some(json) = json else {
        bail!("GLB has no JSON chunk")
    };
    Ok(Glb {
        json,
        bin,
        unknown_chunks,
    })
}

/// Writes a GLB: JSON padded with spaces, BIN (if any) padded with zeros, lengths exact.
///
/// The BIN chunk's length is `bin.len()` rounded up to 4; the caller's buffer 0 `byteLength`
/// must be `bin.len()` (the spec allows up to 3 bytes of padding after it). Fails when the
/// result would exceed the format's 4 GiB. Cost: one copy of `json` and `bin`.
pub fn write(json: &[u8], bin: Option<&[u8]>) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    write_to(&mut out, json, bin)?;
    Ok(out)
}

/// [`write()`] streamed into `w` (no copy of the BIN data is made).
pub fn write_to(w: &mut dyn std::io::Write, json: &[u8], bin: Option<&[u8]>) -> Result<()> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.map(|b| b.len() + pad(b.len()));
    let total = 12 + 8 + json_len + bin_len.map_or(0, |l| 8 + l);
    if total > u32::MAX as usize {
        bail!("GLB would be {total} bytes, more than the format's 4 GiB limit");
    }
    let mut head = Vec::with_capacity(20);
    head.extend_from_slice(&MAGIC.to_le_bytes());
    head.extend_from_slice(&2u32.to_le_bytes());
    head.extend_from_slice(&(total as u32).to_le_bytes());
    head.extend_from_slice(&(json_len as u32).to_le_bytes());
    head.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    let io =
        |r: std::io::Result<()>| r.map_err(|e| crate::Error::new(format!("cannot write: {e}")));
    io(w.write_all(&head))?;
    io(w.write_all(json))?;
    io(w.write_all(&b"   "[..pad(json.len())]))?;
    if let (Some(b), Some(l)) = (bin, bin_len) {
        let mut h = Vec::with_capacity(8);
        h.extend_from_slice(&(l as u32).to_le_bytes());
        h.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        io(w.write_all(&h))?;
        io(w.write_all(b))?;
        io(w.write_all(&[0u8; 3][..pad(b.len())]))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_then_parse_round_trips_with_padding() {
        let glb = write(b"{\"a\":1}", Some(&[1, 2, 3, 4, 5])).unwrap();
        assert_eq!(glb.len() % 4, 0);
        assert_eq!(u32_at(&glb, 8) as usize, glb.len());
        let p = parse(&glb).unwrap();
        assert_eq!(&p.json[..7], b"{\"a\":1}");
        assert_eq!(p.json[7], b' ');
        assert_eq!(&p.bin.unwrap()[..5], &[1, 2, 3, 4, 5]);
        assert_eq!(&p.bin.unwrap()[5..], &[0, 0, 0]);
    }

    #[test]
    fn lying_lengths_are_errors() {
        let mut glb = write(b"{}  ", Some(&[0; 8])).unwrap();
        let n = glb.len();
        glb[8..12].copy_from_slice(&(n as u32 + 1).to_le_bytes());
        assert!(parse(&glb).unwrap_err().to_string().contains("claims"));
        glb[8..12].copy_from_slice(&(n as u32).to_le_bytes());
        glb[20 + 4..28].copy_from_slice(&u32::MAX.to_le_bytes()); // BIN chunk length
        assert!(parse(&glb)
            .unwrap_err()
            .to_string()
            .contains("chunk 1 claims"));
    }
}

//! The byte format of the on-disk caches (the track's and the wheel's modal bases, the wheel's
//! radiation): an 8-byte magic, the format version (u32), the cache key's bytes, a body of
//! little-endian u64 and f64 (exact bits), and the SHA-256 of everything before it. A file
//! that is short, fails its checksum, or has another magic, version or key is an error, never
//! trusted: the caller recomputes and overwrites it. Every read is bounds-checked.

use sha2::{Digest, Sha256};

/// Length of the appended SHA-256 digest, bytes.
const DIGEST_LEN: usize = 32;

/// What identifies one cache file: its kind and format, and the key of its inputs.
pub(crate) struct Header<'a> {
    /// The kind's magic bytes.
    pub magic: &'a [u8; 8],
    /// The kind's format version.
    pub version: u32,
    /// The key of the inputs (a hex digest).
    pub key: &'a str,
    /// The kind in words, for errors ("modal cache").
    pub what: &'a str,
}

/// Builder of a cache file's bytes: header, body, checksum.
pub(crate) struct Writer {
    b: Vec<u8>,
}

impl Writer {
    /// A file of kind `h`, with room for `body_bytes` more.
    pub(crate) fn new(h: &Header, body_bytes: usize) -> Self {
        let mut b = Vec::with_capacity(12 + h.key.len() + body_bytes + DIGEST_LEN);
        b.extend_from_slice(h.magic);
        b.extend_from_slice(&h.version.to_le_bytes());
        b.extend_from_slice(h.key.as_bytes());
        Self { b }
    }

    /// Append a little-endian u64.
    pub(crate) fn u64(&mut self, v: u64) {
        self.b.extend_from_slice(&v.to_le_bytes());
    }

    /// Append a size as a u64.
    pub(crate) fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }

    /// Append an f64, exact bits.
    pub(crate) fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }

    /// The bytes with the SHA-256 of all of them appended.
    pub(crate) fn finish(mut self) -> Vec<u8> {
        let digest = Sha256::digest(&self.b);
        self.b.extend_from_slice(&digest);
        self.b
    }
}

/// Byte reader over a checksummed buffer.
pub(crate) struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Check the checksum, magic, version and key of `bytes` against `h`; the reader is at
    /// the start of the body.
    pub(crate) fn open(bytes: &'a [u8], h: &Header) -> Result<Self, String> {
        if bytes.len() < DIGEST_LEN {
            return Err("truncated file".into());
        }
        let (body, digest) = bytes.split_at(bytes.len() - DIGEST_LEN);
        if Sha256::digest(body).as_slice() != digest {
            return Err("checksum mismatch".into());
        }
        let mut r = Self { b: body, pos: 0 };
        if r.take(8)? != h.magic {
            return Err(format!("not a railimpact {}", h.what));
        }
        let version = u32::from_le_bytes(r.take(4)?.try_into().map_err(|_| "truncated file")?);
        if version != h.version {
            return Err(format!("format version {version}, expected {}", h.version));
        }
        if r.take(h.key.len())? != h.key.as_bytes() {
            return Err("key mismatch".into());
        }
        Ok(r)
    }

    /// Bytes read so far, header included.
    pub(crate) fn position(&self) -> usize {
        self.pos
    }

    /// Length of the checked bytes (header and body, without the digest).
    pub(crate) fn len(&self) -> usize {
        self.b.len()
    }

    /// The next `n` bytes.
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or("truncated file")?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    /// The next little-endian u64.
    pub(crate) fn u64(&mut self) -> Result<u64, String> {
        let s = self.take(8)?;
        Ok(u64::from_le_bytes(
            s.try_into().map_err(|_| "truncated file")?,
        ))
    }

    /// The next u64 as a size.
    pub(crate) fn usize(&mut self) -> Result<usize, String> {
        usize::try_from(self.u64()?).map_err(|_| "inconsistent size".to_string())
    }

    /// The next f64, exact bits.
    pub(crate) fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: Header = Header {
        magic: b"RITEST\0\0",
        version: 3,
        key: "abc",
        what: "test cache",
    };

    fn sample() -> Vec<u8> {
        let mut w = Writer::new(&H, 16);
        w.usize(7);
        w.f64(-0.1);
        w.finish()
    }

    #[test]
    fn a_written_file_reads_back_exactly() {
        let bytes = sample();
        let mut r = Reader::open(&bytes, &H).unwrap();
        assert_eq!(r.usize().unwrap(), 7);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.1f64).to_bits());
        assert_eq!(r.position(), r.len());
        assert_eq!(r.u64().unwrap_err(), "truncated file");
    }

    #[test]
    fn a_flipped_byte_another_kind_version_or_key_is_refused() {
        let mut bytes = sample();
        bytes[14] ^= 1;
        assert_eq!(Reader::open(&bytes, &H).err().unwrap(), "checksum mismatch");
        let bytes = sample();
        let other = |magic, version, key| Header {
            magic,
            version,
            key,
            what: "test cache",
        };
        let err = |h: &Header| Reader::open(&bytes, h).err().unwrap();
        assert_eq!(
            err(&other(b"RIOTHER\0", 3, "abc")),
            "not a railimpact test cache"
        );
        assert_eq!(
            err(&other(H.magic, 4, "abc")),
            "format version 3, expected 4"
        );
        assert_eq!(err(&other(H.magic, 3, "abd")), "key mismatch");
        assert_eq!(
            Reader::open(&bytes[..40], &H).err().unwrap(),
            "checksum mismatch"
        );
        assert_eq!(
            Reader::open(&bytes[..5], &H).err().unwrap(),
            "truncated file"
        );
    }
}

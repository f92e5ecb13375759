//! The byte format of the on-disk caches (the track's and the wheel's modal bases, the wheel's
//! radiation, the noise stage; `crate::disk_cache`): an 8-byte magic, the format version
//! (u32), the cache key's bytes, a body of little-endian u64 and f64 (exact bits), and the
//! 128-bit XXH3 checksum of everything before it. A file that is short, has another magic or
//! version, fails its checksum or has another key is an error, never trusted: the caller
//! recomputes and overwrites it. Every read is bounds-checked.
//!
//! The checksum guards against accidental damage (a truncated or partly overwritten file, a
//! flipped bit), not against a deliberate forgery: whoever can write the cache directory can
//! write any content with a valid checksum of any kind. XXH3-128 (`xxhash-rust`) detects such
//! damage with a miss probability of 2^-128 per file and hashes ~10 GB/s here, against
//! ~1.5 GB/s for SHA-256 with the SHA-NI instructions (~0.4 GB/s without): the tens of MB of
//! the track basis and the noise stage are checked in a few milliseconds
//! (docs/benchmarks.md, "Cache reads").

use xxhash_rust::xxh3::xxh3_128;

/// Length of the appended checksum, bytes.
const DIGEST_LEN: usize = 16;

/// Length of the magic and the version, bytes.
const PREFIX_LEN: usize = 12;

/// The checksum of `bytes`, little-endian.
fn checksum(bytes: &[u8]) -> [u8; DIGEST_LEN] {
    xxh3_128(bytes).to_le_bytes()
}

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
        let mut b = Vec::with_capacity(PREFIX_LEN + h.key.len() + body_bytes + DIGEST_LEN);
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

    /// Append f64s, exact bits.
    pub(crate) fn f64s(&mut self, v: &[f64]) {
        self.b.reserve(8 * v.len());
        for x in v {
            self.b.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    /// The bytes with their checksum appended.
    pub(crate) fn finish(mut self) -> Vec<u8> {
        let digest = checksum(&self.b);
        self.b.extend_from_slice(&digest);
        self.b
    }
}

/// The `k`-th little-endian f64 of `bytes` (exact bits); `bytes` holds at least `8 (k + 1)`.
pub(crate) fn f64_at(bytes: &[u8], k: usize) -> f64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[8 * k..8 * k + 8]);
    f64::from_bits(u64::from_le_bytes(b))
}

/// Byte reader over a checksummed buffer.
#[derive(Clone)]
pub(crate) struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Check the magic, version, checksum and key of `bytes` against `h` (in this order: a
    /// file of an older format says so); the reader is at the start of the body.
    pub(crate) fn open(bytes: &'a [u8], h: &Header) -> Result<Self, String> {
        if bytes.len() < PREFIX_LEN + DIGEST_LEN {
            return Err("truncated file".into());
        }
        if &bytes[..8] != h.magic {
            return Err(format!("not a railimpact {}", h.what));
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != h.version {
            return Err(format!("format version {version}, expected {}", h.version));
        }
        let (body, digest) = bytes.split_at(bytes.len() - DIGEST_LEN);
        if checksum(body) != digest {
            return Err("checksum mismatch".into());
        }
        let mut r = Self {
            b: body,
            pos: PREFIX_LEN,
        };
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

    /// The next `n` f64s, exact bits.
    pub(crate) fn f64s(&mut self, n: usize) -> Result<Vec<f64>, String> {
        let len = n.checked_mul(8).ok_or("inconsistent size")?;
        let s = self.take(len)?;
        Ok((0..n).map(|k| f64_at(s, k)).collect())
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
        let mut w = Writer::new(&H, 40);
        w.usize(7);
        w.f64(-0.1);
        w.f64s(&[1.5, -0.0, f64::MIN_POSITIVE]);
        w.finish()
    }

    #[test]
    fn a_written_file_reads_back_exactly() {
        let bytes = sample();
        let mut r = Reader::open(&bytes, &H).unwrap();
        assert_eq!(r.usize().unwrap(), 7);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.1f64).to_bits());
        let v = r.f64s(3).unwrap();
        let bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
        let want: Vec<u64> = [1.5, -0.0, f64::MIN_POSITIVE]
            .iter()
            .map(|x: &f64| x.to_bits())
            .collect();
        assert_eq!(bits, want);
        assert_eq!(r.position(), r.len());
        assert_eq!(r.u64().unwrap_err(), "truncated file");
    }

    #[test]
    fn a_flipped_byte_another_kind_version_or_key_is_refused() {
        let mut bytes = sample();
        bytes[14] ^= 1;
        assert_eq!(Reader::open(&bytes, &H).err().unwrap(), "checksum mismatch");
        let mut bytes = sample();
        let last = bytes.len() - 1;
        bytes[last] ^= 0x80;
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

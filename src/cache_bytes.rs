//! The byte format of the on-disk caches (the track's and the wheel's modal bases, the wheel's
//! radiation, the noise stage; `crate::disk_cache`): an 8-byte magic, the format version
//! (u32), the cache key's bytes, a body of little-endian u64 and f64 (exact bits), and the
//! 128-bit XXH3 checksum of everything before it. A file that is short, has another magic or
//! version, fails its checksum or has another key is an error, never trusted: the caller
//! recomputes and overwrites it. Every read is bounds-checked.
//!
//! A file is read through a buffer of a few hundred kB (`decode_stream`), its values decoded
//! straight into their final structures while the checksum is accumulated; the checksum is
//! compared before any value is returned, and a damaged file gives the error it would give
//! if it were checked whole before decoding (unit test: every byte flipped).
//!
//! The checksum guards against accidental damage (a truncated or partly overwritten file, a
//! flipped bit), not against a deliberate forgery: whoever can write the cache directory can
//! write any content with a valid checksum of any kind. XXH3-128 (`xxhash-rust`) detects such
//! damage with a miss probability of 2^-128 per file and hashes ~10 GB/s here, against
//! ~1.5 GB/s for SHA-256 with the SHA-NI instructions (~0.4 GB/s without): the tens of MB of
//! the track basis and the noise stage are checked in a few milliseconds
//! (docs/benchmarks.md, "Cache reads").

use std::io::Read;
use xxhash_rust::xxh3::{Xxh3, xxh3_128};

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

/// Bytes a [`Reader`] reads from its source at a time: small enough to stay in the second-level
/// cache (the file is not copied into a fresh buffer of its size, whose pages the kernel would
/// have to map and clear), large enough for few system calls.
const CHUNK_BYTES: usize = 256 * 1024;

/// The value of a cache file of kind `h` read from `src` (`file_len` bytes) by `body`, which
/// reads the body from the [`Reader`] it is given. The file streams through a small buffer:
/// the magic and the version are checked first (a file of an older format says so), then the
/// key, then `body` decodes the values into their final structures while the checksum is
/// accumulated, and the checksum is compared last; a value is returned only when it matches.
/// Whatever `body` found (a key mismatch, an inconsistent size), a file whose checksum fails
/// is reported as "checksum mismatch", as when the whole file was checked before decoding.
pub(crate) fn decode_stream<T>(
    src: &mut dyn Read,
    file_len: u64,
    h: &Header,
    body: impl FnOnce(&mut Reader) -> Result<T, String>,
) -> Result<T, String> {
    decode_with_chunk(src, file_len, h, CHUNK_BYTES, body)
}

/// [`decode_stream`] of a file in memory.
pub(crate) fn decode_bytes<T>(
    bytes: &[u8],
    h: &Header,
    body: impl FnOnce(&mut Reader) -> Result<T, String>,
) -> Result<T, String> {
    let mut src = bytes;
    decode_stream(&mut src, bytes.len() as u64, h, body)
}

/// [`decode_stream`] reading `chunk` bytes at a time.
fn decode_with_chunk<T>(
    src: &mut dyn Read,
    file_len: u64,
    h: &Header,
    chunk: usize,
    body: impl FnOnce(&mut Reader) -> Result<T, String>,
) -> Result<T, String> {
    let file_len = usize::try_from(file_len).map_err(|_| "inconsistent size".to_string())?;
    if file_len < PREFIX_LEN + DIGEST_LEN {
        return Err("truncated file".into());
    }
    let mut r = Reader {
        src,
        buf: Vec::new(),
        start: 0,
        end: 0,
        pos: 0,
        filled: 0,
        len: file_len - DIGEST_LEN,
        chunk,
        hasher: Xxh3::new(),
    };
    let prefix = r.take(PREFIX_LEN)?;
    if &prefix[..8] != h.magic {
        return Err(format!("not a railimpact {}", h.what));
    }
    let version = u32::from_le_bytes([prefix[8], prefix[9], prefix[10], prefix[11]]);
    if version != h.version {
        return Err(format!("format version {version}, expected {}", h.version));
    }
    let value = match r.take(h.key.len()) {
        Ok(key) if key == h.key.as_bytes() => body(&mut r),
        Ok(_) => Err("key mismatch".into()),
        Err(e) => Err(e),
    };
    r.check_digest()?;
    value
}

/// Reader of a cache file's body, streaming from its source through a small buffer while the
/// checksum of what it reads is accumulated ([`decode_stream`]). Every read is bounds-checked
/// against the file's length.
pub(crate) struct Reader<'a> {
    src: &'a mut dyn Read,
    /// Bytes read from `src`; `buf[start..end]` are not yet consumed.
    buf: Vec<u8>,
    start: usize,
    end: usize,
    /// Bytes consumed so far, header included.
    pos: usize,
    /// Bytes read from `src` so far.
    filled: usize,
    /// Length of the checked bytes (header and body, without the digest).
    len: usize,
    /// Bytes read from `src` at a time (at least).
    chunk: usize,
    hasher: Xxh3,
}

impl Reader<'_> {
    /// Bytes read so far, header included.
    pub(crate) fn position(&self) -> usize {
        self.pos
    }

    /// Length of the checked bytes (header and body, without the digest).
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Read from the source into `buf[end..]`, at most up to the end of the checked bytes,
    /// hashing what arrives; false at the end of the source.
    fn read_more(&mut self) -> Result<bool, String> {
        let room = (self.buf.len() - self.end).min(self.len - self.filled);
        loop {
            match self.src.read(&mut self.buf[self.end..self.end + room]) {
                Ok(0) => return Ok(false),
                Ok(got) => {
                    self.hasher.update(&self.buf[self.end..self.end + got]);
                    self.end += got;
                    self.filled += got;
                    return Ok(true);
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(format!("unreadable: {e}")),
            }
        }
    }

    /// The next `n` bytes.
    #[inline]
    pub(crate) fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let pos = self.pos.checked_add(n).filter(|&e| e <= self.len);
        let pos = pos.ok_or("truncated file")?;
        if self.end - self.start < n {
            self.refill(n)?;
        }
        let s = &self.buf[self.start..self.start + n];
        self.start += n;
        self.pos = pos;
        Ok(s)
    }

    /// Move the unconsumed bytes to the front of the buffer and read until it holds `n`
    /// (the caller checked that the file has them).
    #[inline(never)]
    fn refill(&mut self, n: usize) -> Result<(), String> {
        self.buf.copy_within(self.start..self.end, 0);
        self.end -= self.start;
        self.start = 0;
        let size = n.max(self.chunk);
        if self.buf.len() < size {
            self.buf.resize(size, 0);
        }
        while self.end < n {
            if !self.read_more()? {
                return Err("truncated file".into());
            }
        }
        Ok(())
    }

    /// The next little-endian u64.
    #[inline]
    pub(crate) fn u64(&mut self) -> Result<u64, String> {
        let s = self.take(8)?;
        Ok(u64::from_le_bytes(
            s.try_into().map_err(|_| "truncated file")?,
        ))
    }

    /// The next u64 as a size.
    #[inline]
    pub(crate) fn usize(&mut self) -> Result<usize, String> {
        usize::try_from(self.u64()?).map_err(|_| "inconsistent size".to_string())
    }

    /// The next f64, exact bits.
    #[inline]
    pub(crate) fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// The next `n` f64s, exact bits (read a chunk at a time).
    pub(crate) fn f64s(&mut self, n: usize) -> Result<Vec<f64>, String> {
        let len = n.checked_mul(8).ok_or("inconsistent size")?;
        if self.pos.checked_add(len).is_none_or(|e| e > self.len) {
            return Err("truncated file".into());
        }
        let mut v = Vec::with_capacity(n);
        let per_take = (self.chunk / 8).max(1);
        while v.len() < n {
            let k = (n - v.len()).min(per_take);
            let s = self.take(8 * k)?;
            v.extend(s.chunks_exact(8).map(|b| {
                let mut a = [0u8; 8];
                a.copy_from_slice(b);
                f64::from_bits(u64::from_le_bytes(a))
            }));
        }
        Ok(v)
    }

    /// Read and hash what the body left unread, then compare the digest that follows.
    fn check_digest(mut self) -> Result<(), String> {
        self.start = 0;
        self.end = 0;
        if self.buf.len() < self.chunk {
            self.buf.resize(self.chunk, 0);
        }
        while self.filled < self.len {
            self.end = 0;
            if !self.read_more()? {
                return Err("truncated file".into());
            }
        }
        let mut digest = [0u8; DIGEST_LEN];
        self.src
            .read_exact(&mut digest)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::UnexpectedEof => "truncated file".to_string(),
                _ => format!("unreadable: {e}"),
            })?;
        if self.hasher.digest128().to_le_bytes() != digest {
            return Err("checksum mismatch".into());
        }
        Ok(())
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

    /// The body of [`sample`]: the values and whether the body ended where the file does.
    fn body(r: &mut Reader) -> Result<(usize, u64, Vec<u64>, bool), String> {
        let n = r.usize()?;
        let x = r.f64()?.to_bits();
        let v = r.f64s(3)?.iter().map(|x| x.to_bits()).collect();
        Ok((n, x, v, r.position() == r.len()))
    }

    #[test]
    fn a_written_file_reads_back_exactly() {
        let bytes = sample();
        let want: Vec<u64> = [1.5, -0.0, f64::MIN_POSITIVE]
            .iter()
            .map(|x: &f64| x.to_bits())
            .collect();
        let expected = (7, (-0.1f64).to_bits(), want, true);
        assert_eq!(decode_bytes(&bytes, &H, body).unwrap(), expected);
        // Through buffers smaller than a value, and of a few values.
        for chunk in [1, 3, 8, 13, 64] {
            let mut src = &bytes[..];
            let len = bytes.len() as u64;
            let got = decode_with_chunk(&mut src, len, &H, chunk, body).unwrap();
            assert_eq!(got, expected, "chunk {chunk}");
        }
        let past_the_end = |r: &mut Reader| {
            body(r)?;
            r.u64()
        };
        assert_eq!(
            decode_bytes(&bytes, &H, past_the_end).unwrap_err(),
            "truncated file"
        );
    }

    #[test]
    fn a_flipped_byte_anywhere_gives_the_error_of_a_check_before_decoding() {
        // As when the whole file was checked first: the magic, then the version, then the
        // checksum (whatever the decoder of a damaged body found), then the key.
        let bytes = sample();
        for i in 0..bytes.len() {
            for bit in [0x01u8, 0x80] {
                let mut damaged = bytes.clone();
                damaged[i] ^= bit;
                let expected = match i {
                    0..8 => "not a railimpact test cache".to_string(),
                    8..12 => {
                        let v = u32::from_le_bytes(damaged[8..12].try_into().unwrap());
                        format!("format version {v}, expected 3")
                    }
                    _ => "checksum mismatch".to_string(),
                };
                for chunk in [2, 7, CHUNK_BYTES] {
                    let mut src = &damaged[..];
                    let len = damaged.len() as u64;
                    let err = decode_with_chunk(&mut src, len, &H, chunk, body).unwrap_err();
                    assert_eq!(err, expected, "byte {i}, bit {bit:#x}, chunk {chunk}");
                }
            }
        }
        // A decoder that refuses the body of an intact file: its reason stands.
        let refuse = |r: &mut Reader| -> Result<(), String> {
            r.u64()?;
            Err("inconsistent size".into())
        };
        assert_eq!(
            decode_bytes(&bytes, &H, refuse).unwrap_err(),
            "inconsistent size"
        );
        let other = |magic, version, key| Header {
            magic,
            version,
            key,
            what: "test cache",
        };
        let err = |h: &Header| decode_bytes(&bytes, h, body).unwrap_err();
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
            decode_bytes(&bytes[..40], &H, body).unwrap_err(),
            "checksum mismatch"
        );
        assert_eq!(
            decode_bytes(&bytes[..5], &H, body).unwrap_err(),
            "truncated file"
        );
        // A source shorter than its stated length.
        let mut short = &bytes[..bytes.len() - 3];
        let len = bytes.len() as u64;
        assert_eq!(
            decode_stream(&mut short, len, &H, body).unwrap_err(),
            "truncated file"
        );
    }
}

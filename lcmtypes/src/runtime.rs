//! What generated code stands on: the [`Message`] trait, the big-endian reader and writer, the
//! primitive codecs and the errors. Everything follows LCM's wire format: a message is its
//! 8-byte fingerprint, then its fields in declaration order, big-endian; booleans are one
//! byte; a string is an int32 length that counts its NUL, the bytes, then the NUL; arrays have
//! no length prefix (their sizes are earlier members).

use thiserror::Error;

/// An LCM message type.
pub trait Message: Sized {
    /// The LCM type name, `package.name_t`.
    const TYPE_NAME: &'static str;
    /// The LCM fingerprint (`lcm-gen`'s hash of this type and, recursively, its members).
    const FINGERPRINT: u64;
    /// The smallest possible body (every variable array empty, every string empty).
    const MIN_BODY_SIZE: usize;

    /// Appends the fields, without fingerprint.
    fn encode_body(&self, out: &mut Vec<u8>) -> Result<(), EncodeError>;
    /// Reads the fields, without fingerprint.
    fn decode_body(r: &mut Reader<'_>) -> Result<Self, DecodeError>;
    /// The size of the fields, without fingerprint.
    fn body_size(&self) -> usize;

    /// The encoded size, fingerprint included (`_encoded_size` in lcm-gen's C).
    fn encoded_size(&self) -> usize {
        8 + self.body_size()
    }

    /// Encodes fingerprint and fields.
    fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        let mut out = Vec::with_capacity(self.encoded_size());
        self.encode_into(&mut out)?;
        Ok(out)
    }

    /// Appends fingerprint and fields to `out`.
    fn encode_into(&self, out: &mut Vec<u8>) -> Result<(), EncodeError> {
        out.extend_from_slice(&Self::FINGERPRINT.to_be_bytes());
        self.encode_body(out)
    }

    /// Decodes a whole message: fingerprint, fields, and nothing after them.
    fn decode(data: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(data);
        read_fingerprint::<Self>(&mut r)?;
        let msg = Self::decode_body(&mut r)?;
        expect_end::<Self>(&r)?;
        Ok(msg)
    }
}

/// Reads the fingerprint at the start of a message and checks it is `M`'s (the first step
/// of [`Message::decode`], for readers that decode a message their own way, such as
/// [`crate::view`]).
pub fn read_fingerprint<M: Message>(r: &mut Reader<'_>) -> Result<(), DecodeError> {
    let fp = r
        .u64()
        .map_err(|k| DecodeError::new(M::TYPE_NAME, "(fingerprint)", k))?;
    if fp != M::FINGERPRINT {
        return Err(DecodeError::new(
            M::TYPE_NAME,
            "(fingerprint)",
            DecodeErrorKind::Fingerprint {
                expected: M::FINGERPRINT,
                found: fp,
            },
        ));
    }
    Ok(())
}

/// Checks that nothing follows the fields of an `M` (the last step of [`Message::decode`]).
pub fn expect_end<M: Message>(r: &Reader<'_>) -> Result<(), DecodeError> {
    match r.remaining() {
        0 => Ok(()),
        n => Err(DecodeError::new(
            M::TYPE_NAME,
            "(end)",
            DecodeErrorKind::TrailingBytes(n),
        )),
    }
}

/// The fingerprint at the start of an encoded message, if there are 8 bytes.
pub fn peek_fingerprint(data: &[u8]) -> Option<u64> {
    data.get(..8)
        .map(|b| u64::from_be_bytes(b.try_into().expect("8 bytes")))
}

/// `header.utime` and `header.seq` of an encoded selfother message (every selfother type
/// starts with `header_t header`: after the 8-byte fingerprint come utime and seq, big-endian),
/// without decoding the rest. `None` if there are fewer than 24 bytes.
pub fn peek_header(data: &[u8]) -> Option<(i64, i64)> {
    let word = |at: usize| {
        data.get(at..at + 8)
            .map(|b| i64::from_be_bytes(b.try_into().expect("8 bytes")))
    };
    Some((word(8)?, word(16)?))
}

/// Why decoding failed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeErrorKind {
    #[error("truncated: needed {needed} more bytes, {available} left")]
    Truncated { needed: usize, available: usize },
    #[error("unknown fingerprint {found:#018x} (expected {expected:#018x})")]
    Fingerprint { expected: u64, found: u64 },
    #[error("negative array length {0}")]
    NegativeLength(i64),
    #[error("array length {length} needs at least {needed} bytes, only {available} left")]
    OversizedLength {
        length: i64,
        /// The fewest bytes the elements encode to (saturating at `u64::MAX`); 0 for
        /// elements that can encode to nothing.
        needed: u64,
        available: usize,
    },
    #[error("string length {0} is not positive")]
    BadStringLength(i64),
    #[error("string is not NUL-terminated")]
    MissingNul,
    #[error("string is not valid UTF-8")]
    InvalidUtf8,
    #[error("{0} bytes after the end of the message")]
    TrailingBytes(usize),
}

/// A decoding failure, with the type and member where it happened.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("decoding {type_name}.{field}: {kind}")]
pub struct DecodeError {
    pub type_name: &'static str,
    pub field: &'static str,
    pub kind: DecodeErrorKind,
}

impl DecodeError {
    pub fn new(type_name: &'static str, field: &'static str, kind: DecodeErrorKind) -> Self {
        Self {
            type_name,
            field,
            kind,
        }
    }
}

/// An encoding failure: an array whose length disagrees with its size member.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EncodeError {
    #[error("{type_name}.{field} has {actual} elements but its size member says {expected}")]
    LengthMismatch {
        type_name: &'static str,
        field: &'static str,
        expected: i64,
        actual: usize,
    },
    #[error("{type_name}.{field}: string of {len} bytes is too long for LCM")]
    StringTooLong {
        type_name: &'static str,
        field: &'static str,
        len: usize,
    },
}

/// A cursor over a big-endian buffer.
#[derive(Debug)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// See [`Reader::array_len`].
    pub const MAX_EMPTY_ELEMENTS: usize = 65_536;

    #[inline]
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    /// Bytes not yet read.
    #[inline]
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// Takes the next `n` bytes.
    #[inline]
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeErrorKind> {
        if n > self.remaining() {
            return Err(DecodeErrorKind::Truncated {
                needed: n,
                available: self.remaining(),
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    #[inline]
    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeErrorKind> {
        Ok(self.take(N)?.try_into().expect("take returned N bytes"))
    }

    #[inline]
    pub fn u64(&mut self) -> Result<u64, DecodeErrorKind> {
        Ok(u64::from_be_bytes(self.array()?))
    }

    /// Checks a size member before an array of `length` elements of at least `min_elem`
    /// bytes each is allocated: it must be non-negative and fit in what is left. Elements
    /// that can encode to nothing (arrays of empty arrays) are allowed up to
    /// [`Reader::MAX_EMPTY_ELEMENTS`] more than the bytes left, so memory stays bounded.
    pub fn array_len(&self, length: i64, min_elem: usize) -> Result<usize, DecodeErrorKind> {
        if length < 0 {
            return Err(DecodeErrorKind::NegativeLength(length));
        }
        // Saturating: a product past u64::MAX is more than any buffer holds either way.
        let needed = (length as u64).saturating_mul(min_elem as u64);
        let remaining = self.remaining() as u64;
        let too_many = if min_elem == 0 {
            length as u64 > remaining.saturating_add(Self::MAX_EMPTY_ELEMENTS as u64)
        } else {
            needed > remaining
        };
        if too_many {
            return Err(DecodeErrorKind::OversizedLength {
                length,
                needed,
                available: self.remaining(),
            });
        }
        Ok(length as usize)
    }
}

/// A primitive LCM type: its codec, element by element and for whole slices.
pub trait Primitive: Sized + Copy + Default {
    /// Encoded size in bytes.
    const SIZE: usize;
    fn encode(self, out: &mut Vec<u8>);
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeErrorKind>;

    /// Encodes a slice; the byte types override this with one copy.
    fn encode_slice(items: &[Self], out: &mut Vec<u8>) {
        out.reserve(items.len() * Self::SIZE);
        for &x in items {
            x.encode(out);
        }
    }

    /// Decodes `n` elements (the caller has checked `n` with [`Reader::array_len`]).
    fn decode_vec(r: &mut Reader<'_>, n: usize) -> Result<Vec<Self>, DecodeErrorKind> {
        let mut v = vec![Self::default(); n];
        Self::decode_into(r, &mut v)?;
        Ok(v)
    }

    /// Decodes into every element of `out`.
    fn decode_into(r: &mut Reader<'_>, out: &mut [Self]) -> Result<(), DecodeErrorKind> {
        let bytes = r.take(out.len() * Self::SIZE)?;
        let mut sub = Reader::new(bytes);
        for x in out.iter_mut() {
            *x = Self::decode(&mut sub)?;
        }
        Ok(())
    }
}

macro_rules! numeric_primitive {
    ($($t:ty),*) => {$(
        impl Primitive for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn encode(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_be_bytes());
            }
            #[inline]
            fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeErrorKind> {
                Ok(<$t>::from_be_bytes(r.array()?))
            }
            fn decode_into(r: &mut Reader<'_>, out: &mut [Self]) -> Result<(), DecodeErrorKind> {
                let bytes = r.take(out.len() * Self::SIZE)?;
                for (x, b) in out.iter_mut().zip(bytes.chunks_exact(Self::SIZE)) {
                    *x = <$t>::from_be_bytes(b.try_into().expect("chunk of SIZE bytes"));
                }
                Ok(())
            }
        }
    )*};
}
numeric_primitive!(i16, i32, i64, f32, f64);

impl Primitive for u8 {
    const SIZE: usize = 1;
    #[inline]
    fn encode(self, out: &mut Vec<u8>) {
        out.push(self);
    }
    #[inline]
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeErrorKind> {
        Ok(r.take(1)?[0])
    }
    fn encode_slice(items: &[Self], out: &mut Vec<u8>) {
        out.extend_from_slice(items);
    }
    fn decode_vec(r: &mut Reader<'_>, n: usize) -> Result<Vec<Self>, DecodeErrorKind> {
        Ok(r.take(n)?.to_vec())
    }
    fn decode_into(r: &mut Reader<'_>, out: &mut [Self]) -> Result<(), DecodeErrorKind> {
        out.copy_from_slice(r.take(out.len())?);
        Ok(())
    }
}

impl Primitive for i8 {
    const SIZE: usize = 1;
    #[inline]
    fn encode(self, out: &mut Vec<u8>) {
        out.push(self as u8);
    }
    #[inline]
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeErrorKind> {
        Ok(r.take(1)?[0] as i8)
    }
    fn encode_slice(items: &[Self], out: &mut Vec<u8>) {
        out.extend(items.iter().map(|&x| x as u8));
    }
}

/// LCM encodes a boolean as one byte; any non-zero byte reads as true, as in lcm-gen's C.
impl Primitive for bool {
    const SIZE: usize = 1;
    #[inline]
    fn encode(self, out: &mut Vec<u8>) {
        out.push(self as u8);
    }
    #[inline]
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeErrorKind> {
        Ok(r.take(1)?[0] != 0)
    }
}

/// Strings: int32 length counting the terminating NUL, the UTF-8 bytes, the NUL.
pub mod string {
    use super::{DecodeErrorKind, Reader};

    /// Encoded size of `s`.
    pub fn size(s: &str) -> usize {
        4 + s.len() + 1
    }

    /// Appends `s`; fails (with its length) if it is too long for an int32 length.
    pub fn encode(s: &str, out: &mut Vec<u8>) -> Result<(), usize> {
        let len = i32::try_from(s.len() + 1).map_err(|_| s.len())?;
        out.extend_from_slice(&len.to_be_bytes());
        out.extend_from_slice(s.as_bytes());
        out.push(0);
        Ok(())
    }

    pub fn decode(r: &mut Reader<'_>) -> Result<String, DecodeErrorKind> {
        let len = i32::from_be_bytes(r.take(4)?.try_into().expect("4 bytes"));
        if len <= 0 {
            return Err(DecodeErrorKind::BadStringLength(len as i64));
        }
        let bytes = r.take(len as usize)?;
        let (nul, text) = bytes.split_last().expect("len > 0");
        if *nul != 0 {
            return Err(DecodeErrorKind::MissingNul);
        }
        String::from_utf8(text.to_vec()).map_err(|_| DecodeErrorKind::InvalidUtf8)
    }
}

/// Builds a fixed-size array element by element, stopping at the first error.
pub fn try_array<T, E, const N: usize>(mut f: impl FnMut() -> Result<T, E>) -> Result<[T; N], E> {
    let mut items = Vec::with_capacity(N);
    for _ in 0..N {
        items.push(f()?);
    }
    Ok(items
        .try_into()
        .unwrap_or_else(|_| unreachable!("exactly N items were pushed")))
}

/// Checks a variable array against its size member before encoding.
pub fn check_len(
    type_name: &'static str,
    field: &'static str,
    actual: usize,
    expected: i64,
) -> Result<(), EncodeError> {
    if expected < 0 || actual as u64 != expected as u64 {
        return Err(EncodeError::LengthMismatch {
            type_name,
            field,
            expected,
            actual,
        });
    }
    Ok(())
}

/// A message type, seen from tools that only have bytes: its name, its fingerprint, a
/// decoder to the canonical dump and a sample encoder.
#[derive(Debug, Clone, Copy)]
pub struct TypeInfo {
    pub name: &'static str,
    pub fingerprint: u64,
    /// Decodes a whole message (fingerprint first) and dumps every field.
    pub dump: fn(&[u8]) -> Result<String, DecodeError>,
    /// Decodes a whole message and reports only whether it is valid.
    pub validate: fn(&[u8]) -> Result<(), DecodeError>,
    /// Encodes the sample value of `(seed, max_len)`.
    pub sample: fn(u64, usize) -> Vec<u8>,
    /// Decodes a whole message and encodes it again (what an LCM peer's re-encoding must equal).
    pub reencode: fn(&[u8]) -> Result<Vec<u8>, DecodeError>,
    /// The sample value of `(seed, max_len)` as the value itself reports it, for property tests.
    pub sampled: fn(u64, usize) -> crate::testing::Sampled,
}

impl TypeInfo {
    pub const fn of<M: Message + crate::Dump + crate::testing::Sample>() -> Self {
        Self {
            name: M::TYPE_NAME,
            fingerprint: M::FINGERPRINT,
            dump: |data| M::decode(data).map(|m| m.dump_string()),
            validate: |data| M::decode(data).map(|_| ()),
            sample: |seed, max_len| {
                let m = M::sample(&mut crate::testing::SampleGen::new(seed, max_len));
                m.encode().expect("samples have consistent sizes")
            },
            reencode: |data| {
                let m = M::decode(data)?;
                Ok(m.encode().expect("a decoded message has consistent sizes"))
            },
            sampled: |seed, max_len| {
                let m = M::sample(&mut crate::testing::SampleGen::new(seed, max_len));
                crate::testing::Sampled {
                    bytes: m.encode().expect("samples have consistent sizes"),
                    encoded_size: m.encoded_size(),
                    dump: m.dump_string(),
                }
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_len_reports_what_the_elements_need_saturating() {
        let r = Reader::new(&[0; 10]);
        assert_eq!(r.array_len(2, 5), Ok(2));
        assert_eq!(
            r.array_len(3, 4),
            Err(DecodeErrorKind::OversizedLength {
                length: 3,
                needed: 12,
                available: 10
            })
        );
        assert_eq!(
            r.array_len(i64::MAX, 8),
            Err(DecodeErrorKind::OversizedLength {
                length: i64::MAX,
                needed: u64::MAX,
                available: 10
            })
        );
        assert_eq!(r.array_len(-1, 1), Err(DecodeErrorKind::NegativeLength(-1)));
        let empty_elements = 10 + Reader::MAX_EMPTY_ELEMENTS;
        assert_eq!(r.array_len(empty_elements as i64, 0), Ok(empty_elements));
        assert!(matches!(
            r.array_len(empty_elements as i64 + 1, 0),
            Err(DecodeErrorKind::OversizedLength { needed: 0, .. })
        ));
    }
}

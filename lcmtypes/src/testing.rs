//! Generic helpers for tests and tools: deterministic sample values ([`Sample`]) and a
//! canonical text dump of every field ([`Dump`]). The dump is the format the interop peers
//! (C and Python) print too: one line per scalar, `path value`, integers in decimal,
//! floating-point numbers as the hex of their bits, strings as the hex of their bytes
//! (`s:` + hex), booleans as 0 or 1.

use std::fmt::Write;

/// A small deterministic generator (splitmix64) for sample values.
#[derive(Debug, Clone)]
pub struct SampleGen {
    state: u64,
    /// Variable-length arrays get at most this many elements.
    pub max_len: usize,
}

impl SampleGen {
    pub fn new(seed: u64, max_len: usize) -> Self {
        Self {
            state: seed ^ 0x9e37_79b9_7f4a_7c15,
            max_len,
        }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A length for a variable array, 0 ..= max_len.
    pub fn length(&mut self) -> usize {
        (self.next_u64() % (self.max_len as u64 + 1)) as usize
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next_u64() % items.len() as u64) as usize]
    }
}

/// Values a [`SampleGen`] can make. Generated message types implement it, with every size
/// member consistent with its arrays.
pub trait Sample: Sized {
    fn sample(g: &mut SampleGen) -> Self;
}

macro_rules! sample_int {
    ($($t:ty),*) => {$(
        impl Sample for $t {
            fn sample(g: &mut SampleGen) -> Self { g.next_u64() as $t }
        }
    )*};
}
sample_int!(i8, u8, i16, i32, i64);

impl Sample for bool {
    fn sample(g: &mut SampleGen) -> Self {
        g.next_u64() & 1 == 1
    }
}

// Floats: mostly ordinary values, sometimes the special ones. The only NaN is the canonical
// quiet one, which every peer (C, Python's float32 round trip) preserves bit for bit.
impl Sample for f64 {
    fn sample(g: &mut SampleGen) -> Self {
        match g.next_u64() % 8 {
            0 => g.pick(&[
                0.0,
                -0.0,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                5e-324,
            ]),
            1 => f64::from_bits(g.next_u64() & !(0x7ff << 52) | (0x3ff << 52)),
            _ => (g.next_u64() as i64 as f64) / (1u64 << (g.next_u64() % 64)) as f64,
        }
    }
}

impl Sample for f32 {
    fn sample(g: &mut SampleGen) -> Self {
        match g.next_u64() % 8 {
            0 => g.pick(&[0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1e-45]),
            _ => (g.next_u64() as i32 as f32) / (1u32 << (g.next_u64() % 32)) as f32,
        }
    }
}

impl Sample for String {
    fn sample(g: &mut SampleGen) -> Self {
        const PIECES: &[&str] = &["a", "Z", "0", " ", "_", "é", "ß", "→", "日本", "🤖", "\t"];
        let n = g.length();
        (0..n).map(|_| g.pick(PIECES)).collect()
    }
}

impl<T: Sample, const N: usize> Sample for [T; N] {
    fn sample(g: &mut SampleGen) -> Self {
        std::array::from_fn(|_| T::sample(g))
    }
}

/// A sample value as it reports itself: its encoding, its `encoded_size()` and its dump.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sampled {
    pub bytes: Vec<u8>,
    pub encoded_size: usize,
    pub dump: String,
}

/// The canonical dump: one `path value` line per scalar.
pub trait Dump {
    fn dump(&self, path: &str, out: &mut String);

    /// The whole dump of a top-level value.
    fn dump_string(&self) -> String {
        let mut s = String::new();
        self.dump("", &mut s);
        s
    }
}

/// `path.field`, or `field` at the top.
pub fn join(path: &str, field: &str) -> String {
    if path.is_empty() {
        field.to_owned()
    } else {
        format!("{path}.{field}")
    }
}

macro_rules! dump_int {
    ($($t:ty),*) => {$(
        impl Dump for $t {
            fn dump(&self, path: &str, out: &mut String) {
                let _ = writeln!(out, "{path} {self}");
            }
        }
    )*};
}
dump_int!(i8, u8, i16, i32, i64);

impl Dump for bool {
    fn dump(&self, path: &str, out: &mut String) {
        let _ = writeln!(out, "{path} {}", *self as u8);
    }
}

impl Dump for f32 {
    fn dump(&self, path: &str, out: &mut String) {
        let _ = writeln!(out, "{path} 0x{:08x}", self.to_bits());
    }
}

impl Dump for f64 {
    fn dump(&self, path: &str, out: &mut String) {
        let _ = writeln!(out, "{path} 0x{:016x}", self.to_bits());
    }
}

impl Dump for String {
    fn dump(&self, path: &str, out: &mut String) {
        let _ = write!(out, "{path} s:");
        for b in self.as_bytes() {
            let _ = write!(out, "{b:02x}");
        }
        out.push('\n');
    }
}

impl<T: Dump> Dump for [T] {
    fn dump(&self, path: &str, out: &mut String) {
        for (i, x) in self.iter().enumerate() {
            x.dump(&format!("{path}[{i}]"), out);
        }
    }
}

impl<T: Dump, const N: usize> Dump for [T; N] {
    fn dump(&self, path: &str, out: &mut String) {
        self.as_slice().dump(path, out);
    }
}

impl<T: Dump> Dump for Vec<T> {
    fn dump(&self, path: &str, out: &mut String) {
        self.as_slice().dump(path, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dump_format() {
        let mut s = String::new();
        1.5f64.dump("a", &mut s);
        (-1i8).dump("b", &mut s);
        "hé".to_owned().dump("c", &mut s);
        vec![true, false].dump("d", &mut s);
        assert_eq!(
            s,
            "a 0x3ff8000000000000\nb -1\nc s:68c3a9\nd[0] 1\nd[1] 0\n"
        );
    }

    #[test]
    fn sample_gen_is_deterministic() {
        let a: Vec<u64> = {
            let mut g = SampleGen::new(7, 4);
            (0..10).map(|_| g.next_u64()).collect()
        };
        let mut g = SampleGen::new(7, 4);
        assert_eq!(a, (0..10).map(|_| g.next_u64()).collect::<Vec<_>>());
    }
}

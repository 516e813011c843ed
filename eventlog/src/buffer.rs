//! A window onto a byte stream, addressed by absolute offsets, that reads on demand and in
//! bounded chunks: asking for a billion bytes of a ten-byte stream allocates ten bytes' worth
//! (plus one chunk).

use std::io::{self, Read};

/// The most one `read` call asks for.
const CHUNK: usize = 64 * 1024;

/// The least the first `read` call asks for; each `read` that gets all it asked for doubles
/// this, up to [`CHUNK`], so small logs stay cheap and big ones are read in big chunks.
const MIN_CHUNK: usize = 4 * 1024;

/// Consumed bytes are dropped from the front once there are this many.
const COMPACT_AT: usize = 1 << 20;

/// The window: `storage[0]` is the stream's byte at offset `base`; `storage[..filled]` has
/// been read, the rest is scratch space kept between reads (so it is zeroed only once).
#[derive(Debug)]
pub(crate) struct Window<R> {
    src: R,
    storage: Vec<u8>,
    filled: usize,
    base: u64,
    eof: bool,
    /// The least the next `read` asks for.
    chunk: usize,
}

impl<R: Read> Window<R> {
    pub fn new(src: R) -> Self {
        Self {
            src,
            storage: Vec::new(),
            filled: 0,
            base: 0,
            eof: false,
            chunk: MIN_CHUNK,
        }
    }

    /// The offset just past the last byte read so far.
    pub fn end(&self) -> u64 {
        self.base + self.filled as u64
    }

    /// Reads until the window reaches offset `to` or the stream ends. Each `read` asks for
    /// what is missing, at least the current chunk and at most [`CHUNK`] bytes, and takes
    /// what it gets, so a pipe's bytes are used as they arrive.
    pub fn fill(&mut self, to: u64) -> io::Result<()> {
        while self.end() < to && !self.eof {
            let missing = usize::try_from(to - self.end()).unwrap_or(CHUNK);
            let want = missing.clamp(self.chunk, CHUNK);
            if self.storage.len() < self.filled + want {
                self.storage.resize(self.filled + want, 0);
            }
            let space = &mut self.storage[self.filled..self.filled + want];
            let got = loop {
                match self.src.read(space) {
                    Ok(n) => break n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => return Err(e),
                }
            };
            self.filled += got.min(want);
            if got >= want {
                self.chunk = (self.chunk * 2).min(CHUNK);
            }
            if got == 0 {
                self.eof = true;
            }
        }
        Ok(())
    }

    /// The bytes of `from..to` that have been read (shorter than asked near the end).
    /// `from` must not lie before the window.
    pub fn get(&self, from: u64, to: u64) -> &[u8] {
        debug_assert!(from >= self.base, "offset {from} was discarded");
        let lo = clamp(from.saturating_sub(self.base), self.filled);
        let hi = clamp(to.saturating_sub(self.base), self.filled).max(lo);
        &self.storage[lo..hi]
    }

    /// Says the bytes before `offset` are no longer needed.
    pub fn release(&mut self, offset: u64) {
        let n = clamp(offset.saturating_sub(self.base), self.filled);
        if n == self.filled || n >= COMPACT_AT {
            self.storage.copy_within(n..self.filled, 0);
            self.filled -= n;
            self.base += n as u64;
            let keep = (COMPACT_AT + CHUNK).max(self.filled + CHUNK);
            if self.storage.len() > 4 * keep {
                self.storage.truncate(keep);
                self.storage.shrink_to_fit();
            }
        }
    }

    /// Bytes currently allocated (for tests of the allocation bound).
    #[cfg(test)]
    pub fn capacity(&self) -> usize {
        self.storage.capacity()
    }
}

fn clamp(n: u64, max: usize) -> usize {
    usize::try_from(n).map_or(max, |n| n.min(max))
}

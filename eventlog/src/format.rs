//! The constants of the on-disk format and the header codec.

/// The sync word that starts every event (`MAGIC` in liblcm's `eventlog.c`).
pub const SYNC: u32 = 0xEDA1_DA01;

/// Bytes in an event header: sync, event number, timestamp, channel length, data length.
pub const HEADER_LEN: usize = 4 + 8 + 8 + 4 + 4;

/// The longest channel name an event may carry: liblcm's reader rejects a channel length
/// outside `1..1000`. (Publishing over LCM is limited further, to 63 bytes.)
pub const MAX_CHANNEL_LEN: u32 = 999;

/// The default bound on an event's data length: `LCM_MAX_MESSAGE_SIZE` (256 MiB), the largest
/// message LCM carries. A header claiming more is treated as damage.
pub const DEFAULT_MAX_DATA_LEN: u32 = 1 << 28;

/// The highest data-length bound a reader accepts: liblcm reads the length as a signed
/// 32-bit integer and rejects negative values.
pub const MAX_DATA_LEN_LIMIT: u32 = i32::MAX as u32;

/// The fields of an event header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Header {
    pub number: u64,
    pub timestamp_us: u64,
    pub channel_len: u32,
    pub data_len: u32,
}

impl Header {
    /// The header as written to disk.
    pub fn encode(&self) -> [u8; HEADER_LEN] {
        let mut out = [0u8; HEADER_LEN];
        out[0..4].copy_from_slice(&SYNC.to_be_bytes());
        out[4..12].copy_from_slice(&self.number.to_be_bytes());
        out[12..20].copy_from_slice(&self.timestamp_us.to_be_bytes());
        out[20..24].copy_from_slice(&self.channel_len.to_be_bytes());
        out[24..28].copy_from_slice(&self.data_len.to_be_bytes());
        out
    }

    /// Reads the fields of a whole header (the sync word is not checked here).
    pub fn decode(b: &[u8; HEADER_LEN]) -> Self {
        Self {
            number: u64_at(b, 4),
            timestamp_us: u64_at(b, 12),
            channel_len: u32_at(b, 20),
            data_len: u32_at(b, 24),
        }
    }
}

/// The big-endian u32 at `at` (the caller guarantees 4 bytes).
pub(crate) fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    w.copy_from_slice(&b[at..at + 4]);
    u32::from_be_bytes(w)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_be_bytes(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_layout_is_big_endian() {
        let h = Header {
            number: 0x0102_0304_0506_0708,
            timestamp_us: 0x1112_1314_1516_1718,
            channel_len: 0x2122_2324,
            data_len: 0x3132_3334,
        };
        let b = h.encode();
        assert_eq!(&b[..4], &[0xED, 0xA1, 0xDA, 0x01]);
        assert_eq!(&b[4..12], &[1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(&b[20..24], &[0x21, 0x22, 0x23, 0x24]);
        assert_eq!(&b[24..28], &[0x31, 0x32, 0x33, 0x34]);
        assert_eq!(Header::decode(&b), h);
    }
}

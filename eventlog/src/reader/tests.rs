use std::io::{self, Read};

use super::*;
use crate::LogWriter;

/// A small log: events of varied channels and sizes, payload bytes below 0xED so no sync
/// word appears by accident. Returns the bytes and each event with its offset.
fn sample_log(n: usize) -> (Vec<u8>, Vec<(u64, Event)>) {
    let mut w = LogWriter::new(Vec::new());
    let mut events = Vec::new();
    let mut offset = 0;
    for i in 0..n {
        let channel = format!("CH_{}", "X".repeat(i % 4));
        let data: Vec<u8> = (0..(i * 13) % 40)
            .map(|j| ((i * 7 + j) % 200) as u8)
            .collect();
        let ts = 1_700_000_000_000_000 + i as u64 * 10_000;
        let number = w.write(ts, &channel, &data).unwrap();
        events.push((
            offset,
            Event {
                number,
                timestamp_us: ts,
                channel,
                data,
            },
        ));
        offset = w.bytes_written();
    }
    (w.into_inner().unwrap(), events)
}

fn read_all(bytes: &[u8]) -> Vec<Item> {
    LogReader::new(bytes).map(|r| r.unwrap()).collect()
}

fn events_of(items: &[Item]) -> Vec<(u64, Event)> {
    items
        .iter()
        .filter_map(|i| match i {
            Item::Event { offset, event } => Some((*offset, event.clone())),
            _ => None,
        })
        .collect()
}

fn skipped_of(items: &[Item]) -> Vec<Skipped> {
    items
        .iter()
        .filter_map(|i| match i {
            Item::Skipped(s) => Some(*s),
            _ => None,
        })
        .collect()
}

/// The items tile the log: each starts where the previous ended, the last ends at `len`.
fn assert_tiles(items: &[Item], len: u64) {
    let mut at = 0;
    for item in items {
        let (start, size) = match item {
            Item::Event { offset, event } => (
                *offset,
                (HEADER_LEN + event.channel.len() + event.data.len()) as u64,
            ),
            Item::Skipped(s) => (s.offset, s.len),
            Item::Truncated(t) => (t.offset, t.len),
        };
        assert_eq!(start, at, "gap or overlap before {item:?}");
        assert!(size > 0, "empty item {item:?}");
        at += size;
    }
    assert_eq!(at, len, "items do not reach the end of the log");
    let truncations = items
        .iter()
        .filter(|i| matches!(i, Item::Truncated(_)))
        .count();
    assert!(truncations <= 1);
    if truncations == 1 {
        assert!(matches!(items.last(), Some(Item::Truncated(_))));
    }
}

/// Hands out at most `chunk` bytes per `read`.
struct Trickle<'a> {
    data: &'a [u8],
    chunk: usize,
}

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.chunk.min(buf.len()).min(self.data.len());
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        Ok(n)
    }
}

#[test]
fn round_trip() {
    let (bytes, events) = sample_log(12);
    let items = read_all(&bytes);
    assert_eq!(events_of(&items), events);
    assert_eq!(items.len(), events.len());
    assert_tiles(&items, bytes.len() as u64);
    assert_eq!(
        events.iter().map(|(_, e)| e.number).collect::<Vec<_>>(),
        (0..12).collect::<Vec<_>>()
    );
}

#[test]
fn round_trip_through_tiny_reads() {
    let (bytes, events) = sample_log(9);
    let reader = LogReader::new(Trickle {
        data: &bytes,
        chunk: 3,
    });
    let items: Vec<Item> = reader.map(|r| r.unwrap()).collect();
    assert_eq!(events_of(&items), events);
}

#[test]
fn empty_log_has_no_items() {
    assert!(read_all(&[]).is_empty());
}

#[test]
fn header_bytes_match_lcm_layout() {
    let mut w = LogWriter::new(Vec::new());
    w.write(0x0102_0304_0506_0708, "AB", &[9, 8, 7]).unwrap();
    w.write(5, "C", &[]).unwrap();
    let bytes = w.into_inner().unwrap();
    let mut expected = vec![0xED, 0xA1, 0xDA, 0x01, 0, 0, 0, 0, 0, 0, 0, 0];
    expected.extend_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8, 0, 0, 0, 2, 0, 0, 0, 3]);
    expected.extend_from_slice(b"AB");
    expected.extend_from_slice(&[9, 8, 7]);
    expected.extend_from_slice(&[0xED, 0xA1, 0xDA, 0x01, 0, 0, 0, 0, 0, 0, 0, 1]);
    expected.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 1, 0, 0, 0, 0]);
    expected.extend_from_slice(b"C");
    assert_eq!(bytes, expected);
}

#[test]
fn zero_length_data() {
    let mut w = LogWriter::new(Vec::new());
    w.write(1, "EMPTY", &[]).unwrap();
    w.write(2, "EMPTY", &[]).unwrap();
    let bytes = w.into_inner().unwrap();
    let events = events_of(&read_all(&bytes));
    assert_eq!(events.len(), 2);
    assert!(events.iter().all(|(_, e)| e.data.is_empty()));
    assert_eq!(events[1].0, (HEADER_LEN + 5) as u64);
}

#[test]
fn large_event() {
    let big: Vec<u8> = (0..3_000_000u32).map(|i| (i % 251) as u8).collect();
    let mut w = LogWriter::new(Vec::new());
    w.write(1, "SMALL", b"x").unwrap();
    w.write(2, "CAMERA_RGB", &big).unwrap();
    w.write(3, "SMALL", b"y").unwrap();
    let bytes = w.into_inner().unwrap();
    let reader = LogReader::new(Trickle {
        data: &bytes,
        chunk: 100_000,
    });
    let items: Vec<Item> = reader.map(|r| r.unwrap()).collect();
    let events = events_of(&items);
    assert_eq!(events.len(), 3);
    assert_eq!(events[1].1.data, big);
    assert_eq!(events[2].1.data, b"y");
    assert_tiles(&items, bytes.len() as u64);
}

#[test]
fn truncated_at_every_offset() {
    let (bytes, events) = sample_log(6);
    for cut in 0..=bytes.len() {
        let items = read_all(&bytes[..cut]);
        assert_tiles(&items, cut as u64);
        assert!(skipped_of(&items).is_empty(), "cut {cut}: {items:?}");
        let whole: Vec<_> = events
            .iter()
            .filter(|(off, e)| *off as usize + HEADER_LEN + e.channel.len() + e.data.len() <= cut)
            .cloned()
            .collect();
        assert_eq!(events_of(&items), whole, "cut {cut}");
        let boundary = cut == bytes.len() || events.iter().any(|(off, _)| *off as usize == cut);
        match items.last() {
            Some(Item::Truncated(t)) => {
                assert!(!boundary, "cut {cut}");
                let next = events.get(whole.len()).expect("a cut event");
                assert_eq!(t.offset, next.0, "cut {cut}");
                assert_eq!(t.len, cut as u64 - next.0, "cut {cut}");
            }
            _ => assert!(boundary, "cut {cut} not reported: {items:?}"),
        }
    }
}

#[test]
fn truncated_event_whose_data_holds_sync_bytes() {
    let mut w = LogWriter::new(Vec::new());
    w.write(1, "A", b"first").unwrap();
    let start = w.bytes_written();
    w.write(2, "B", &[1, 2, 0xED, 0xA1, 0xDA, 0x01, 0, 0, 0xED, 7])
        .unwrap();
    let bytes = w.into_inner().unwrap();
    for cut in start as usize + HEADER_LEN + 2..bytes.len() {
        let items = read_all(&bytes[..cut]);
        assert_eq!(items.len(), 2, "cut {cut}: {items:?}");
        assert_eq!(
            items[1],
            Item::Truncated(Truncated {
                offset: start,
                len: cut as u64 - start,
            }),
            "cut {cut}"
        );
    }
}

#[test]
fn damaged_sync_word_is_skipped() {
    let (mut bytes, events) = sample_log(6);
    let (off, ev) = &events[2];
    bytes[*off as usize + 1] ^= 0x40;
    let items = read_all(&bytes);
    assert_tiles(&items, bytes.len() as u64);
    let expect: Vec<_> = events.iter().filter(|(o, _)| o != off).cloned().collect();
    assert_eq!(events_of(&items), expect);
    assert_eq!(
        skipped_of(&items),
        vec![Skipped {
            offset: *off,
            len: (HEADER_LEN + ev.channel.len() + ev.data.len()) as u64,
            reason: SkipReason::BadSync,
        }]
    );
}

#[test]
fn overwritten_middle_is_skipped_in_one_range() {
    let (mut bytes, events) = sample_log(7);
    let from = events[2].0 as usize + 3;
    let to = events[4].0 as usize + 10;
    bytes[from..to].fill(0x55);
    let items = read_all(&bytes);
    assert_tiles(&items, bytes.len() as u64);
    let kept: Vec<_> = [0, 1, 5, 6].iter().map(|&i| events[i].clone()).collect();
    assert_eq!(events_of(&items), kept);
    assert_eq!(
        skipped_of(&items),
        vec![Skipped {
            offset: events[2].0,
            len: events[5].0 - events[2].0,
            reason: SkipReason::BadSync,
        }]
    );
}

#[test]
fn garbage_between_events_is_skipped() {
    let (bytes, events) = sample_log(5);
    let at = events[3].0 as usize;
    let garbage = [0xED, 0xA1, 0x00, 0x17, 0xED, 0xED, 0x01, 0x02, 0x03];
    let mut damaged = bytes[..at].to_vec();
    damaged.extend_from_slice(&garbage);
    damaged.extend_from_slice(&bytes[at..]);
    let items = read_all(&damaged);
    assert_tiles(&items, damaged.len() as u64);
    let got: Vec<Event> = events_of(&items).into_iter().map(|(_, e)| e).collect();
    let want: Vec<Event> = events.into_iter().map(|(_, e)| e).collect();
    assert_eq!(got, want);
    assert_eq!(
        skipped_of(&items),
        vec![Skipped {
            offset: at as u64,
            len: garbage.len() as u64,
            reason: SkipReason::BadSync,
        }]
    );
}

#[test]
fn garbage_at_the_start_and_end() {
    let (bytes, events) = sample_log(3);
    let mut damaged = b"not a log".to_vec();
    damaged.extend_from_slice(&bytes);
    damaged.extend_from_slice(b"tail");
    let items = read_all(&damaged);
    assert_tiles(&items, damaged.len() as u64);
    assert_eq!(events_of(&items).len(), events.len());
    let skipped = skipped_of(&items);
    assert_eq!(skipped.len(), 2);
    assert_eq!((skipped[0].offset, skipped[0].len), (0, 9));
    assert_eq!(skipped[1].offset, 9 + bytes.len() as u64);
    assert_eq!(skipped[1].len, 4);
}

fn set_u32(bytes: &mut [u8], at: usize, v: u32) {
    bytes[at..at + 4].copy_from_slice(&v.to_be_bytes());
}

#[test]
fn impossible_lengths_are_skipped() {
    for (field, value, reason) in [
        (20, 0, SkipReason::BadChannelLength(0)),
        (20, 1000, SkipReason::BadChannelLength(1000)),
        (24, u32::MAX, SkipReason::BadDataLength(u32::MAX)),
        (
            24,
            DEFAULT_MAX_DATA_LEN + 1,
            SkipReason::BadDataLength(DEFAULT_MAX_DATA_LEN + 1),
        ),
    ] {
        let (mut bytes, events) = sample_log(5);
        let off = events[1].0 as usize;
        set_u32(&mut bytes, off + field, value);
        let items = read_all(&bytes);
        assert_tiles(&items, bytes.len() as u64);
        assert_eq!(events_of(&items).len(), 4, "{reason:?}");
        let skipped = skipped_of(&items);
        assert_eq!(skipped.len(), 1, "{reason:?}");
        assert_eq!(skipped[0].offset, off as u64);
        assert_eq!(skipped[0].len, events[2].0 - events[1].0);
        assert_eq!(skipped[0].reason, reason);
    }
}

#[test]
fn grown_data_length_overlapping_later_events_is_skipped() {
    let (mut bytes, events) = sample_log(6);
    let off = events[1].0 as usize;
    let data_len = events[1].1.data.len() as u32;
    set_u32(&mut bytes, off + 24, data_len + 7);
    let items = read_all(&bytes);
    assert_tiles(&items, bytes.len() as u64);
    let expect: Vec<_> = events
        .iter()
        .filter(|(o, _)| *o != off as u64)
        .cloned()
        .collect();
    assert_eq!(events_of(&items), expect);
    assert_eq!(
        skipped_of(&items),
        vec![Skipped {
            offset: off as u64,
            len: events[2].0 - events[1].0,
            reason: SkipReason::Overlap,
        }]
    );
}

#[test]
fn data_length_past_the_end_before_later_events_is_skipped() {
    let (mut bytes, events) = sample_log(4);
    let off = events[1].0 as usize;
    set_u32(&mut bytes, off + 24, 1 << 20);
    let items = read_all(&bytes);
    assert_tiles(&items, bytes.len() as u64);
    assert_eq!(events_of(&items).len(), 3);
    assert_eq!(
        skipped_of(&items),
        vec![Skipped {
            offset: off as u64,
            len: events[2].0 - events[1].0,
            reason: SkipReason::PastEnd,
        }]
    );
}

#[test]
fn channel_with_nul_or_bad_utf8_is_skipped() {
    for bad in [0x00u8, 0xFF] {
        let (mut bytes, events) = sample_log(4);
        let off = events[2].0 as usize;
        bytes[off + HEADER_LEN] = bad;
        let items = read_all(&bytes);
        assert_tiles(&items, bytes.len() as u64);
        assert_eq!(events_of(&items).len(), 3);
        let skipped = skipped_of(&items);
        assert_eq!(skipped.len(), 1);
        assert_eq!(skipped[0].offset, off as u64);
        assert_eq!(skipped[0].reason, SkipReason::BadChannelName);
    }
}

#[test]
fn bogus_data_length_does_not_allocate_it() {
    let mut bytes = LogWriter::new(Vec::new());
    bytes.write(1, "A", b"abc").unwrap();
    let mut bytes = bytes.into_inner().unwrap();
    set_u32(&mut bytes, 24, DEFAULT_MAX_DATA_LEN);
    let mut reader = LogReader::new(&bytes[..]);
    let item = reader.next_item().unwrap();
    assert_eq!(
        item,
        Some(Item::Truncated(Truncated {
            offset: 0,
            len: bytes.len() as u64,
        }))
    );
    assert!(
        reader.buffer_capacity() < 1 << 20,
        "{}",
        reader.buffer_capacity()
    );
    assert_eq!(reader.next_item().unwrap(), None);
}

#[test]
fn max_data_len_is_configurable() {
    let mut w = LogWriter::new(Vec::new());
    w.write(1, "A", &[1; 100]).unwrap();
    w.write(2, "B", &[2; 10]).unwrap();
    let bytes = w.into_inner().unwrap();
    let items: Vec<Item> = LogReader::new(&bytes[..])
        .with_max_data_len(50)
        .map(|r| r.unwrap())
        .collect();
    assert_tiles(&items, bytes.len() as u64);
    assert_eq!(skipped_of(&items)[0].reason, SkipReason::BadDataLength(100));
    assert_eq!(events_of(&items)[0].1.channel, "B");
}

/// Every single-byte change to every header: no panic, the items tile the log, and every
/// event whose bytes were not touched and that no delivered event swallowed is delivered.
#[test]
fn every_header_byte_damaged() {
    let (bytes, events) = sample_log(5);
    for (k, (off, _)) in events.iter().enumerate() {
        for field_byte in 0..HEADER_LEN {
            for mask in [0x01u8, 0x80, 0xFF] {
                let mut damaged = bytes.clone();
                let at = *off as usize + field_byte;
                damaged[at] ^= mask;
                let items = read_all(&damaged);
                assert_tiles(&items, damaged.len() as u64);
                let got = events_of(&items);
                for (j, (o, e)) in events.iter().enumerate() {
                    if j == k {
                        continue;
                    }
                    let swallowed = got.iter().any(|(go, ge)| {
                        *go < *o && go + (HEADER_LEN + ge.channel.len() + ge.data.len()) as u64 > *o
                    });
                    assert!(
                        swallowed || got.contains(&(*o, e.clone())),
                        "event {j} lost after byte {at} ^= {mask:#x}: {items:?}"
                    );
                }
            }
        }
    }
}

struct Failing;

impl Read for Failing {
    fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
        Err(io::Error::other("disk on fire"))
    }
}

#[test]
fn io_error_is_reported_once() {
    let mut reader = LogReader::new(Failing);
    assert!(matches!(reader.next(), Some(Err(EventLogError::Io(_)))));
    assert!(reader.next().is_none());
}

#[test]
fn writer_refuses_what_readers_reject() {
    let mut w = LogWriter::new(Vec::new());
    assert!(matches!(
        w.write(0, "", b""),
        Err(EventLogError::BadChannel { .. })
    ));
    assert!(matches!(
        w.write(0, &"x".repeat(1000), b""),
        Err(EventLogError::BadChannel { .. })
    ));
    assert!(matches!(
        w.write(0, "A\0B", b""),
        Err(EventLogError::BadChannel { .. })
    ));
    assert_eq!(w.write(0, &"x".repeat(999), b"").unwrap(), 0);
    assert_eq!(w.events_written(), 1);
}

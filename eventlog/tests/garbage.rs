//! Garbage in, events out: seeded batches of damaged logs (valid logs with bytes flipped,
//! set, overwritten, inserted, deleted, duplicated, cut off, header lengths set to impossible
//! values, fake sync words planted) and of random bytes. Each read runs under
//! `catch_unwind`; a panic or a broken invariant of [`check`] fails the test with the log in
//! hex. On top of [`check`]'s invariants, for damaged logs: every event whose bytes were not
//! touched is delivered at its new offset with its original content, unless an event whose
//! lengths were damaged swallowed it (which `check` restricts to events ending on a sync word).

#[path = "garbage/check.rs"]
mod check;

use std::panic::{catch_unwind, AssertUnwindSafe};

use eventlog::{Event, Item, LogWriter, SkipReason, HEADER_LEN, SYNC};

const DAMAGED_LOGS: usize = 8_000;
const RANDOM_LOGS: usize = 3_000;

/// The sync word's first byte: kept out of generated events so that every untouched event is
/// clean in [`check`]'s sense.
const ED: u8 = SYNC.to_be_bytes()[0];

/// A seeded splitmix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }

    /// A byte other than 0xED, often one of the sync word's others.
    fn clean_byte(&mut self) -> u8 {
        match self.below(4) {
            0 => self.pick(&[0xa1, 0xda, 0x01, 0x00, 0xff]),
            _ => match self.next() as u8 {
                ED => 0xec,
                b => b,
            },
        }
    }
}

/// A log with bytes that remember where they came from: `origin[i]` is the index in the
/// original log of byte `i`, or `None` for bytes the damage wrote.
struct Damaged {
    bytes: Vec<u8>,
    origin: Vec<Option<usize>>,
}

impl Damaged {
    fn new(bytes: Vec<u8>) -> Self {
        let origin = (0..bytes.len()).map(Some).collect();
        Self { bytes, origin }
    }

    fn set(&mut self, at: usize, b: u8) {
        if at < self.bytes.len() {
            self.bytes[at] = b;
            self.origin[at] = None;
        }
    }

    fn insert(&mut self, at: usize, new: &[u8]) {
        self.bytes.splice(at..at, new.iter().copied());
        self.origin.splice(at..at, new.iter().map(|_| None));
    }

    fn delete(&mut self, from: usize, to: usize) {
        self.bytes.drain(from..to);
        self.origin.drain(from..to);
    }

    /// Where original byte `i` is now, if it is still there untouched.
    fn position_of(&self, i: usize) -> Option<usize> {
        self.origin.iter().position(|&o| o == Some(i))
    }
}

/// `n`, or a little less, so that its big-endian bytes hold no 0xED (for small `n`).
fn without_ed(mut n: usize) -> usize {
    while (n as u64).to_be_bytes().contains(&ED) {
        n -= 1;
    }
    n
}

/// A valid log of `n` events with no 0xED byte after any sync word; returns the bytes and
/// each event with its offset.
fn clean_log(rng: &mut Rng, n: usize) -> (Vec<u8>, Vec<(usize, Event)>) {
    // "" stands for a long channel name.
    const CHANNELS: &[&str] = &["A", "SELF_EVIDENCE", "JOINT_STATE", "é→日本", ""];
    let mut w = LogWriter::new(Vec::new());
    let mut events = Vec::new();
    let mut offset = 0;
    for _ in 0..n {
        let channel = match rng.pick(CHANNELS) {
            "" => "C".repeat(without_ed(1 + rng.below(300))),
            c => c.to_owned(),
        };
        let len = without_ed(rng.pick(&[0, 1, 7, 8, 40, 200, 236, 1000]) + rng.below(8));
        let data: Vec<u8> = (0..len).map(|_| rng.clean_byte()).collect();
        let timestamp_us =
            u64::from_be_bytes(
                (rng.next() >> 8)
                    .to_be_bytes()
                    .map(|b| if b == ED { 0 } else { b }),
            );
        let number = w
            .write(timestamp_us, &channel, &data)
            .expect("a loggable event");
        let event = Event {
            number,
            timestamp_us,
            channel,
            data,
        };
        let size = HEADER_LEN + event.channel.len() + event.data.len();
        events.push((offset, event));
        offset += size;
    }
    let bytes = w.into_inner().expect("writing to memory");
    assert_eq!(bytes.len(), offset);
    assert!(
        events.iter().all(|(o, e)| {
            let size = HEADER_LEN + e.channel.len() + e.data.len();
            !bytes[o + 1..o + size].contains(&ED)
        }),
        "the generator put 0xED inside an event"
    );
    (bytes, events)
}

/// Lengths that break a header: zero, the bounds, just past them, the extremes.
const LENGTHS: &[u32] = &[
    0,
    1,
    2,
    28,
    999,
    1000,
    0xffff,
    1 << 28,
    (1 << 28) + 1,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
];

/// One random piece of damage; `events` are the original events (to aim at their headers).
fn damage(rng: &mut Rng, log: &mut Damaged, events: &[(usize, Event)]) {
    let len = log.bytes.len();
    let at = rng.below(len);
    match rng.below(11) {
        0 => {
            let b = log.bytes.get(at).copied().unwrap_or(0) ^ 1 << rng.below(8);
            log.set(at, b);
        }
        1 => log.set(at, rng.pick(&[0x00, 0xff, 0x7f, 0x80, ED])),
        2 => log.delete(rng.below(len + 1), len),
        3 => {
            let new: Vec<u8> = (0..1 + rng.below(40)).map(|_| rng.next() as u8).collect();
            log.insert(rng.below(len + 1), &new);
        }
        4 => {
            let to = (at + 1 + rng.below(64)).min(len);
            log.delete(at.min(to), to);
        }
        5 | 6 if !events.is_empty() => {
            // A header's channel or data length, where the event now is.
            let (o, _) = &events[rng.below(events.len())];
            let field = o + rng.pick(&[20, 24]);
            if let Some(p) = log.position_of(field) {
                for (k, b) in rng.pick(LENGTHS).to_be_bytes().into_iter().enumerate() {
                    log.set(p + k, b);
                }
            }
        }
        7 => {
            // A fake event start: sync word, then a plausible or absurd header.
            let mut fake = SYNC.to_be_bytes().to_vec();
            fake.extend((0..16).map(|_| rng.next() as u8));
            fake.extend_from_slice(&(1 + rng.below(20) as u32).to_be_bytes());
            fake.extend_from_slice(&rng.pick(LENGTHS).min(rng.below(3000) as u32).to_be_bytes());
            fake.truncate(rng.below(fake.len() + 1));
            log.insert(rng.below(len + 1), &fake);
        }
        8 if len > 0 => {
            let to = (at + 1 + rng.below(100)).min(len);
            let copy = log.bytes[at..to].to_vec();
            log.insert(rng.below(len + 1), &copy);
        }
        9 => {
            for p in at..(at + 1 + rng.below(50)).min(len) {
                log.set(p, rng.next() as u8);
            }
        }
        _ => log.set(at, rng.next() as u8),
    }
}

/// What a batch saw.
#[derive(Default)]
struct Stats {
    logs: usize,
    intact: usize,
    swallowed: usize,
    skipped: usize,
    truncated: usize,
    failures: Vec<String>,
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

impl Stats {
    /// Reads `log` under `catch_unwind` and checks [`check`]'s invariants; then `extra`.
    fn run(&mut self, log: &[u8], extra: impl FnOnce(&[Item], &mut Self) -> Result<(), String>) {
        self.logs += 1;
        // Every 8th log is also read in small pieces: 1 to 7 bytes for short logs, up to
        // 1000 for long ones (each read call costs the reader a 64 KiB zero-fill, which is
        // slow in debug builds). The others are read once more in one piece.
        let chunk = match (self.logs % 8, log.len()) {
            (0, 0..=600) => 1 + self.logs / 8 % 7,
            (0, _) => 1 + self.logs * 37 % 1000,
            _ => 1 << 16,
        };
        let result = match catch_unwind(AssertUnwindSafe(|| check::check(log, chunk))) {
            Ok(Ok(items)) => {
                for item in &items {
                    match item {
                        Item::Skipped(s) => {
                            assert!(s.offset + s.len <= log.len() as u64, "checked by check()");
                            self.skipped += 1;
                        }
                        Item::Truncated(_) => self.truncated += 1,
                        Item::Event { .. } => {}
                    }
                }
                extra(&items, self)
            }
            Ok(Err(why)) => Err(why),
            Err(payload) => Err(format!(
                "PANIC {}",
                payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_default()
            )),
        };
        if let Err(why) = result {
            self.failures
                .push(format!("{why}\n  log ({} bytes) {}", log.len(), hex(log)));
        }
    }

    fn assert_clean(&self) {
        eprintln!(
            "{} logs, {} intact events ({} swallowed), {} skipped ranges, {} truncated ends",
            self.logs, self.intact, self.swallowed, self.skipped, self.truncated
        );
        assert!(
            self.failures.is_empty(),
            "{} of {} logs broke a reader invariant; the first ones:\n{}",
            self.failures.len(),
            self.logs,
            self.failures[..self.failures.len().min(5)].join("\n")
        );
    }
}

/// Every original event still intact in `log` is delivered where it now is, or swallowed.
fn intact_delivered(
    log: &Damaged,
    events: &[(usize, Event)],
    items: &[Item],
    stats: &mut Stats,
) -> Result<(), String> {
    for (o, e) in events {
        let size = HEADER_LEN + e.channel.len() + e.data.len();
        let Some(p) = log.position_of(*o) else {
            continue;
        };
        if (0..size).any(|k| log.origin.get(p + k) != Some(&Some(o + k))) {
            continue;
        }
        stats.intact += 1;
        let delivered = items.iter().any(|i| match i {
            Item::Event { offset, event } => *offset == p as u64 && event == e,
            _ => false,
        });
        let swallowed = items.iter().any(|i| {
            let (io, il) = check::extent(i);
            matches!(i, Item::Event { .. }) && io < p as u64 && (p as u64) < io + il
        });
        if swallowed && !delivered {
            stats.swallowed += 1;
        } else if !delivered {
            return Err(format!(
                "intact event {} (originally at {o}, now at {p}) was not delivered",
                e.number
            ));
        }
    }
    Ok(())
}

#[test]
fn damaged_logs_deliver_their_intact_events() {
    let mut rng = Rng(0x6c6f_6773);
    let mut stats = Stats::default();
    for _ in 0..DAMAGED_LOGS {
        let n = rng.pick(&[0, 1, 2, 3, 5, 8]);
        let (bytes, events) = clean_log(&mut rng, n);
        let mut log = Damaged::new(bytes);
        for _ in 0..1 + rng.below(4) {
            damage(&mut rng, &mut log, &events);
        }
        let bytes = log.bytes.clone();
        stats.run(&bytes, |items, stats| {
            intact_delivered(&log, &events, items, stats)
        });
    }
    stats.assert_clean();
    assert!(
        stats.intact > DAMAGED_LOGS,
        "too few intact events: {}",
        stats.intact
    );
    assert!(stats.skipped > 0 && stats.truncated > 0);
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = Rng(0x7261_6e64);
    let mut stats = Stats::default();
    for _ in 0..RANDOM_LOGS {
        let max = rng.pick(&[40, 200, 2000]);
        let len = rng.below(max);
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        // Sync words here and there, so that headers get parsed.
        for _ in 0..rng.below(6) {
            let at = rng.below(len + 1);
            let end = (at + 4).min(len);
            bytes[at..end].copy_from_slice(&SYNC.to_be_bytes()[..end - at]);
        }
        stats.run(&bytes, |_, _| Ok(()));
    }
    stats.assert_clean();
    assert!(stats.skipped > 0 && stats.truncated > 0);
}

#[test]
fn undamaged_logs_read_back_exactly() {
    let mut rng = Rng(1);
    for n in [0, 1, 2, 9] {
        let (bytes, events) = clean_log(&mut rng, n);
        let items = check::check(&bytes, 3).expect("a valid log");
        let read: Vec<(usize, Event)> = items
            .into_iter()
            .map(|i| match i {
                Item::Event { offset, event } => (offset as usize, event),
                other => panic!("a valid log yielded {other:?}"),
            })
            .collect();
        assert_eq!(read, events);
    }
}

/// The invariants can fail: a log whose middle event lost its sync word yields a skip there
/// (and not that event), and a truncation inside an event is reported as truncated.
#[test]
fn known_damage_is_reported() {
    let mut rng = Rng(2);
    let (bytes, events) = clean_log(&mut rng, 3);
    let mut broken = bytes.clone();
    broken[events[1].0] = 0;
    let items = check::check(&broken, 5).expect("invariants hold");
    assert!(matches!(
        items[1],
        Item::Skipped(s) if s.offset == events[1].0 as u64 && s.reason == SkipReason::BadSync
    ));
    assert!(matches!(&items[2], Item::Event { event, .. } if *event == events[2].1));
    let cut = &bytes[..bytes.len() - 1];
    let items = check::check(cut, 5).expect("invariants hold");
    assert!(matches!(items.last(), Some(Item::Truncated(t)) if t.offset == events[2].0 as u64));
}

/// The invariants reject what a broken reader would yield: a lost event, a skip over an
/// event, a gap, an event that is not what its bytes say.
#[test]
fn the_checks_catch_a_broken_reader() {
    let mut rng = Rng(3);
    let (bytes, events) = clean_log(&mut rng, 3);
    let items = check::check(&bytes, 1).expect("a valid log");
    check::check_items(&bytes, &items).expect("the real items pass");
    let size = |i: usize| (HEADER_LEN + events[i].1.channel.len() + events[i].1.data.len()) as u64;
    let skip = |offset: u64, len: u64| {
        Item::Skipped(eventlog::Skipped {
            offset,
            len,
            reason: SkipReason::BadSync,
        })
    };

    let mut lost = items.clone();
    lost[1] = skip(events[1].0 as u64, size(1));
    let mut gap = items.clone();
    gap.remove(1);
    let mut wrong = items.clone();
    if let Item::Event { event, .. } = &mut wrong[2] {
        event.timestamp_us ^= 1;
    }
    let mut merged = items.clone();
    merged.splice(0..2, [skip(0, size(0) + size(1))]);
    for (name, bad) in [
        ("lost", lost),
        ("gap", gap),
        ("wrong", wrong),
        ("merged", merged),
    ] {
        assert!(check::check_items(&bytes, &bad).is_err(), "{name} passed");
    }
}

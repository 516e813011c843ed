//! Garbage in, typed errors out: every message type's decoder is fed a large, seeded batch of
//! random bytes and of mutated valid samples (bit flips, bytes set to 0x00/0xff/0x7f/0x80,
//! truncations, insertions, deletions, splices, length fields set to negative or huge values,
//! fingerprints of other types). Each decode runs under `catch_unwind`; a panic or any broken
//! invariant of [`check`] fails the test with the input in hex.

#[path = "garbage/check.rs"]
mod check;

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

use lcmtypes::testing::{Sample, SampleGen};
use lcmtypes::{DecodeError, DecodeErrorKind, Dump, Message, Reader, TypeInfo};

/// Inputs per type in the mutation test; with the random test about 200,000 in all.
const MUTATED_PER_TYPE: usize = 8_000;
const RANDOM_PER_TYPE: usize = 2_500;

/// Lengths that break size members: negative, zero, the extremes of every width, just past
/// what a small message holds.
const LENGTHS: &[i64] = &[
    -1,
    -2,
    i8::MIN as i64,
    i16::MIN as i64,
    i32::MIN as i64,
    i64::MIN,
    0,
    1,
    2,
    7,
    0x7f,
    0x80,
    0xff,
    0x100,
    0x7fff,
    0xffff,
    0x7fff_ffff,
    0x7fff_fffe,
    0x1_0000_0000,
    i64::MAX,
];

/// The seeded source of every input.
struct Rng(SampleGen);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(SampleGen::new(seed, 0))
    }

    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }

    fn byte(&mut self) -> u8 {
        self.0.next_u64() as u8
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }

    fn sample(&mut self, info: &TypeInfo) -> Vec<u8> {
        let seed = self.0.next_u64();
        (info.sample)(seed, self.pick(&[0, 1, 2, 3, 5]))
    }
}

/// Writes the low `width` bytes of `value` big-endian at `pos`, as far as `data` reaches.
fn put(data: &mut [u8], pos: usize, width: usize, value: i64) {
    let bytes = value.to_be_bytes();
    for (i, b) in bytes[8 - width..].iter().enumerate() {
        if let Some(slot) = data.get_mut(pos + i) {
            *slot = *b;
        }
    }
}

/// Offsets after the fingerprint where a `width`-byte big-endian integer holds 0..=8: the
/// size members of a sample (and a few other small integers).
fn small_ints(data: &[u8], width: usize) -> Vec<usize> {
    (8..data.len().saturating_sub(width - 1))
        .filter(|&p| {
            let v = data[p..p + width]
                .iter()
                .fold(0u64, |acc, &b| acc << 8 | b as u64);
            v <= 8
        })
        .collect()
}

/// One random mutation of `data`; `other` is another valid message of the same type.
fn mutate(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8]) {
    let len = data.len();
    match rng.below(10) {
        0 if len > 0 => {
            let p = rng.below(len);
            data[p] ^= 1 << rng.below(8);
        }
        1 if len > 0 => {
            let p = rng.below(len);
            data[p] = rng.pick(&[0x00, 0xff, 0x7f, 0x80, 0x01]);
        }
        2 => data.truncate(rng.below(len)),
        3 => {
            let p = rng.below(len + 1);
            let n = 1 + rng.below(8);
            let fill: Vec<u8> = (0..n).map(|_| rng.byte()).collect();
            data.splice(p..p, fill);
        }
        4 if len > 0 => {
            let p = rng.below(len);
            let end = (p + 1 + rng.below(8)).min(len);
            data.drain(p..end);
        }
        5 if len > 0 => {
            let width = rng.pick(&[1, 2, 4, 8]);
            let p = rng.below(len);
            put(data, p, width, rng.pick(LENGTHS));
        }
        6 | 7 => {
            let width = rng.pick(&[1, 2, 4, 4, 8]);
            let spots = small_ints(data, width);
            if !spots.is_empty() {
                let p = rng.pick(&spots);
                put(data, p, width, rng.pick(LENGTHS));
            }
        }
        8 => {
            let p = rng.below(len + 1);
            let q = rng.below(other.len() + 1);
            data.truncate(p);
            data.extend_from_slice(&other[q..]);
        }
        _ if len > 0 => {
            let p = rng.below(len);
            let end = (p + 1 + rng.below(16)).min(len);
            let chunk = data[p..end].to_vec();
            data.splice(p..p, chunk);
        }
        _ => data.push(rng.byte()),
    }
}

/// What a batch did: failures (type, input hex, why), valid inputs, errors by kind.
#[derive(Default)]
struct Report {
    failures: Vec<String>,
    inputs: usize,
    valid: usize,
    kinds: BTreeMap<&'static str, usize>,
}

fn kind_name(e: &DecodeError) -> &'static str {
    match e.kind {
        DecodeErrorKind::Truncated { .. } => "Truncated",
        DecodeErrorKind::Fingerprint { .. } => "Fingerprint",
        DecodeErrorKind::NegativeLength(_) => "NegativeLength",
        DecodeErrorKind::OversizedLength { .. } => "OversizedLength",
        DecodeErrorKind::BadStringLength(_) => "BadStringLength",
        DecodeErrorKind::MissingNul => "MissingNul",
        DecodeErrorKind::InvalidUtf8 => "InvalidUtf8",
        DecodeErrorKind::TrailingBytes(_) => "TrailingBytes",
    }
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

impl Report {
    /// Checks `data` as `ty` under `catch_unwind`; returns whether it decoded.
    fn run(&mut self, ty: &TypeInfo, data: &[u8]) -> bool {
        self.inputs += 1;
        let why = match catch_unwind(AssertUnwindSafe(|| check::check(ty, data))) {
            Ok(Ok(None)) => {
                self.valid += 1;
                return true;
            }
            Ok(Ok(Some(e))) => {
                *self.kinds.entry(kind_name(&e)).or_default() += 1;
                return false;
            }
            Ok(Err(why)) => why,
            Err(payload) => {
                let msg = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                format!("PANIC {msg}")
            }
        };
        self.failures
            .push(format!("{}: {why}\n  input {}", ty.name, hex(data)));
        false
    }

    fn assert_clean(&self) {
        eprintln!(
            "{} inputs, {} valid, errors {:?}",
            self.inputs, self.valid, self.kinds
        );
        assert!(
            self.failures.is_empty(),
            "{} of {} inputs broke a decoder invariant; the first ones:\n{}",
            self.failures.len(),
            self.inputs,
            self.failures[..self.failures.len().min(20)].join("\n")
        );
    }
}

/// Mutated samples of every type, each also decoded as another type with that type's
/// fingerprint now and then.
fn mutation_batch(types: &[TypeInfo], per_type: usize, seed: u64) -> Report {
    let mut rng = Rng::new(seed);
    let mut report = Report::default();
    for ty in types {
        for _ in 0..per_type {
            let mut data = rng.sample(ty);
            let other = rng.sample(ty);
            for _ in 0..1 + rng.below(3) {
                mutate(&mut rng, &mut data, &other);
            }
            let target = if rng.below(10) == 0 {
                let t = &types[rng.below(types.len())];
                put(&mut data, 0, 8, t.fingerprint as i64);
                t
            } else {
                ty
            };
            report.run(target, &data);
        }
    }
    report
}

/// Every generated type.
fn all() -> Vec<TypeInfo> {
    check::type_infos().copied().collect()
}

#[test]
fn valid_samples_decode_and_reencode() {
    let mut report = Report::default();
    for ty in &all() {
        for seed in 0..40 {
            for max_len in [0, 1, 2, 4, 8] {
                let data = (ty.sample)(seed, max_len);
                assert!(
                    report.run(ty, &data),
                    "{}: sample {seed}/{max_len} rejected",
                    ty.name
                );
            }
        }
    }
    report.assert_clean();
}

#[test]
fn mutated_samples_give_typed_errors() {
    let report = mutation_batch(&all(), MUTATED_PER_TYPE, 0x6172_6261_6765);
    report.assert_clean();
    // The mutations reach every way of failing, and some of them stay valid messages.
    for kind in [
        "Truncated",
        "Fingerprint",
        "NegativeLength",
        "OversizedLength",
        "BadStringLength",
        "MissingNul",
        "InvalidUtf8",
        "TrailingBytes",
    ] {
        assert!(
            report.kinds.contains_key(kind),
            "no {kind} error in {:?}",
            report.kinds
        );
    }
    assert!(
        report.valid > report.inputs / 100,
        "only {} of {} valid",
        report.valid,
        report.inputs
    );
}

#[test]
fn random_bytes_give_typed_errors() {
    let mut rng = Rng::new(0x7261_6e64);
    let mut report = Report::default();
    for ty in &all() {
        for i in 0..RANDOM_PER_TYPE {
            let len = rng.below(if i % 2 == 0 { 16 } else { 160 });
            // Bytes skewed to 0x00 and 0xff so that lengths are small or negative.
            let mut data: Vec<u8> = (0..len)
                .map(|_| match rng.below(4) {
                    0 => 0x00,
                    1 => 0xff,
                    _ => rng.byte(),
                })
                .collect();
            if i % 3 != 0 {
                data.splice(0..data.len().min(8), ty.fingerprint.to_be_bytes());
            }
            report.run(ty, &data);
        }
    }
    report.assert_clean();
    assert!(report.kinds.contains_key("Fingerprint") && report.kinds.contains_key("Truncated"));
}

/// Bytes of a message, written field by field.
#[derive(Default)]
struct Bytes(Vec<u8>);

impl Bytes {
    fn int(mut self, width: usize, v: i64) -> Self {
        self.0.extend_from_slice(&v.to_be_bytes()[8 - width..]);
        self
    }
    fn string(self, s: &str) -> Self {
        let mut b = self.int(4, s.len() as i64 + 1);
        b.0.extend_from_slice(s.as_bytes());
        b.0.push(0);
        b
    }
}

/// An `mdn_model_t` with `rows` hidden units of zero inputs each: `w_hidden` is `rows` empty
/// rows and `b_hidden` is `rows_present` doubles.
fn mdn_model(rows: i32, rows_present: usize) -> Vec<u8> {
    use lcmtypes::selfother::MdnModel;
    let mut b = Bytes::default()
        .int(8, MdnModel::FINGERPRINT as i64)
        .int(8, 1)
        .int(8, 2)
        .string("mdn")
        .int(4, 3); // version
    for size in [0, rows as i64, 0, 0, 0] {
        b = b.int(4, size); // num_inputs, num_hidden, num_kernels, num_outputs, num_out_rows
    }
    for _ in 0..rows_present {
        b = b.int(8, 0); // b_hidden
    }
    // num_samples, epochs, final_nll, fit_error, error
    b.int(4, 0).int(4, 0).int(8, 0).int(8, 0).string("").0
}

#[test]
fn known_bad_inputs_are_rejected() {
    use lcmtypes::selfother::MdnModel;
    let err = |data: &[u8]| MdnModel::decode(data).err().map(|e| kind_name(&e));
    // Valid: three empty rows.
    let ok = MdnModel::decode(&mdn_model(3, 3)).expect("three empty rows decode");
    assert_eq!((ok.w_hidden.len(), ok.b_hidden.len()), (3, 3));
    // 2^31 - 1 empty rows from a 100-byte message must not be allocated (or looped over).
    assert_eq!(err(&mdn_model(i32::MAX, 0)), Some("OversizedLength"));
    assert_eq!(err(&mdn_model(-1, 0)), Some("NegativeLength"));
    assert_eq!(err(&mdn_model(3, 2)), Some("Truncated"));

    for ty in &all() {
        let good = (ty.sample)(5, 3);
        let kind = |data: &[u8]| (ty.validate)(data).err().map(|e| kind_name(&e));
        let mut longer = good.clone();
        longer.push(0);
        assert_eq!(kind(&longer), Some("TrailingBytes"), "{}", ty.name);
        let short = &good[..good.len() - 1];
        assert!(
            matches!(kind(short), Some("Truncated" | "OversizedLength")),
            "{}: {:?}",
            ty.name,
            kind(short)
        );
        let mut foreign = good.clone();
        foreign[3] ^= 0x10;
        assert_eq!(kind(&foreign), Some("Fingerprint"), "{}", ty.name);
    }
}

/// Test doubles for the harness: a decoder that panics on 0xff, an encoder that loses a bit,
/// and a decoder that reports an impossible truncation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Flaw {
    Panics,
    LosesBit,
    LiesAboutTruncation,
}

macro_rules! flawed {
    ($name:ident, $flaw:expr) => {
        #[derive(Debug, Clone, Default, PartialEq)]
        struct $name(i32);
        impl Message for $name {
            const TYPE_NAME: &'static str = concat!("broken.", stringify!($name));
            const FINGERPRINT: u64 = 0x0123_4567_89ab_cdef;
            const MIN_BODY_SIZE: usize = 4;
            fn encode_body(&self, out: &mut Vec<u8>) -> Result<(), lcmtypes::EncodeError> {
                let v = if $flaw == Flaw::LosesBit {
                    self.0 & !1
                } else {
                    self.0
                };
                out.extend_from_slice(&v.to_be_bytes());
                Ok(())
            }
            fn decode_body(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
                let at = |kind| DecodeError::new(Self::TYPE_NAME, "x", kind);
                if $flaw == Flaw::LiesAboutTruncation && r.remaining() < 4 {
                    return Err(at(DecodeErrorKind::Truncated {
                        needed: 4,
                        available: 4,
                    }));
                }
                let b = r.take(4).map_err(at)?;
                assert!($flaw != Flaw::Panics || b[0] != 0xff, "deliberate panic");
                Ok(Self(i32::from_be_bytes(b.try_into().unwrap())))
            }
            fn body_size(&self) -> usize {
                4
            }
        }
        impl Sample for $name {
            fn sample(g: &mut SampleGen) -> Self {
                Self(g.next_u64() as i32)
            }
        }
        impl Dump for $name {
            fn dump(&self, path: &str, out: &mut String) {
                self.0.dump(&lcmtypes::testing::join(path, "x"), out);
            }
        }
    };
}
flawed!(Panics, Flaw::Panics);
flawed!(LosesBit, Flaw::LosesBit);
flawed!(LiesAboutTruncation, Flaw::LiesAboutTruncation);

#[test]
fn the_harness_catches_broken_decoders() {
    for (ty, symptom) in [
        (TypeInfo::of::<Panics>(), "PANIC deliberate panic"),
        (TypeInfo::of::<LosesBit>(), "re-encoding differs"),
        (
            TypeInfo::of::<LiesAboutTruncation>(),
            "Truncated with enough bytes left",
        ),
    ] {
        let report = mutation_batch(&[ty], 500, 1);
        assert!(
            report.failures.iter().any(|f| f.contains(symptom)),
            "{}: no '{symptom}' among {} failures of {} inputs",
            ty.name,
            report.failures.len(),
            report.inputs
        );
    }
}

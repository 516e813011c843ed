//! Property tests over every generated type (`lcmtypes::TYPES` and `lcmtypes_test::TYPES`),
//! on the seeded samples of `SampleGen`: encode, decode, re-encode and dump agree; the
//! encoded size is right; every strict prefix of a message, a foreign fingerprint and a
//! trailing byte are typed errors.

use lcmtypes::{peek_fingerprint, DecodeErrorKind, TypeInfo};

const SEEDS: std::ops::Range<u64> = 0..64;
const MAX_LENS: [usize; 5] = [0, 1, 2, 5, 12];

fn all_types() -> impl Iterator<Item = &'static TypeInfo> {
    lcmtypes::TYPES.iter().chain(lcmtypes_test::TYPES)
}

/// Where two dumps first differ.
fn first_difference(a: &str, b: &str) -> String {
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    match (0..a.len().max(b.len())).find(|&i| a.get(i) != b.get(i)) {
        Some(i) => format!("line {}: {:?} vs {:?}", i + 1, a.get(i), b.get(i)),
        None => "no difference".to_owned(),
    }
}

#[test]
fn every_sample_round_trips() {
    let mut checked = 0;
    for t in all_types() {
        for max_len in MAX_LENS {
            for seed in SEEDS {
                let case = format!("{} seed {seed} max_len {max_len}", t.name);
                let s = (t.sampled)(seed, max_len);
                assert_eq!(s.encoded_size, s.bytes.len(), "{case}: encoded_size");
                assert_eq!(peek_fingerprint(&s.bytes), Some(t.fingerprint), "{case}");
                assert_eq!(
                    (t.sample)(seed, max_len),
                    s.bytes,
                    "{case}: sample vs sampled"
                );
                let again = (t.reencode)(&s.bytes).unwrap_or_else(|e| panic!("{case}: {e}"));
                assert_eq!(again, s.bytes, "{case}: decode then encode");
                let dump = (t.dump)(&s.bytes).unwrap_or_else(|e| panic!("{case}: {e}"));
                assert!(
                    dump == s.dump,
                    "{case}: the decoded value dumps differently: {}",
                    first_difference(&s.dump, &dump)
                );
                (t.validate)(&s.bytes).unwrap_or_else(|e| panic!("{case}: {e}"));
                checked += 1;
            }
        }
    }
    assert_eq!(
        checked,
        (lcmtypes::TYPES.len() + lcmtypes_test::TYPES.len()) * SEEDS.count() * MAX_LENS.len()
    );
}

/// The samples are worth testing with: with `max_len` 0 every variable part is empty, so a
/// type's encodings all have one length; with larger `max_len` they grow, and seeds differ.
#[test]
fn samples_cover_empty_and_filled_arrays() {
    let mut grew = Vec::new();
    for t in all_types() {
        let empty: Vec<usize> = SEEDS.map(|s| (t.sample)(s, 0).len()).collect();
        assert!(
            empty.iter().all(|&n| n == empty[0]),
            "{}: {empty:?}",
            t.name
        );
        let filled: Vec<Vec<u8>> = SEEDS.map(|s| (t.sample)(s, 5)).collect();
        assert!(filled.iter().all(|b| b.len() >= empty[0]), "{}", t.name);
        if filled.iter().any(|b| b.len() > empty[0]) {
            grew.push(t.name);
        }
        let distinct: std::collections::BTreeSet<&Vec<u8>> = filled.iter().collect();
        let has_fields = empty[0] > 8;
        assert_eq!(
            distinct.len() > 1,
            has_fields,
            "{}: {} distinct samples",
            t.name,
            distinct.len()
        );
    }
    for name in [
        "selfother.image_t",
        "selfother.joint_state_t",
        "selfother.header_t",
        "selfother_test.arrays_t",
        "demo.point_t",
    ] {
        assert!(
            grew.contains(&name),
            "{name}'s samples never grow: {grew:?}"
        );
    }
}

#[test]
fn every_strict_prefix_is_a_typed_error() {
    for t in all_types() {
        for max_len in [0, 1, 5] {
            for seed in 0..8 {
                let bytes = (t.sample)(seed, max_len);
                for n in 0..bytes.len() {
                    let case = format!(
                        "{} seed {seed} max_len {max_len}: prefix {n} of {}",
                        t.name,
                        bytes.len()
                    );
                    let e = match (t.validate)(&bytes[..n]) {
                        Ok(()) => panic!("{case} decodes"),
                        Err(e) => e,
                    };
                    assert!(
                        matches!(
                            e.kind,
                            DecodeErrorKind::Truncated { .. }
                                | DecodeErrorKind::OversizedLength { .. }
                        ),
                        "{case}: {e}"
                    );
                    if n < 8 {
                        assert_eq!((e.type_name, e.field), (t.name, "(fingerprint)"), "{case}");
                    }
                    assert_eq!((t.dump)(&bytes[..n]).unwrap_err(), e, "{case}: dump");
                    assert_eq!(
                        (t.reencode)(&bytes[..n]).unwrap_err(),
                        e,
                        "{case}: reencode"
                    );
                }
            }
        }
    }
}

#[test]
fn another_types_message_is_a_fingerprint_error() {
    for t in all_types() {
        for u in all_types().filter(|u| u.name != t.name) {
            let theirs = (u.sample)(3, 2);
            let e = (t.validate)(&theirs).unwrap_err();
            assert_eq!(
                e.kind,
                DecodeErrorKind::Fingerprint {
                    expected: t.fingerprint,
                    found: u.fingerprint
                },
                "{} decoding a {}",
                t.name,
                u.name
            );
            assert_eq!((e.type_name, e.field), (t.name, "(fingerprint)"));
        }
    }
}

#[test]
fn a_byte_after_the_message_is_an_error() {
    for t in all_types() {
        for seed in 0..8 {
            let mut bytes = (t.sample)(seed, 3);
            bytes.push(0);
            let e = (t.validate)(&bytes).unwrap_err();
            assert_eq!(e.kind, DecodeErrorKind::TrailingBytes(1), "{}", t.name);
            assert_eq!((e.type_name, e.field), (t.name, "(end)"));
        }
    }
}

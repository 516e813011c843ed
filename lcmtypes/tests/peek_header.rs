//! `peek_header` reads header.utime and header.seq of every selfother type without decoding.

use lcmtypes::selfother::{Belief, Header, Image, SelfEvidence};
use lcmtypes::{peek_header, Message};

fn header(utime: i64, seq: i64) -> Header {
    Header {
        utime,
        seq,
        source: "test".into(),
    }
}

#[test]
fn reads_utime_and_seq_of_any_type() {
    let a = SelfEvidence {
        header: header(1_234_567, 42),
        ..Default::default()
    };
    let b = Belief {
        header: header(-5, i64::MAX),
        ..Default::default()
    };
    let c = Image {
        header: header(0x0102_0304_0506_0708, -1),
        ..Default::default()
    };
    assert_eq!(peek_header(&a.encode().unwrap()), Some((1_234_567, 42)));
    assert_eq!(peek_header(&b.encode().unwrap()), Some((-5, i64::MAX)));
    assert_eq!(
        peek_header(&c.encode().unwrap()),
        Some((0x0102_0304_0506_0708, -1))
    );
}

#[test]
fn short_input_is_none() {
    let bytes = SelfEvidence::default().encode().unwrap();
    assert_eq!(peek_header(&bytes[..23]), None);
    assert_eq!(peek_header(&[]), None);
    assert!(peek_header(&bytes[..24]).is_some());
}

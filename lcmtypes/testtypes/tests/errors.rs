//! Typed errors on concrete types: size members that disagree with their arrays when
//! encoding; bad strings, negative and huge lengths, foreign fingerprints when decoding. A
//! tracking allocator checks that a huge length is rejected before anything is allocated.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use lcmtypes::selfother::{ActorStatus, ChannelCounters, Header, Image, JointState};
use lcmtypes::{DecodeError, DecodeErrorKind, EncodeError, Message};

/// The system allocator, remembering the largest request of each thread while it tracks.
struct Tracking;

thread_local! {
    static LARGEST: Cell<Option<usize>> = const { Cell::new(None) };
}

fn note(size: usize) {
    let _ = LARGEST.try_with(|l| {
        if let Some(max) = l.get() {
            l.set(Some(max.max(size)));
        }
    });
}

// SAFETY: every call is forwarded to `System` unchanged; the bookkeeping touches only a
// const-initialised thread-local without destructor, which never allocates.
unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static ALLOCATOR: Tracking = Tracking;

/// Runs `f` and returns its result with the largest allocation it made on this thread.
fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.with(|l| l.set(Some(0)));
    let out = f();
    let largest = LARGEST.with(|l| l.replace(None)).unwrap_or(0);
    (out, largest)
}

fn joints(n: usize) -> JointState {
    JointState {
        header: Header {
            utime: 1,
            seq: 2,
            source: "ab".into(),
        },
        num_joints: n as i32,
        name: (0..n).map(|i| format!("j{i}")).collect(),
        position: vec![0.5; n],
        velocity: vec![-0.5; n],
        effort: vec![0.0; n],
    }
}

/// The encoding of a `JointState` without joints; its last 4 bytes are `num_joints`.
fn no_joints() -> Vec<u8> {
    joints(0).encode().unwrap()
}

fn with_last_i32(mut bytes: Vec<u8>, v: i32) -> Vec<u8> {
    let n = bytes.len();
    bytes[n - 4..].copy_from_slice(&v.to_be_bytes());
    bytes
}

/// Offset of `header.source`'s length in any encoded message that starts with a header.
const SOURCE_AT: usize = 8 + 8 + 8;

#[test]
fn size_members_must_agree_with_their_arrays() {
    let mut js = joints(2);
    js.velocity.pop();
    assert_eq!(
        js.encode(),
        Err(EncodeError::LengthMismatch {
            type_name: "selfother.joint_state_t",
            field: "velocity",
            expected: 2,
            actual: 1
        })
    );
    let mut js = joints(2);
    js.num_joints = 3;
    assert!(matches!(
        js.encode(),
        Err(EncodeError::LengthMismatch {
            field: "name",
            expected: 3,
            actual: 2,
            ..
        })
    ));
    let mut js = joints(0);
    js.num_joints = -1;
    assert!(matches!(
        js.encode(),
        Err(EncodeError::LengthMismatch {
            field: "name",
            expected: -1,
            actual: 0,
            ..
        })
    ));
    let image = Image {
        size: 3,
        data: vec![1, 2, 3, 4],
        ..Default::default()
    };
    assert!(matches!(
        image.encode(),
        Err(EncodeError::LengthMismatch {
            type_name: "selfother.image_t",
            field: "data",
            expected: 3,
            actual: 4
        })
    ));
    // Inside a nested array too.
    let status = ActorStatus {
        num_channels: 2,
        channels: vec![ChannelCounters::default()],
        ..Default::default()
    };
    assert!(matches!(
        status.encode(),
        Err(EncodeError::LengthMismatch {
            field: "channels",
            expected: 2,
            actual: 1,
            ..
        })
    ));
    // And the consistent values encode.
    assert!(joints(2).encode().is_ok());
}

#[test]
fn bad_strings_are_typed_errors() {
    let good = joints(1).encode().unwrap();
    assert_eq!(JointState::decode(&good).unwrap(), joints(1));
    let at = |patch: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        patch(&mut b);
        JointState::decode(&b).unwrap_err()
    };
    // header.source is "ab": length 3 at SOURCE_AT, then 'a', 'b', NUL.
    let e = at(&|b| b[SOURCE_AT + 4] = 0xff);
    assert_eq!(
        e,
        DecodeError::new("selfother.header_t", "source", DecodeErrorKind::InvalidUtf8)
    );
    let e = at(&|b| b[SOURCE_AT + 6] = b'c');
    assert_eq!(e.kind, DecodeErrorKind::MissingNul);
    let e = at(&|b| b[SOURCE_AT..SOURCE_AT + 4].copy_from_slice(&0i32.to_be_bytes()));
    assert_eq!(e.kind, DecodeErrorKind::BadStringLength(0));
    let e = at(&|b| b[SOURCE_AT..SOURCE_AT + 4].copy_from_slice(&(-7i32).to_be_bytes()));
    assert_eq!(e.kind, DecodeErrorKind::BadStringLength(-7));
    // An overlong UTF-8 sequence in name[0] ("j0": length at SOURCE_AT + 7 + 4).
    let name = SOURCE_AT + 7 + 4 + 4;
    let e = at(&|b| b[name..name + 2].copy_from_slice(&[0xc0, 0x80]));
    assert_eq!(
        e,
        DecodeError::new(
            "selfother.joint_state_t",
            "name",
            DecodeErrorKind::InvalidUtf8
        )
    );
}

#[test]
fn negative_lengths_are_typed_errors() {
    let e = JointState::decode(&with_last_i32(no_joints(), -1)).unwrap_err();
    assert_eq!(
        e,
        DecodeError::new(
            "selfother.joint_state_t",
            "name",
            DecodeErrorKind::NegativeLength(-1)
        )
    );
    let image = Image::default().encode().unwrap(); // its last field is `size`
    let e = Image::decode(&with_last_i32(image, i32::MIN)).unwrap_err();
    assert_eq!(
        e,
        DecodeError::new(
            "selfother.image_t",
            "data",
            DecodeErrorKind::NegativeLength(i32::MIN as i64)
        )
    );
}

#[test]
fn huge_lengths_are_rejected_without_allocating() {
    // Control: the tracker sees a decoder's allocations.
    let big = joints(10_000).encode().unwrap();
    let (decoded, largest) = largest_allocation(|| JointState::decode(&big));
    assert_eq!(decoded.unwrap().num_joints, 10_000);
    assert!(largest >= 80_000, "the tracker saw only {largest} bytes");

    let bytes = with_last_i32(no_joints(), i32::MAX);
    let (e, largest) = largest_allocation(|| JointState::decode(&bytes).unwrap_err());
    assert_eq!((e.type_name, e.field), ("selfother.joint_state_t", "name"));
    assert_eq!(
        e.kind,
        DecodeErrorKind::OversizedLength {
            length: i32::MAX as i64,
            needed: i32::MAX as u64 * 5,
            available: 0
        }
    );
    assert!(
        largest < 1024,
        "rejecting a huge length allocated {largest} bytes"
    );

    let image = with_last_i32(Image::default().encode().unwrap(), i32::MAX);
    let (e, largest) = largest_allocation(|| Image::decode(&image).unwrap_err());
    assert!(
        matches!(e.kind, DecodeErrorKind::OversizedLength { length, .. } if length == i32::MAX as i64)
    );
    assert!(
        largest < 1024,
        "rejecting a huge image allocated {largest} bytes"
    );

    // A huge string length is a truncation, found before the bytes are copied.
    let mut bytes = no_joints();
    bytes[SOURCE_AT..SOURCE_AT + 4].copy_from_slice(&i32::MAX.to_be_bytes());
    let (e, largest) = largest_allocation(|| JointState::decode(&bytes).unwrap_err());
    assert!(
        matches!(e.kind, DecodeErrorKind::Truncated { needed, .. } if needed == i32::MAX as usize)
    );
    assert!(
        largest < 1024,
        "rejecting a huge string allocated {largest} bytes"
    );
}

#[test]
fn a_foreign_fingerprint_is_a_typed_error() {
    let e = Image::decode(&no_joints()).unwrap_err();
    assert_eq!(
        e,
        DecodeError::new(
            "selfother.image_t",
            "(fingerprint)",
            DecodeErrorKind::Fingerprint {
                expected: Image::FINGERPRINT,
                found: JointState::FINGERPRINT
            }
        )
    );
    let mut bytes = no_joints();
    bytes[7] ^= 1;
    assert!(matches!(
        JointState::decode(&bytes).unwrap_err().kind,
        DecodeErrorKind::Fingerprint { found, .. } if found == JointState::FINGERPRINT ^ 1
    ));
}

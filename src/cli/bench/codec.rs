//! Encoding and decoding speed of our generated types: a 640x480 rgb8 `selfother.image_t`
//! and a `selfother.contingency_t`, with the same values as the C peer, so the encoded bytes
//! must agree (checked by an FNV-1a hash).

use std::hint::black_box;
use std::time::Instant;

use lcmtypes::selfother::{Contingency, Header, Image};
use lcmtypes::Message;

/// Raw codec results: total times over the iterations.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Codec {
    pub image_bytes: u64,
    pub image_fnv1a: u64,
    pub image_encode_ns: u64,
    pub image_decode_ns: u64,
    pub small_bytes: u64,
    pub small_fnv1a: u64,
    pub small_encode_ns: u64,
    pub small_decode_ns: u64,
}

/// FNV-1a, 64 bit, as in the C peer.
pub fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The image both sides encode: 640x480 rgb8, 921,600 bytes of data.
pub fn image() -> Image {
    let size = 640 * 480 * 3;
    Image {
        header: Header {
            utime: 1_700_000_000_000_000,
            seq: 42,
            source: "camera".to_owned(),
        },
        width: 640,
        height: 480,
        row_stride: 640 * 3,
        encoding: "rgb8".to_owned(),
        size: size as i32,
        data: (0..size)
            .map(|i: usize| i.wrapping_mul(31).wrapping_add(7) as u8)
            .collect(),
    }
}

/// The small message both sides encode.
pub fn contingency() -> Contingency {
    Contingency {
        header: Header {
            utime: 1_700_000_000_000_000,
            seq: 42,
            source: "contingency".to_owned(),
        },
        features_utime: 1_699_999_999_966_667,
        logit: 1.25,
        p_contingent: 0.777_299_861_175_238,
        // The C peer leaves the rest zero.
        ..Default::default()
    }
}

/// Total ns of `iters` encodes (`Message::encode`, allocating as `publish_msg` does) and of
/// `iters` decodes (`Message::decode`, as `subscribe_msg` does) of `msg`.
fn time_codec<M: Message>(msg: &M, iters: u64) -> anyhow::Result<(Vec<u8>, u64, u64)> {
    let encoded = msg.encode()?;
    let t = Instant::now();
    for _ in 0..iters {
        let bytes = black_box(msg).encode()?;
        black_box(&bytes);
    }
    let enc = t.elapsed().as_nanos() as u64;
    let t = Instant::now();
    for _ in 0..iters {
        let m = M::decode(black_box(&encoded))?;
        black_box(&m);
    }
    let dec = t.elapsed().as_nanos() as u64;
    Ok((encoded, enc, dec))
}

/// Times `image_iters` image and `small_iters` contingency encodes and decodes.
pub fn run(image_iters: u64, small_iters: u64) -> anyhow::Result<Codec> {
    let (ibytes, ienc, idec) = time_codec(&image(), image_iters)?;
    let (sbytes, senc, sdec) = time_codec(&contingency(), small_iters)?;
    Ok(Codec {
        image_bytes: ibytes.len() as u64,
        image_fnv1a: fnv1a(&ibytes),
        image_encode_ns: ienc,
        image_decode_ns: idec,
        small_bytes: sbytes.len() as u64,
        small_fnv1a: fnv1a(&sbytes),
        small_encode_ns: senc,
        small_decode_ns: sdec,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_reference_values() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn messages_have_the_sizes_the_c_peer_reports() {
        let c = run(1, 1).unwrap();
        assert_eq!(c.image_bytes, 921_660);
        assert_eq!(c.small_bytes, 109);
    }
}

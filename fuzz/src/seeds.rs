//! Seed inputs for every target, made from the types' sample values.

use crate::decode::type_infos;
use eventlog::LogWriter;
use lcmtypes::TypeInfo;

/// Sample encodings of every type: `(type, seed, max_len, bytes)`.
pub fn samples() -> impl Iterator<Item = (&'static TypeInfo, u64, usize, Vec<u8>)> {
    type_infos().flat_map(|ty| {
        (0..4u64).flat_map(move |seed| {
            [0, 1, 3]
                .into_iter()
                .map(move |max_len| (ty, seed, max_len, (ty.sample)(seed, max_len)))
        })
    })
}

/// Seeds for `decode_any`: whole messages.
pub fn decode_any() -> Vec<Vec<u8>> {
    samples().map(|(_, _, _, bytes)| bytes).collect()
}

/// The input `decode_typed` reads as type number `index`'s message with `body`.
pub fn typed_input(index: usize, body: &[u8]) -> Vec<u8> {
    let mut input = vec![index as u8];
    input.extend_from_slice(body);
    input
}

/// The type `decode_typed` picks for its first byte, and the message it decodes: that type's
/// fingerprint, then the rest of the input.
pub fn typed_message(input: &[u8]) -> Option<(&'static TypeInfo, Vec<u8>)> {
    let (&first, body) = input.split_first()?;
    let types: Vec<&'static TypeInfo> = type_infos().collect();
    let ty = types[first as usize % types.len()];
    let mut message = ty.fingerprint.to_be_bytes().to_vec();
    message.extend_from_slice(body);
    Some((ty, message))
}

/// Seeds for `decode_typed`: each sample's body behind its type's index.
pub fn decode_typed() -> Vec<Vec<u8>> {
    let types: Vec<&'static TypeInfo> = type_infos().collect();
    samples()
        .map(|(ty, _, _, bytes)| {
            let index = types
                .iter()
                .position(|t| t.name == ty.name)
                .expect("listed");
            typed_input(index, &bytes[8..])
        })
        .collect()
}

/// Seeds for `eventlog_read`: small logs of sample messages on a few channels, one cut short.
pub fn eventlog_read() -> Vec<Vec<u8>> {
    let all: Vec<_> = samples().collect();
    let mut logs = Vec::new();
    for (n, events) in [1usize, 3, 8].into_iter().enumerate() {
        let mut w = LogWriter::new(Vec::new());
        for (i, (ty, _, _, bytes)) in all.iter().skip(n * 7).step_by(5).take(events).enumerate() {
            let channel = ["A", "SELF_EVIDENCE", ty.name][i % 3];
            w.write(1_700_000_000_000_000 + i as u64 * 33_333, channel, bytes)
                .expect("sample events are loggable");
        }
        logs.push(w.into_inner().expect("writing to memory"));
    }
    let mut cut = logs[2].clone();
    cut.truncate(cut.len() - 5);
    logs.push(cut);
    logs
}

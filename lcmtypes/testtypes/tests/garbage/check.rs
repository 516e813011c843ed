//! What a decoder must do with any input, checked through a type's [`TypeInfo`]. Shared by
//! the garbage test and the fuzz targets in `fuzz/` (which include this file by path).
//!
//! For an input `x` and a type `T`:
//! - `T.dump(x)`, `T.validate(x)` and `T.reencode(x)` agree: all fail with the same error,
//!   or all succeed.
//! - An error is typed and consistent with the input: it names a known type and a field, and
//!   its kind fits (`Truncated` needed more than was available, `Fingerprint` reports the
//!   input's first 8 bytes, `TrailingBytes` counts bytes that exist, ...).
//! - A decoded value re-encodes consistently. Byte-for-byte equality is not the invariant:
//!   a boolean reads any non-zero byte as true and writes true as 1. So `y = reencode(x)` has
//!   `x`'s length and equals `x` except where `x` held a boolean byte other than 0 or 1, which
//!   becomes 1; `y` decodes to the same value as `x` (compared through the canonical dump,
//!   since NaN != NaN), and re-encoding is the identity on `y`.

use lcmtypes::{peek_fingerprint, DecodeError, DecodeErrorKind, Reader, TypeInfo};

/// Every generated type's [`TypeInfo`], selfother's and the test types.
pub fn type_infos() -> impl Iterator<Item = &'static TypeInfo> {
    lcmtypes::TYPES.iter().chain(lcmtypes_test::TYPES)
}

/// Checks the invariants of the module documentation for `info`'s type on `data`: `Ok(None)`
/// if `data` is a valid message, `Ok(Some(error))` if it was rejected properly, `Err` with a
/// description on a violation.
pub fn check(info: &TypeInfo, data: &[u8]) -> Result<Option<DecodeError>, String> {
    let dumped = (info.dump)(data);
    let validated = (info.validate)(data);
    let reencoded = (info.reencode)(data);
    match (dumped, validated, reencoded) {
        (Ok(text), Ok(()), Ok(again)) => {
            check_reencoding(info, &text, data, &again)?;
            Ok(None)
        }
        (Err(e), Err(e2), Err(e3)) if e == e2 && e == e3 => {
            check_error(info, &e, data)?;
            Ok(Some(e))
        }
        (d, v, r) => Err(format!(
            "dump, validate and reencode disagree: {:?}, {v:?}, {:?}",
            d.map(|_| "dumped"),
            r.map(|_| "reencoded")
        )),
    }
}

/// `again = reencode(data)` equals `data` up to boolean normalisation (non-zero -> 1), and
/// stands for the same value.
fn check_reencoding(info: &TypeInfo, text: &str, data: &[u8], again: &[u8]) -> Result<(), String> {
    if again.len() != data.len() {
        return Err(format!(
            "re-encoded to {} bytes, not {}",
            again.len(),
            data.len()
        ));
    }
    if let Some(i) =
        (0..data.len()).find(|&i| again[i] != data[i] && !(again[i] == 1 && data[i] > 1))
    {
        return Err(format!(
            "re-encoding differs at byte {i}: {:#04x} became {:#04x}",
            data[i], again[i]
        ));
    }
    match (info.dump)(again) {
        Ok(t) if t == text => {}
        Ok(_) => return Err("the re-encoding decodes to a different value".into()),
        Err(e) => return Err(format!("the re-encoding does not decode: {e}")),
    }
    match (info.reencode)(again) {
        Ok(third) if third == again => Ok(()),
        Ok(_) => Err("re-encoding the re-encoding changes it".into()),
        Err(e) => Err(format!("the re-encoding does not re-encode: {e}")),
    }
}

/// A decoding error is typed and its details fit the input.
fn check_error(info: &TypeInfo, e: &DecodeError, data: &[u8]) -> Result<(), String> {
    let bad = |why: &str| Err(format!("{why}: {e:?}"));
    if e.type_name != info.name && type_infos().all(|t| t.name != e.type_name) {
        return bad("the error names an unknown type");
    }
    if e.field.is_empty() {
        return bad("the error names no field");
    }
    if !e.to_string().contains(e.type_name) {
        return bad("the error message does not name its type");
    }
    let fingerprint_ok = peek_fingerprint(data) == Some(info.fingerprint);
    let top_level = e.type_name == info.name && e.field.starts_with('(');
    match e.kind {
        DecodeErrorKind::Truncated { needed, available } => {
            if needed <= available {
                return bad("Truncated with enough bytes left");
            }
            let in_body = fingerprint_ok && available + 8 <= data.len();
            let in_fingerprint = top_level && needed == 8 && available == data.len();
            if !in_body && !in_fingerprint {
                return bad("Truncated at a place the input does not have");
            }
        }
        DecodeErrorKind::Fingerprint { expected, found } => {
            if !top_level || expected != info.fingerprint || Some(found) != peek_fingerprint(data) {
                return bad("Fingerprint error that does not match the input");
            }
            if fingerprint_ok {
                return bad("Fingerprint error for the right fingerprint");
            }
        }
        _ if !fingerprint_ok => return bad("a body error after a wrong fingerprint"),
        DecodeErrorKind::NegativeLength(n) if n >= 0 => return bad("non-negative NegativeLength"),
        DecodeErrorKind::OversizedLength {
            length,
            needed,
            available,
        } => {
            // Elements that encode to nothing have `needed == 0` and a bounded allowance.
            let too_many = if needed == 0 {
                length as u64 > available as u64 + Reader::MAX_EMPTY_ELEMENTS as u64
            } else {
                needed > available as u64
            };
            if length < 0 || !too_many || available + 8 > data.len() {
                return bad("OversizedLength that fits");
            }
        }
        DecodeErrorKind::BadStringLength(n) if n > 0 => return bad("positive BadStringLength"),
        DecodeErrorKind::TrailingBytes(n) if !top_level || n == 0 || n + 8 > data.len() => {
            return bad("TrailingBytes that do not exist")
        }
        _ => {}
    }
    Ok(())
}

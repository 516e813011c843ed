//! Any bytes, decoded as a message of every type: no panic, and every invariant of
//! `selfother_fuzz::decode` (typed errors, consistent re-encoding) holds.

#![no_main]

use libfuzzer_sys::fuzz_target;
use selfother_fuzz::decode::{check, type_infos};

fuzz_target!(|data: &[u8]| {
    for ty in type_infos() {
        if let Err(why) = check(ty, data) {
            panic!("{}: {why}", ty.name);
        }
    }
});

//! The first byte picks a type, the rest is a message body behind that type's fingerprint,
//! so every input gets past the fingerprint check into the field decoders.

#![no_main]

use libfuzzer_sys::fuzz_target;
use selfother_fuzz::{decode::check, seeds::typed_message};

fuzz_target!(|data: &[u8]| {
    if let Some((ty, message)) = typed_message(data) {
        if let Err(why) = check(ty, &message) {
            panic!("{}: {why}", ty.name);
        }
    }
});

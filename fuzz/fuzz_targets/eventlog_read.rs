//! Any bytes, read as an event log: no panic, and every invariant of `selfother_fuzz::log`
//! (the items tile the log, events match their bytes, clean events are delivered, reading in
//! small pieces changes nothing) holds.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // The piece size for the second read comes from the length, not the content, so the
    // fuzzer's mutations of the content do not change it.
    let chunk = 1 + data.len() % 7;
    if let Err(why) = selfother_fuzz::log::check(data, chunk) {
        panic!("{why}");
    }
});

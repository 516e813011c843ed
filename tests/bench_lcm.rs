//! `selfother bench lcm --quick` builds its C peer (lcm-gen, the C compiler, liblcm) from the
//! schemas as they are now and prints the Rust/C table (the values are reported, not asserted:
//! these machines are shared and noisy).

#![cfg(feature = "lcm")]

mod support;

#[test]
fn the_c_peer_builds_and_the_table_is_printed() {
    let port = support::port();
    // The Rust side takes the next port.
    support::port();
    let out = support::run_selfother(&[
        "bench",
        "lcm",
        "--quick",
        "--messages",
        "40",
        "--port",
        &port.to_string(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
}

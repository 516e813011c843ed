//! `selfother config`: the defaults it prints parse back to the defaults; a bad file is refused
//! naming the field.

use std::process::Command;

use actors::config::Config;

fn selfother(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn printed_defaults_are_the_defaults() {
    let out = selfother(&["config"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(Config::from_toml(&text).unwrap(), Config::default());
}

#[test]
fn a_bad_file_is_refused_naming_the_field() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("bad-config.toml");
    std::fs::write(&path, "[evidence]\nnot_a_field = 3\n").unwrap();
    let out = selfother(&["config", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("unknown field `not_a_field`"), "{err}");
    std::fs::write(&path, "[forward_model]\nepochs = 5\n").unwrap();
    let out = selfother(&["config", path.to_str().unwrap()]);
    assert!(out.status.success());
    let c = Config::from_toml(&String::from_utf8(out.stdout).unwrap()).unwrap();
    assert_eq!(c.forward_model.epochs, 5);
}

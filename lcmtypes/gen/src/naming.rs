//! LCM names to Rust names.

/// `joint_state_t` -> `JointState`; `Temperature` stays.
pub fn rust_type_name(lcm: &str) -> String {
    let base = lcm.strip_suffix("_t").unwrap_or(lcm);
    base.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "else", "enum", "extern", "false", "fn", "for", "if",
    "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "static",
    "struct", "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn",
    "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized",
    "virtual", "yield", "try", "gen",
];

/// Names no Rust identifier can take, not even raw (`r#self` is invalid).
pub const FORBIDDEN: &[&str] = &["self", "Self", "super", "crate", "_"];

/// A member or module name as a Rust identifier (raw where it is a keyword).
pub fn rust_ident(name: &str) -> String {
    if KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(rust_type_name("joint_state_t"), "JointState");
        assert_eq!(rust_type_name("image_t"), "Image");
        assert_eq!(rust_type_name("temperature_t"), "Temperature");
        assert_eq!(rust_type_name("MyType"), "MyType");
        assert_eq!(rust_ident("type"), "r#type");
        assert_eq!(rust_ident("utime"), "utime");
    }
}

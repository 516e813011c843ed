//! Schema checks, each error at the file and line of the offending declaration.

use std::collections::HashMap;

use crate::ast::{Dim, TypeRef};
use crate::naming::{rust_type_name, FORBIDDEN};
use crate::{Schema, SchemaError};

pub fn check(schema: &Schema) -> Result<(), SchemaError> {
    let mut rust_names: HashMap<(String, String), String> = HashMap::new();
    for s in schema.structs() {
        let err = |line: usize, message: String| SchemaError {
            file: s.file.clone(),
            line,
            message,
        };
        let rust = rust_type_name(&s.name);
        if rust.is_empty() || FORBIDDEN.contains(&rust.as_str()) {
            return Err(err(
                s.line,
                format!("struct name '{}' has no Rust name", s.name),
            ));
        }
        if let Some(other) = rust_names.insert((s.package.clone(), rust.clone()), s.name.clone()) {
            return Err(err(
                s.line,
                format!(
                    "structs '{other}' and '{}' would both be Rust type {rust}",
                    s.name
                ),
            ));
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (i, m) in s.members.iter().enumerate() {
            if FORBIDDEN.contains(&m.name.as_str()) {
                return Err(err(
                    m.line,
                    format!("member name '{}' is reserved in Rust", m.name),
                ));
            }
            if let Some(prev) = seen.insert(&m.name, m.line) {
                return Err(err(
                    m.line,
                    format!("member '{}' is already declared at line {prev}", m.name),
                ));
            }
            if let TypeRef::Struct(t) = &m.ty {
                if schema.get(t).is_none() {
                    return Err(err(
                        m.line,
                        format!("unknown type '{t}' for member '{}'", m.name),
                    ));
                }
            }
            for d in &m.dims {
                let Dim::Var(size) = d else { continue };
                let Some(pos) = s.members[..i].iter().position(|p| &p.name == size) else {
                    return Err(err(
                        m.line,
                        format!(
                            "array size '{size}' of member '{}' must be an integer member declared before it",
                            m.name
                        ),
                    ));
                };
                let p = &s.members[pos];
                let is_int = matches!(p.ty, TypeRef::Primitive(t) if t.is_integer());
                if !is_int || !p.dims.is_empty() {
                    return Err(err(
                        m.line,
                        format!(
                            "array size '{size}' of member '{}' is not a scalar integer",
                            m.name
                        ),
                    ));
                }
            }
        }
        for c in &s.constants {
            if let Some(prev) = seen.insert(&c.name, c.line) {
                return Err(err(
                    c.line,
                    format!("constant '{}' clashes with the name at line {prev}", c.name),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::schema_from_str;

    fn error(text: &str) -> String {
        schema_from_str("bad.lcm", text).unwrap_err().to_string()
    }

    #[test]
    fn errors_carry_file_and_line() {
        let e = error("package p;\nstruct a_t {\n  int32_t x;\n  foo_t y;\n}\n");
        assert!(e.starts_with("bad.lcm:4: unknown type 'p.foo_t'"), "{e}");
        let e = error("struct a_t {\n  double v[n];\n  int32_t n;\n}");
        assert!(e.starts_with("bad.lcm:2: array size 'n'"), "{e}");
        let e = error("struct a_t {\n double n;\n double v[n];\n}");
        assert!(
            e.starts_with("bad.lcm:3:") && e.contains("not a scalar integer"),
            "{e}"
        );
        let e = error("struct a_t {\n int8_t x;\n int8_t x;\n}");
        assert!(e.starts_with("bad.lcm:3: member 'x' is already"), "{e}");
        let e = error("struct a_t {\n int8_t x\n}");
        assert!(e.starts_with("bad.lcm:3: expected ';' or ','"), "{e}");
        let e = error("struct a_t {\n const int8_t X = 300;\n}");
        assert!(e.starts_with("bad.lcm:2:") && e.contains("'300'"), "{e}");
        let e = error("struct a_t { int8_t x; }\nstruct a_t { int8_t y; }");
        assert!(
            e.starts_with("bad.lcm:2: struct a_t is already defined at bad.lcm:1"),
            "{e}"
        );
        let e = error("struct a_t {\n /* open\n");
        assert!(e.starts_with("bad.lcm:2: unterminated"), "{e}");
        let e = error("struct a_t {\n int8_t self;\n}");
        assert!(e.contains("reserved"), "{e}");
    }

    #[test]
    fn accepts_the_whole_language() {
        let s = schema_from_str(
            "ok.lcm",
            "// a comment\npackage a.b;\n/* block\n comment */\nstruct x_t {\n\
             const int32_t A = 1, B = -0x10;\n const double PI = 3.14159;\n\
             int8_t i8; int16_t i16; int32_t n, m; int64_t i64; byte b[n]; float f[2][n];\n\
             double d[n][m][3]; string s[m]; boolean ok; y_t y[2]; a.b.y_t z;\n}\n\
             struct y_t { string type; }",
        )
        .unwrap();
        let x = s.get("a.b.x_t").unwrap();
        assert_eq!(x.members.len(), 12);
        assert_eq!(x.constants.len(), 3);
        assert_eq!(x.member("d").unwrap().dims.len(), 3);
    }

    #[test]
    fn a_package_statement_applies_to_the_structs_after_it() {
        let s = schema_from_str(
            "two.lcm",
            "package a; struct x_t { int8_t v; }\npackage b; struct y_t { a.x_t x; x_t local; }\n\
             struct x_t { double w; }",
        )
        .unwrap();
        assert!(s.get("a.x_t").is_some() && s.get("b.x_t").is_some());
        let y = s.get("b.y_t").unwrap();
        assert_eq!(
            y.member("local").unwrap().ty,
            crate::TypeRef::Struct("b.x_t".into())
        );
    }
}

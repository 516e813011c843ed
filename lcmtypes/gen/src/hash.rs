//! lcm-gen's fingerprints (lcmgen.c `lcm_struct_hash` and the emitted `_hash_recursive`).
//!
//! The base hash of a struct starts at 0x12345678 and takes, per member: its name; its type
//! name, only if primitive; the number of dimensions; per dimension its mode (0 constant,
//! 1 variable) and its size as written. `hash_update(v, c) = ((v << 8) ^ (v >> 55)) + c` on a
//! signed 64-bit value (arithmetic shift), `c` a signed char; a string is its length, then its
//! bytes. The fingerprint is `rotl1(base + Σ fingerprint(member struct))`, wrapping, where a
//! struct already on the path contributes 0.

use crate::ast::{Dim, Struct, TypeRef};
use crate::Schema;

fn update(v: i64, c: i8) -> i64 {
    (v.wrapping_shl(8) ^ (v >> 55)).wrapping_add(c as i64)
}

fn update_str(mut v: i64, s: &str) -> i64 {
    // lcm-gen passes strlen() through a `char` parameter: only its low byte counts.
    v = update(v, s.len() as u8 as i8);
    for &b in s.as_bytes() {
        v = update(v, b as i8);
    }
    v
}

/// The base hash of one struct, its members' types not yet folded in.
pub fn base_hash(s: &Struct) -> i64 {
    let mut v: i64 = 0x1234_5678;
    for m in &s.members {
        v = update_str(v, &m.name);
        if let TypeRef::Primitive(p) = m.ty {
            v = update_str(v, p.lcm_name());
        }
        v = update(v, m.dims.len() as u8 as i8);
        for d in &m.dims {
            let (mode, size) = match d {
                Dim::Const { text, .. } => (0, text.as_str()),
                Dim::Var(name) => (1, name.as_str()),
            };
            v = update(v, mode);
            v = update_str(v, size);
        }
    }
    v
}

/// The fingerprint of `full_name` as a top-level message.
pub fn fingerprint(schema: &Schema, full_name: &str) -> u64 {
    recursive(schema, full_name, &mut Vec::new())
}

fn recursive<'a>(schema: &'a Schema, name: &'a str, path: &mut Vec<&'a str>) -> u64 {
    if path.contains(&name) {
        return 0;
    }
    let Some(s) = schema.get(name) else {
        return 0;
    };
    path.push(name);
    let mut h = base_hash(s) as u64;
    for m in &s.members {
        if let TypeRef::Struct(t) = &m.ty {
            h = h.wrapping_add(recursive(schema, t, path));
        }
    }
    path.pop();
    h.rotate_left(1)
}

#[cfg(test)]
mod tests {
    use crate::schema_from_str;

    // Test vectors from ../shared/NOTES.md, checked against lcm-gen 1.3.1's C output.
    #[test]
    fn temperature_t() {
        let s = schema_from_str(
            "t.lcm",
            "package exlcm; struct temperature_t { int64_t utime; double degCelsius; }",
        )
        .unwrap();
        let t = s.get("exlcm.temperature_t").unwrap();
        assert_eq!(super::base_hash(t) as u64, 0x503f_d1eb_265f_5375);
        assert_eq!(s.fingerprint("exlcm.temperature_t"), 0xa07f_a3d6_4cbe_a6ea);
    }

    #[test]
    fn point_t() {
        let s = schema_from_str(
            "p.lcm",
            "package demo; struct point_t { int64_t utime; double x[3]; string name; }",
        )
        .unwrap();
        assert_eq!(s.fingerprint("demo.point_t"), 0xcc0c_3e6f_ee75_01b9);
    }

    #[test]
    fn nested_types_fold_in_and_cycles_stop() {
        let s = schema_from_str(
            "n.lcm",
            "package p; struct a_t { int32_t x; } struct b_t { a_t a; a_t a2[2]; }
             struct c_t { int32_t n; c_t self_ref[n]; }",
        )
        .unwrap();
        let a = s.fingerprint("p.a_t");
        let b_base = super::base_hash(s.get("p.b_t").unwrap()) as u64;
        assert_eq!(
            s.fingerprint("p.b_t"),
            b_base.wrapping_add(a).wrapping_add(a).rotate_left(1)
        );
        let c_base = super::base_hash(s.get("p.c_t").unwrap()) as u64;
        assert_eq!(s.fingerprint("p.c_t"), c_base.rotate_left(1));
    }
}

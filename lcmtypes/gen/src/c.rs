//! The C interop harness emitter: one C program, built on lcm-gen's C code for every struct
//! of the schema, that decodes messages with lcm-gen's decoders, prints them in the canonical
//! dump format of `lcmtypes::testing` and re-encodes them with lcm-gen's encoders.
//!
//! It includes `<pkg>_<name>.h` for every struct (`a.b.x_t` is `a_b_x_t`, as lcm-gen names
//! it) and defines `dump_<pkg>_<name>(FILE *, const char *path, const T *)` per struct.
//! The program speaks a line protocol:
//!
//! - `harness fingerprints` prints `TYPE 0x<16 hex digits>` per struct, from lcm-gen's
//!   `__<T>_get_hash()`.
//! - `harness` (or `harness decode`) reads lines `TYPE HEX` from stdin (`TYPE` the LCM name
//!   `package.name_t`, `HEX` the whole message, fingerprint first). For each it prints
//!   `== TYPE`, then either one `!! reason` line (unknown type, bad hex, decode failure, bytes
//!   left over) or the dump lines followed by `>> HEX` of lcm-gen's re-encoding. Empty lines
//!   are skipped.
//!
//! Dump lines are `path value`, paths like `a.b[2][0].c`: integers in decimal, `byte` as
//! 0..255, `boolean` as the stored byte (0 or 1 for a canonical encoder), `float` and
//! `double` as `0x` and the hex of their bits (8 and 16 digits), strings as `s:` and the
//! lowercase hex of their bytes.

use std::fmt::Write;

use crate::ast::{Dim, Member, Struct, TypeRef};
use crate::Schema;

/// The C name lcm-gen gives a struct: `selfother.image_t` is `selfother_image_t`.
pub fn c_type_name(s: &Struct) -> String {
    if s.package.is_empty() {
        s.name.clone()
    } else {
        format!("{}_{}", s.package.replace('.', "_"), s.name)
    }
}

/// The fixed part of the harness: headers and the scalar dumpers.
const PRELUDE: &str = r#"#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#define HARNESS_PATH_LEN 512

static void harness_join(char *dst, const char *path, const char *field)
{
    if (path[0] == '\0')
        snprintf(dst, HARNESS_PATH_LEN, "%s", field);
    else
        snprintf(dst, HARNESS_PATH_LEN, "%s.%s", path, field);
}

static void harness_index(char *dst, const char *path, int64_t i)
{
    snprintf(dst, HARNESS_PATH_LEN, "%s[%" PRId64 "]", path, i);
}

static void harness_dump_int8_t(FILE *out, const char *path, int8_t v)
{
    fprintf(out, "%s %d\n", path, (int)v);
}

static void harness_dump_int16_t(FILE *out, const char *path, int16_t v)
{
    fprintf(out, "%s %d\n", path, (int)v);
}

static void harness_dump_int32_t(FILE *out, const char *path, int32_t v)
{
    fprintf(out, "%s %" PRId32 "\n", path, v);
}

static void harness_dump_int64_t(FILE *out, const char *path, int64_t v)
{
    fprintf(out, "%s %" PRId64 "\n", path, v);
}

static void harness_dump_byte(FILE *out, const char *path, uint8_t v)
{
    fprintf(out, "%s %u\n", path, (unsigned)v);
}

static void harness_dump_boolean(FILE *out, const char *path, int8_t v)
{
    fprintf(out, "%s %d\n", path, (int)v);
}

static void harness_dump_float(FILE *out, const char *path, float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    fprintf(out, "%s 0x%08" PRIx32 "\n", path, bits);
}

static void harness_dump_double(FILE *out, const char *path, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    fprintf(out, "%s 0x%016" PRIx64 "\n", path, bits);
}

static void harness_dump_string(FILE *out, const char *path, const char *v)
{
    fprintf(out, "%s s:", path);
    for (const unsigned char *p = (const unsigned char *)v; p != NULL && *p != '\0'; p++)
        fprintf(out, "%02x", (unsigned)*p);
    fputc('\n', out);
}

static void harness_print_hex(const char *prefix, const uint8_t *data, int len)
{
    static const char digits[] = "0123456789abcdef";
    fputs(prefix, stdout);
    for (int i = 0; i < len; i++) {
        putchar(digits[data[i] >> 4]);
        putchar(digits[data[i] & 15]);
    }
    putchar('\n');
}

static int harness_hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

"#;

/// The fixed part of `main` after the per-type dispatch.
const MAIN_TAIL: &str = r#"
int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "fingerprints") == 0) {
        harness_fingerprints();
        return 0;
    }
    if (argc > 2 || (argc == 2 && strcmp(argv[1], "decode") != 0)) {
        fprintf(stderr, "usage: %s [decode|fingerprints]\n", argv[0]);
        return 2;
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t got;
    while ((got = getline(&line, &cap, stdin)) >= 0) {
        while (got > 0 && (line[got - 1] == '\n' || line[got - 1] == '\r'))
            line[--got] = '\0';
        if (got == 0)
            continue;
        char *space = strchr(line, ' ');
        if (space == NULL) {
            printf("== %s\n!! expected a line 'TYPE HEX'\n", line);
            continue;
        }
        *space = '\0';
        const char *type = line;
        const char *hex = space + 1;
        printf("== %s\n", type);
        size_t digits = strlen(hex);
        if (digits % 2 != 0 || digits / 2 > (size_t)INT_MAX) {
            printf("!! bad hex length %zu\n", digits);
            continue;
        }
        int len = (int)(digits / 2);
        uint8_t *buf = malloc((size_t)len + 1);
        if (buf == NULL) {
            printf("!! out of memory\n");
            continue;
        }
        int ok = 1;
        for (int i = 0; i < len; i++) {
            int hi = harness_hex_digit(hex[2 * i]), lo = harness_hex_digit(hex[2 * i + 1]);
            if (hi < 0 || lo < 0) {
                ok = 0;
                break;
            }
            buf[i] = (uint8_t)(hi * 16 + lo);
        }
        if (!ok)
            printf("!! bad hex digit\n");
        else if (!harness_dispatch(type, buf, len))
            printf("!! unknown type\n");
        free(buf);
    }
    free(line);
    return 0;
}
"#;

impl Schema {
    /// The C harness over lcm-gen's C code for every struct (see the [module docs](self)).
    pub fn emit_c_harness(&self) -> String {
        let mut out =
            String::from("/* Generated by lcmgen: the interop harness. Do not edit. */\n");
        out.push_str(PRELUDE);
        for s in self.structs() {
            let _ = writeln!(out, "#include \"{}.h\"", c_type_name(s));
        }
        out.push('\n');
        for s in self.structs() {
            let c = c_type_name(s);
            let _ = writeln!(
                out,
                "static void dump_{c}(FILE *out, const char *path, const {c} *s);"
            );
        }
        for s in self.structs() {
            self.emit_c_dump(s, &mut out);
        }
        for s in self.structs() {
            emit_c_run(s, &mut out);
        }
        out.push_str("\nstatic void harness_fingerprints(void)\n{\n");
        for s in self.structs() {
            let _ = writeln!(
                out,
                "    printf(\"%s 0x%016\" PRIx64 \"\\n\", \"{}\", (uint64_t)__{}_get_hash());",
                s.full_name(),
                c_type_name(s)
            );
        }
        out.push_str(
            "}\n\nstatic int harness_dispatch(const char *type, const uint8_t *buf, int len)\n{\n",
        );
        for s in self.structs() {
            let _ = writeln!(
                out,
                "    if (strcmp(type, \"{}\") == 0) {{\n        harness_run_{}(buf, len);\n        return 1;\n    }}",
                s.full_name(),
                c_type_name(s)
            );
        }
        out.push_str("    (void)buf;\n    (void)len;\n    return 0;\n}\n");
        out.push_str(MAIN_TAIL);
        out
    }

    fn emit_c_dump(&self, s: &Struct, out: &mut String) {
        let c = c_type_name(s);
        let _ = writeln!(
            out,
            "\nstatic void dump_{c}(FILE *out, const char *path, const {c} *s)\n{{"
        );
        if s.members.is_empty() {
            out.push_str("    (void)out;\n    (void)path;\n    (void)s;\n");
        } else {
            out.push_str("    char p0[HARNESS_PATH_LEN];\n");
        }
        for m in &s.members {
            let _ = writeln!(out, "    harness_join(p0, path, \"{}\");", m.name);
            self.emit_c_member(m, 0, &format!("s->{}", m.name), out);
        }
        out.push_str("}\n");
    }

    /// The dump of `value` (member `m` indexed by its first `depth` dimensions), whose path
    /// is in `p<depth>`.
    fn emit_c_member(&self, m: &Member, depth: usize, value: &str, out: &mut String) {
        let indent = "    ".repeat(depth + 1);
        let Some(dim) = m.dims.get(depth) else {
            let call = match &m.ty {
                TypeRef::Primitive(p) => {
                    format!("harness_dump_{}(out, p{depth}, {value});", p.lcm_name())
                }
                TypeRef::Struct(t) => {
                    let inner = self.get(t).expect("validated: member types exist");
                    format!("dump_{}(out, p{depth}, &{value});", c_type_name(inner))
                }
            };
            let _ = writeln!(out, "{indent}{call}");
            return;
        };
        let bound = match dim {
            Dim::Const { size, .. } => size.to_string(),
            Dim::Var(n) => format!("(int64_t)s->{n}"),
        };
        let (i, next) = (format!("i{depth}"), depth + 1);
        let _ = writeln!(
            out,
            "{indent}for (int64_t {i} = 0; {i} < {bound}; {i}++) {{\n{indent}    \
             char p{next}[HARNESS_PATH_LEN];\n{indent}    harness_index(p{next}, p{depth}, {i});"
        );
        self.emit_c_member(m, next, &format!("{value}[{i}]"), out);
        let _ = writeln!(out, "{indent}}}");
    }
}

/// `harness_run_<T>`: decode, dump, re-encode one message.
fn emit_c_run(s: &Struct, out: &mut String) {
    let c = c_type_name(s);
    let _ = write!(
        out,
        r#"
static void harness_run_{c}(const uint8_t *buf, int len)
{{
    {c} msg;
    memset(&msg, 0, sizeof msg);
    int used = {c}_decode(buf, 0, len, &msg);
    if (used < 0) {{
        printf("!! decode failed (%d)\n", used);
        return;
    }}
    if (used != len) {{
        printf("!! decoding used %d of %d bytes\n", used, len);
        {c}_decode_cleanup(&msg);
        return;
    }}
    dump_{c}(stdout, "", &msg);
    int size = {c}_encoded_size(&msg);
    uint8_t *enc = malloc(size > 0 ? (size_t)size : 1);
    int wrote = enc == NULL ? -1 : {c}_encode(enc, 0, size, &msg);
    if (wrote != size)
        printf("!! encode returned %d, encoded_size %d\n", wrote, size);
    else
        harness_print_hex(">> ", enc, size);
    free(enc);
    {c}_decode_cleanup(&msg);
}}
"#
    );
}

#[cfg(test)]
mod tests {
    use crate::schema_from_str;

    fn harness(text: &str) -> String {
        schema_from_str("h.lcm", text).unwrap().emit_c_harness()
    }

    #[test]
    fn includes_and_names_follow_lcm_gen() {
        let h = harness("package a.b; struct x_t { int32_t n; } struct y_t { x_t x; }");
        assert!(
            h.contains("#include \"a_b_x_t.h\"\n#include \"a_b_y_t.h\"\n"),
            "{h}"
        );
        assert!(
            h.contains("static void dump_a_b_y_t(FILE *out, const char *path, const a_b_y_t *s)")
        );
        assert!(h.contains("dump_a_b_x_t(out, p0, &s->x);"), "{h}");
        assert!(
            h.contains("\"a.b.x_t\", (uint64_t)__a_b_x_t_get_hash()"),
            "{h}"
        );
        assert!(h.contains(
            "if (strcmp(type, \"a.b.y_t\") == 0) {\n        harness_run_a_b_y_t(buf, len);"
        ));
        assert!(h.contains("int used = a_b_y_t_decode(buf, 0, len, &msg);"));
        assert!(h.contains("int wrote = enc == NULL ? -1 : a_b_y_t_encode(enc, 0, size, &msg);"));
    }

    #[test]
    fn arrays_index_every_dimension_with_its_size() {
        let h = harness(
            "package p; struct t_t { int8_t n; int16_t m; float rows[n][2]; double cols[2][m];\n\
             string names[n]; u_t us[m]; boolean ok; byte b; }\nstruct u_t { }",
        );
        let rows = "    harness_join(p0, path, \"rows\");\n    \
            for (int64_t i0 = 0; i0 < (int64_t)s->n; i0++) {\n        \
            char p1[HARNESS_PATH_LEN];\n        harness_index(p1, p0, i0);\n        \
            for (int64_t i1 = 0; i1 < 2; i1++) {\n            \
            char p2[HARNESS_PATH_LEN];\n            harness_index(p2, p1, i1);\n            \
            harness_dump_float(out, p2, s->rows[i0][i1]);\n        }\n    }\n";
        assert!(h.contains(rows), "{h}");
        assert!(h.contains("i0 < 2; i0++"));
        assert!(h.contains("i1 < (int64_t)s->m; i1++"));
        assert!(h.contains("harness_dump_double(out, p2, s->cols[i0][i1]);"));
        assert!(h.contains("harness_dump_string(out, p1, s->names[i0]);"));
        assert!(h.contains("dump_p_u_t(out, p1, &s->us[i0]);"));
        assert!(h.contains("harness_dump_boolean(out, p0, s->ok);"));
        assert!(h.contains("harness_dump_byte(out, p0, s->b);"));
        // The empty struct still gets a dumper and a runner.
        assert!(h.contains(
            "static void dump_p_u_t(FILE *out, const char *path, const p_u_t *s)\n{\n    (void)out;"
        ));
        assert!(h.contains("static void harness_run_p_u_t("));
    }

    #[test]
    fn types_without_package_keep_their_name() {
        let h = harness("struct bare_t { int64_t utime; }");
        assert!(h.contains("#include \"bare_t.h\""));
        assert!(h.contains("harness_dump_int64_t(out, p0, s->utime);"));
        assert!(h.contains("\"bare_t\", (uint64_t)__bare_t_get_hash()"));
    }
}

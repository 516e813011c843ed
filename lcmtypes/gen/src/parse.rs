//! A parser for the LCM type language (what lcm-gen reads): `package a.b;`, `struct name { … }`,
//! members `type name[dim]…, name2;`, `const type NAME = value, …;`, `//` and `/* */` comments.

use std::path::{Path, PathBuf};

use crate::ast::{ConstValue, Constant, Dim, Member, Primitive, Struct, TypeRef};
use crate::SchemaError;

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Number(String),
    Punct(char),
}

struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
    line: usize,
    file: &'a Path,
}

impl<'a> Lexer<'a> {
    fn error(&self, line: usize, message: impl Into<String>) -> SchemaError {
        SchemaError {
            file: self.file.to_path_buf(),
            line,
            message: message.into(),
        }
    }

    fn tokens(mut self) -> Result<Vec<(Tok, usize)>, SchemaError> {
        let mut out = Vec::new();
        while self.pos < self.src.len() {
            let c = self.src[self.pos];
            match c {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                c if c.is_ascii_whitespace() => self.pos += 1,
                b'/' if self.src.get(self.pos + 1) == Some(&b'/') => {
                    while self.pos < self.src.len() && self.src[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                }
                b'/' if self.src.get(self.pos + 1) == Some(&b'*') => {
                    let start = self.line;
                    self.pos += 2;
                    loop {
                        match self.src.get(self.pos) {
                            None => return Err(self.error(start, "unterminated /* comment")),
                            Some(b'*') if self.src.get(self.pos + 1) == Some(&b'/') => {
                                self.pos += 2;
                                break;
                            }
                            Some(b'\n') => {
                                self.line += 1;
                                self.pos += 1
                            }
                            Some(_) => self.pos += 1,
                        }
                    }
                }
                b'{' | b'}' | b'[' | b']' | b';' | b',' | b'=' => {
                    out.push((Tok::Punct(c as char), self.line));
                    self.pos += 1;
                }
                c if c.is_ascii_alphabetic() || c == b'_' => {
                    let s =
                        self.take_while(|c| c.is_ascii_alphanumeric() || c == b'_' || c == b'.');
                    out.push((Tok::Word(s), self.line));
                }
                c if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' => {
                    let s = self.take_while(|c| {
                        c.is_ascii_alphanumeric() || matches!(c, b'.' | b'-' | b'+')
                    });
                    out.push((Tok::Number(s), self.line));
                }
                _ => {
                    return Err(
                        self.error(self.line, format!("unexpected character '{}'", c as char))
                    )
                }
            }
        }
        Ok(out)
    }

    fn take_while(&mut self, keep: impl Fn(u8) -> bool) -> String {
        let start = self.pos;
        while self.pos < self.src.len() && keep(self.src[self.pos]) {
            self.pos += 1;
        }
        String::from_utf8_lossy(&self.src[start..self.pos]).into_owned()
    }
}

struct Parser<'a> {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    file: &'a Path,
    package: String,
}

impl Parser<'_> {
    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map_or(1, |t| t.1)
    }

    fn error(&self, message: impl Into<String>) -> SchemaError {
        SchemaError {
            file: self.file.to_path_buf(),
            line: self.line(),
            message: message.into(),
        }
    }

    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn next(&mut self, what: &str) -> Result<Tok, SchemaError> {
        let t = self
            .toks
            .get(self.pos)
            .map(|t| t.0.clone())
            .ok_or_else(|| self.error(format!("unexpected end of file, expected {what}")))?;
        self.pos += 1;
        Ok(t)
    }

    fn word(&mut self, what: &str) -> Result<String, SchemaError> {
        match self.next(what)? {
            Tok::Word(w) => Ok(w),
            t => {
                self.pos -= 1;
                Err(self.error(format!("expected {what}, found {}", show(&t))))
            }
        }
    }

    fn punct(&mut self, c: char) -> Result<(), SchemaError> {
        match self.next(&format!("'{c}'"))? {
            Tok::Punct(p) if p == c => Ok(()),
            t => {
                self.pos -= 1;
                Err(self.error(format!("expected '{c}', found {}", show(&t))))
            }
        }
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::Punct(c)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn identifier(&mut self, what: &str) -> Result<String, SchemaError> {
        let w = self.word(what)?;
        if w.contains('.') || w.starts_with(|c: char| c.is_ascii_digit()) {
            self.pos -= 1;
            return Err(self.error(format!("'{w}' is not a valid {what}")));
        }
        Ok(w)
    }

    fn file(mut self) -> Result<Vec<Struct>, SchemaError> {
        let mut structs = Vec::new();
        while let Some(t) = self.peek().cloned() {
            match t {
                Tok::Word(w) if w == "package" => {
                    self.pos += 1;
                    // As in lcm-gen, a package statement applies to the structs after it.
                    self.package = self.word("a package name")?;
                    self.punct(';')?;
                }
                Tok::Word(w) if w == "struct" => {
                    self.pos += 1;
                    structs.push(self.structure()?);
                }
                Tok::Word(w) if w == "enum" => {
                    return Err(self.error("enums are deprecated in LCM and not supported"))
                }
                t => {
                    return Err(self.error(format!(
                        "expected 'package' or 'struct', found {}",
                        show(&t)
                    )))
                }
            }
        }
        Ok(structs)
    }

    fn structure(&mut self) -> Result<Struct, SchemaError> {
        let line = self.line();
        let name = self.identifier("struct name")?;
        self.punct('{')?;
        let mut s = Struct {
            package: self.package.clone(),
            name,
            members: Vec::new(),
            constants: Vec::new(),
            file: self.file.to_path_buf(),
            line,
        };
        while !self.eat('}') {
            if self.peek() == Some(&Tok::Word("const".into())) {
                self.pos += 1;
                self.constants(&mut s)?;
            } else {
                self.members(&mut s)?;
            }
        }
        Ok(s)
    }

    fn type_ref(&mut self) -> Result<TypeRef, SchemaError> {
        let w = self.word("a type")?;
        if let Some(p) = Primitive::from_name(&w) {
            return Ok(TypeRef::Primitive(p));
        }
        if w.starts_with('.') || w.ends_with('.') || w.contains("..") {
            self.pos -= 1;
            return Err(self.error(format!("'{w}' is not a valid type name")));
        }
        Ok(TypeRef::Struct(
            if w.contains('.') || self.package.is_empty() {
                w
            } else {
                format!("{}.{w}", self.package)
            },
        ))
    }

    fn members(&mut self, s: &mut Struct) -> Result<(), SchemaError> {
        let ty = self.type_ref()?;
        loop {
            let line = self.line();
            let name = self.identifier("member name")?;
            let mut dims = Vec::new();
            while self.eat('[') {
                let dim = match self.next("an array size")? {
                    Tok::Number(text) => {
                        let size = text.parse::<usize>().map_err(|_| {
                            self.error(format!("array size '{text}' is not a non-negative integer"))
                        })?;
                        Dim::Const { size, text }
                    }
                    Tok::Word(w) => Dim::Var(w),
                    t => {
                        return Err(
                            self.error(format!("expected an array size, found {}", show(&t)))
                        )
                    }
                };
                self.punct(']')?;
                dims.push(dim);
            }
            s.members.push(Member {
                name,
                ty: ty.clone(),
                dims,
                line,
            });
            if self.end_of_list()? {
                return Ok(());
            }
        }
    }

    /// After a declarator: `;` ends the declaration (true), `,` starts another (false).
    fn end_of_list(&mut self) -> Result<bool, SchemaError> {
        match self.next("';' or ','")? {
            Tok::Punct(';') => Ok(true),
            Tok::Punct(',') => Ok(false),
            t => {
                self.pos -= 1;
                Err(self.error(format!("expected ';' or ',', found {}", show(&t))))
            }
        }
    }

    fn constants(&mut self, s: &mut Struct) -> Result<(), SchemaError> {
        let ty = match self.type_ref()? {
            TypeRef::Primitive(p)
                if p.is_integer() || matches!(p, Primitive::Float | Primitive::Double) =>
            {
                p
            }
            t => {
                return Err(self.error(format!(
                    "constants must be integers or floating point, not {t:?}"
                )))
            }
        };
        loop {
            let line = self.line();
            let name = self.identifier("constant name")?;
            self.punct('=')?;
            let text = match self.next("a constant value")? {
                Tok::Number(n) => n,
                t => return Err(self.error(format!("expected a number, found {}", show(&t)))),
            };
            let value = parse_const(ty, &text)
                .ok_or_else(|| self.error(format!("'{text}' is not a valid {}", ty.lcm_name())))?;
            s.constants.push(Constant {
                name,
                ty,
                value,
                text,
                line,
            });
            if self.end_of_list()? {
                return Ok(());
            }
        }
    }
}

fn parse_const(ty: Primitive, text: &str) -> Option<ConstValue> {
    if ty.is_integer() {
        let (neg, digits) = match text.strip_prefix('-') {
            Some(d) => (true, d),
            None => (false, text.strip_prefix('+').unwrap_or(text)),
        };
        let magnitude = match digits
            .strip_prefix("0x")
            .or_else(|| digits.strip_prefix("0X"))
        {
            Some(hex) => i128::from_str_radix(hex, 16).ok()?,
            None => digits.parse::<i128>().ok()?,
        };
        let v = if neg { -magnitude } else { magnitude };
        let (lo, hi) = match ty {
            Primitive::Int8 => (i8::MIN as i128, i8::MAX as i128),
            Primitive::Int16 => (i16::MIN as i128, i16::MAX as i128),
            Primitive::Int32 => (i32::MIN as i128, i32::MAX as i128),
            _ => (i64::MIN as i128, i64::MAX as i128),
        };
        (lo..=hi).contains(&v).then_some(ConstValue::Int(v as i64))
    } else {
        text.parse::<f64>().ok().map(ConstValue::Float)
    }
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Word(w) => format!("'{w}'"),
        Tok::Number(n) => format!("'{n}'"),
        Tok::Punct(c) => format!("'{c}'"),
    }
}

/// Parses one .lcm file's text.
pub fn parse_str(file: &Path, text: &str) -> Result<Vec<Struct>, SchemaError> {
    let toks = Lexer {
        src: text.as_bytes(),
        pos: 0,
        line: 1,
        file,
    }
    .tokens()?;
    Parser {
        toks,
        pos: 0,
        file,
        package: String::new(),
    }
    .file()
}

/// Reads and parses one .lcm file.
pub fn parse_file(file: &Path) -> Result<Vec<Struct>, SchemaError> {
    let text = std::fs::read_to_string(file).map_err(|e| SchemaError {
        file: PathBuf::from(file),
        line: 0,
        message: format!("cannot read: {e}"),
    })?;
    parse_str(file, &text)
}

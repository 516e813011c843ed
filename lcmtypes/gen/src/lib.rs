//! A code generator for the LCM type language.
//!
//! It reads `.lcm` schemas (packages, primitives, strings, nested and cross-file structs,
//! fixed and variable multi-dimensional arrays, constants), checks them, computes each type's
//! fingerprint exactly as lcm-gen does ([`hash`]), and emits Rust structs with encode, decode,
//! encoded size and fingerprint ([`rust`]). Schema errors carry the file and line. For interop
//! tests it also emits a C harness over lcm-gen's C code ([`c`]).
//!
//! ```no_run
//! let schema = lcmgen::Generator::new().dir("lcmtypes").load().unwrap();
//! let code = schema.emit_rust(&lcmgen::RustOptions::default());
//! ```

pub mod ast;
pub mod c;
pub mod hash;
mod naming;
pub mod parse;
pub mod rust;
mod validate;

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

pub use ast::{Dim, Member, Primitive, Struct, TypeRef};
pub use rust::RustOptions;

/// A schema error, with the file and line it was found at.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SchemaError {
    pub file: PathBuf,
    pub line: usize,
    pub message: String,
}

impl fmt::Display for SchemaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file.display(), self.line, self.message)
    }
}

/// Collects the .lcm files to generate from.
#[derive(Debug, Default, Clone)]
pub struct Generator {
    files: Vec<PathBuf>,
}

impl Generator {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one .lcm file.
    pub fn file(mut self, path: impl AsRef<Path>) -> Self {
        self.files.push(path.as_ref().to_path_buf());
        self
    }

    /// Adds every `*.lcm` file directly inside `dir`, in name order.
    pub fn dir(mut self, dir: impl AsRef<Path>) -> Self {
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir.as_ref())
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "lcm"))
                    .collect()
            })
            .unwrap_or_default();
        found.sort();
        self.files.extend(found);
        self
    }

    /// The files added so far (for `cargo:rerun-if-changed`).
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Parses and checks every file.
    pub fn load(&self) -> Result<Schema, SchemaError> {
        let mut structs = Vec::new();
        for f in &self.files {
            structs.extend(parse::parse_file(f)?);
        }
        Schema::new(structs)
    }
}

/// A checked set of struct definitions.
#[derive(Debug, Clone)]
pub struct Schema {
    structs: BTreeMap<String, Struct>,
}

impl Schema {
    /// Checks `structs`: unique names, known member types, dimensions that name earlier
    /// integer members, unique member and constant names.
    pub fn new(structs: Vec<Struct>) -> Result<Self, SchemaError> {
        let mut map = BTreeMap::new();
        for s in structs {
            let name = s.full_name();
            if let Some(prev) = map.get(&name) {
                let prev: &Struct = prev;
                return Err(SchemaError {
                    file: s.file.clone(),
                    line: s.line,
                    message: format!(
                        "struct {name} is already defined at {}:{}",
                        prev.file.display(),
                        prev.line
                    ),
                });
            }
            map.insert(name, s);
        }
        let schema = Self { structs: map };
        validate::check(&schema)?;
        Ok(schema)
    }

    /// Every struct, by full name.
    pub fn structs(&self) -> impl Iterator<Item = &Struct> {
        self.structs.values()
    }

    /// The struct called `full_name` (`package.name`).
    pub fn get(&self, full_name: &str) -> Option<&Struct> {
        self.structs.get(full_name)
    }

    /// The fingerprint lcm-gen gives `full_name`.
    pub fn fingerprint(&self, full_name: &str) -> u64 {
        hash::fingerprint(self, full_name)
    }
}

/// Parses `text` as one schema file (for tests and tools).
pub fn schema_from_str(file: &str, text: &str) -> Result<Schema, SchemaError> {
    Schema::new(parse::parse_str(Path::new(file), text)?)
}

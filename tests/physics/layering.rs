//! The library's layers hold: a module imports only modules below it (docs/layout.md).
//!
//! Each top-level module of `src/` has a rank; a `crate::NAME` path in a file of module A must
//! name a module of lower rank than A, or A itself. Modules of equal rank are peers and may not
//! import each other (`orbit` and `diffusion`: the orbits never depend on the analytic model).
//! The check reads the source text, so it covers every path (`use` lines, paths written inline,
//! unit tests included) and needs no build of a second crate. Comments are skipped, so a doc
//! comment may name a higher layer in prose.
//!
//! The same holds one level up, in the command line: a module of `cli/src/commands/` uses
//! `commands::common`, the MPI transport `commands::mpi` and the library, never another command
//! (`commands_never_import_each_other`); `mpi` itself imports no command.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every top-level module of the library, lowest first; modules in one group are peers.
const LAYERS: &[&[&str]] = &[
    &["units", "rng"],
    &["math"],
    &["galaxy"],
    &["resonance"],
    &["subhalo"],
    &["diffusion", "orbit"],
    &["montecarlo"],
    &["scenario"],
    &["provenance"],
    &["report"],
    &["output"],
    &["drive"],
];

fn rank(module: &str) -> Option<usize> {
    LAYERS.iter().position(|group| group.contains(&module))
}

/// The text of `source` outside comments (line comments, doc comments and block comments) and
/// outside string literals, so that prose and messages never count as imports.
fn code_only(source: &str) -> String {
    let mut out = String::with_capacity(source.len());
    let b = source.as_bytes();
    let mut i = 0;
    let mut block_depth = 0usize;
    let mut in_string = false;
    while i < b.len() {
        let rest = &b[i..];
        if block_depth > 0 {
            if rest.starts_with(b"*/") {
                block_depth -= 1;
                i += 2;
            } else if rest.starts_with(b"/*") {
                block_depth += 1;
                i += 2;
            } else {
                if b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
        } else if in_string {
            if b[i] == b'\\' {
                i += 2;
            } else {
                if b[i] == b'"' {
                    in_string = false;
                } else if b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
        } else if rest.starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if rest.starts_with(b"/*") {
            block_depth = 1;
            i += 2;
        } else if b[i] == b'"' {
            in_string = true;
            i += 1;
        } else if rest.starts_with(b"r#\"") {
            // a raw string r#"..."#, which may hold quotes
            let end = b[i + 3..].windows(2).position(|w| w == b"\"#");
            let text = &source[i..end.map_or(b.len(), |p| i + 3 + p + 2)];
            out.extend(std::iter::repeat_n('\n', text.matches('\n').count()));
            i += text.len();
        } else if rest.starts_with(b"'\\''") {
            i += 4; // the char literal '\''
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // a char literal such as '"' or '\\': skip it whole
            let end = b[i + 1..]
                .iter()
                .skip(1)
                .position(|&c| c == b'\'')
                .map_or(b.len(), |p| i + 2 + p + 1);
            i = end;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// The modules `code` names by `crate::NAME` paths, with the line of each.
fn crate_paths(code: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in code.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("crate::") {
            // `erasure_crate::` or `my_crate::` is another name: require a word boundary
            let before = rest[..at].chars().last();
            let tail = &rest[at + "crate::".len()..];
            let name: String = tail
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') && !name.is_empty()
            {
                found.push((n + 1, name));
            }
            rest = tail;
        }
    }
    found
}

/// The top-level module a file of the library belongs to: `src/NAME.rs` or `src/NAME/...`.
fn module_of(relative: &Path) -> Option<String> {
    let first = relative.components().next()?.as_os_str().to_str()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    (name != "lib").then(|| name.to_string())
}

/// Every upward or sideways import in `files` (path relative to `src/`, source text), as
/// "FILE:LINE: A (layer i) imports B (layer j)", plus every module missing from [`LAYERS`].
fn violations(files: &[(PathBuf, String)]) -> Vec<String> {
    let mut found = Vec::new();
    for (path, source) in files {
        let Some(module) = module_of(path) else {
            continue;
        };
        let Some(own) = rank(&module) else {
            found.push(format!(
                "{}: module `{module}` has no layer in LAYERS (tests/physics/layering.rs)",
                path.display()
            ));
            continue;
        };
        for (line, target) in crate_paths(&code_only(source)) {
            if target == module {
                continue;
            }
            match rank(&target) {
                Some(r) if r < own => {}
                Some(r) => found.push(format!(
                    "src/{}:{line}: `{module}` (layer {own}) imports `{target}` (layer {r}): a \
                     module may import only layers below its own",
                    path.display()
                )),
                None => found.push(format!(
                    "src/{}:{line}: `{module}` imports `crate::{target}`, which is no module of \
                     the library's layers",
                    path.display()
                )),
            }
        }
    }
    found
}

fn rust_files(root: &Path) -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                files.push((path.strip_prefix(root).unwrap().to_path_buf(), text));
            }
        }
    }
    files.sort();
    files
}

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_library_module_imports_only_lower_layers() {
    let files = rust_files(&repository().join("src"));
    assert!(files.len() > 50, "found only {} files under src/", files.len());
    let v = violations(&files);
    assert!(v.is_empty(), "the layers do not hold:\n{}", v.join("\n"));
}

#[test]
fn every_top_level_module_has_a_layer() {
    let lib = std::fs::read_to_string(repository().join("src/lib.rs")).unwrap();
    let code = code_only(&lib);
    let modules: Vec<&str> = code
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').trim())
        .collect();
    assert!(modules.len() >= 10, "src/lib.rs declares {modules:?}");
    let missing: Vec<_> = modules.iter().filter(|m| rank(m).is_none()).collect();
    assert!(missing.is_empty(), "no layer for {missing:?}");
}

#[test]
fn a_planted_upward_import_is_found() {
    let planted = |path: &str, text: &str| vec![(PathBuf::from(path), text.to_string())];
    // the same file with its upward import commented out, in a string or in prose passes
    let clean = "//! Uses `crate::report` in prose only.\n\
                 use crate::units::G;\n\
                 /* crate::output::table */\n\
                 const MESSAGE: &str = \"see crate::report::run\";\n";
    assert_eq!(violations(&planted("math/planted.rs", clean)), Vec::<String>::new());
    let upward = "use crate::units::G;\nuse crate::report::run::setup;\n";
    let v = violations(&planted("math/planted.rs", upward));
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(v[0].starts_with("src/math/planted.rs:2: `math` (layer 1) imports `report`"), "{v:?}");
    // an inline path counts as much as a `use`, and peers may not import each other
    let inline = "fn f() -> f64 { crate::diffusion::calibrated::thing() }\n";
    assert_eq!(violations(&planted("orbit/flyby.rs", inline)).len(), 1);
    // a module the table does not know is reported, not skipped
    assert_eq!(violations(&planted("newlayer/mod.rs", "")).len(), 1);
    // `my_crate::report` is another crate's path, not this one's
    assert!(violations(&planted("math/x.rs", "use my_crate::report;\n")).is_empty());
}

/// The modules of `cli/src/commands/` other than `mod.rs`: the commands, `common` and `mpi`.
fn command_modules(dir: &Path) -> BTreeMap<String, String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_str().unwrap().to_string();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .filter(|(name, _)| name != "mod")
        .collect()
}

/// What every command may use: the shared code and the MPI transport, which are no commands.
fn shared(module: &str) -> bool {
    module == "common" || module == "mpi"
}

/// "FILE:LINE" for each path by which one command module reaches another.
fn command_cross_imports(commands: &BTreeMap<String, String>) -> Vec<String> {
    let mut found = Vec::new();
    for (name, text) in commands {
        for (n, line) in code_only(text).lines().enumerate() {
            for other in commands.keys().filter(|o| *o != name && !shared(o)) {
                for prefix in ["super::", "commands::"] {
                    let path = format!("{prefix}{other}");
                    let hit = line.match_indices(&path).any(|(at, _)| {
                        let after = line[at + path.len()..].chars().next();
                        !after.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
                    });
                    if hit {
                        found.push(format!("cli/src/commands/{name}.rs:{}: uses {path}", n + 1));
                    }
                }
            }
        }
    }
    found
}

#[test]
fn commands_never_import_each_other() {
    let commands = command_modules(&repository().join("cli/src/commands"));
    assert!(commands.contains_key("run") && commands.contains_key("common"));
    let v = command_cross_imports(&commands);
    assert!(v.is_empty(), "commands import each other:\n{}", v.join("\n"));
    let mut planted = commands.clone();
    planted.insert("planted".into(), "fn f() { super::run::go() }\n".into());
    assert_eq!(command_cross_imports(&planted).len(), 1);
}

//! The repository's wiring, which no compiler checks: every example file is a declared
//! example, and the aarch64 leg of CI runs what it names.

use std::fs;
use std::path::Path;

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The examples' package (`examples/common/Cargo.toml`) declares its examples one by one
/// (their files are one folder up, where cargo would not find them): a file in
/// `examples/` that it does not declare would be built by nothing and silently missing
/// from `cargo run --example`.
#[test]
fn every_example_file_is_declared_in_the_examples_package() {
    let manifest = read(&root().join("examples/common/Cargo.toml"));
    let mut files: Vec<String> = fs::read_dir(root().join("examples"))
        .expect("examples/")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter_map(|f| f.strip_suffix(".rs").map(str::to_owned))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "examples found: {files:?}");
    for name in &files {
        let declared = format!("[[example]]\nname = \"{name}\"\npath = \"../{name}.rs\"\n");
        assert!(
            manifest.contains(&declared),
            "examples/{name}.rs is not declared in examples/common/Cargo.toml as\n{declared}"
        );
    }
    let declared = manifest.matches("[[example]]").count();
    assert_eq!(
        declared,
        files.len(),
        "examples/common/Cargo.toml declares {declared} examples for {} files",
        files.len()
    );
}

/// `tests/platform` compiles modules of `tests/it` for the aarch64 leg, which picks its
/// tests by module (`.ci/aarch64`): each module it names must be one that
/// `tests/platform` compiles (a filter that matches nothing runs nothing, and passes),
/// each module compiled there must be named (or it is built for nothing), and each must
/// still be a module of `tests/it`.
#[test]
fn the_aarch64_leg_runs_modules_that_tests_platform_compiles() {
    let platform = read(&root().join("tests/platform/main.rs"));
    let it = read(&root().join("tests/it/main.rs"));
    let modules: Vec<&str> = platform
        .lines()
        .filter_map(|l| l.strip_prefix("#[path = \"../it/"))
        .filter_map(|l| l.strip_suffix(".rs\"]"))
        .collect();
    assert!(modules.len() >= 5, "modules of tests/platform: {modules:?}");
    for m in &modules {
        assert!(
            it.lines().any(|l| l == format!("mod {m};")),
            "tests/platform compiles tests/it/{m}.rs, which tests/it/main.rs does not declare"
        );
    }
    let leg = read(&root().join(".ci/aarch64"));
    let command: Vec<&str> = leg
        .lines()
        .skip_while(|l| !l.contains("--test platform"))
        .scan(true, |more, l| {
            let this = (*more).then_some(l);
            *more = l.trim_end().ends_with('\\');
            this
        })
        .collect();
    assert!(!command.is_empty(), ".ci/aarch64 runs no `--test platform`");
    let args: Vec<&str> = command.iter().flat_map(|l| l.split_whitespace()).collect();
    let dashes = args
        .iter()
        .position(|&a| a == "--")
        .expect("test arguments");
    let mut named = Vec::new();
    let mut rest = args[dashes + 1..].iter();
    while let Some(&arg) = rest.next() {
        match arg {
            "--skip" => {
                rest.next();
            }
            "\\" => {}
            _ => {
                let module = arg.split("::").next().expect("a module");
                assert!(
                    modules.contains(&module),
                    ".ci/aarch64 runs `{arg}`, but tests/platform does not compile `{module}`"
                );
                named.push(module);
            }
        }
    }
    for m in &modules {
        assert!(
            named.contains(m),
            "tests/platform compiles `{m}`, which .ci/aarch64 does not run"
        );
    }
}

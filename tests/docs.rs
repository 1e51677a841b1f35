//! The documentation points at what exists: every page of the book's summary is there, the
//! front page stays short, and every `ops/…` command, `cargo … -p PACKAGE`, `--bench`,
//! `--example` and `--test` quoted in `README.md`, `benches/README.md` and the book's pages
//! (in backticks or code blocks) names a file, directory or package of the workspace.
//!
//! Only std: it reads the files relative to the package root, the working directory of an
//! integration test.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The longest the front page may be, in lines.
const README_MAX_LINES: usize = 150;
/// The book's sources.
const BOOK_SRC: &str = "docs/src";
/// Where the workspace's packages live, besides the root.
const PACKAGE_DIRS: [&str; 3] = ["shared", "services", "ops"];

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The files whose quoted commands are checked: the front page, the figures and every page of
/// the book.
fn documents() -> Vec<PathBuf> {
    let mut files = vec![PathBuf::from("README.md"), PathBuf::from("benches/README.md")];
    let entries = fs::read_dir(BOOK_SRC).unwrap_or_else(|e| panic!("cannot list {BOOK_SRC}: {e}"));
    let mut pages: Vec<PathBuf> = entries
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    pages.sort();
    files.extend(pages);
    files
}

/// The targets of the markdown links `[text](target)` in `text`, without their `#anchor`.
fn link_targets(text: &str) -> Vec<String> {
    let mut targets = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("](") {
        rest = &rest[at + 2..];
        let Some(end) = rest.find(')') else { break };
        let target = rest[..end].split('#').next().unwrap_or("").trim();
        if !target.is_empty() {
            targets.push(target.to_owned());
        }
        rest = &rest[end..];
    }
    targets
}

/// What `text` quotes as code: each line of a fenced code block, and each inline code span
/// (a span's line breaks read as spaces).
fn quoted(text: &str) -> Vec<String> {
    let mut snippets = Vec::new();
    let mut prose = String::new();
    let mut in_fence = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            prose.push('\n');
        } else if in_fence {
            snippets.push(line.to_owned());
        } else {
            prose.push_str(line);
            prose.push('\n');
        }
    }
    for (i, piece) in prose.split('`').enumerate() {
        if i % 2 == 1 && !piece.is_empty() {
            snippets.push(piece.replace('\n', " "));
        }
    }
    snippets
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')
}

/// The names `ops/<name>` in `snippet` that stand at the start of a path (not `x/ops/…`).
fn ops_names(snippet: &str) -> Vec<String> {
    let mut names = Vec::new();
    for (at, _) in snippet.match_indices("ops/") {
        let before = snippet[..at].chars().next_back();
        if before.is_some_and(|c| is_name_char(c) || c == '/') {
            continue;
        }
        let name: String = snippet[at + 4..].chars().take_while(|&c| is_name_char(c)).collect();
        let name = name.trim_end_matches('.');
        if !name.is_empty() {
            names.push(name.to_owned());
        }
    }
    names
}

/// The `name = "…"` of the `[package]` section of a manifest.
fn package_name(manifest: &str) -> Option<String> {
    let mut in_package = false;
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_package = line == "[package]";
        } else if in_package {
            if let Some(value) = line.strip_prefix("name") {
                let value = value.trim_start().strip_prefix('=')?.trim();
                return Some(value.trim_matches('"').to_owned());
            }
        }
    }
    None
}

/// Every package of the workspace by name, with its directory.
fn packages() -> BTreeMap<String, PathBuf> {
    let mut dirs = vec![PathBuf::from(".")];
    for parent in PACKAGE_DIRS {
        let entries = fs::read_dir(parent).unwrap_or_else(|e| panic!("cannot list {parent}: {e}"));
        dirs.extend(
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.join("Cargo.toml").is_file()),
        );
    }
    let mut packages = BTreeMap::new();
    for dir in dirs {
        let manifest = dir.join("Cargo.toml");
        let name =
            package_name(&read(&manifest)).unwrap_or_else(|| panic!("{} has no [package] name", manifest.display()));
        packages.insert(name, dir);
    }
    packages
}

/// A cargo command quoted in the docs: its subcommand and the values of the options checked.
#[derive(Debug, Default)]
struct CargoCommand {
    subcommand: String,
    package: Option<String>,
    /// (`--bench`, `--example` or `--test`, the target's name).
    targets: Vec<(String, String)>,
}

/// The cargo commands in `snippet` (`cargo run`, `cargo bench`, `cargo test`, `cargo build`),
/// read up to the program's own arguments (`--`) or the end of the shell command.
fn cargo_commands(snippet: &str) -> Vec<CargoCommand> {
    let words: Vec<&str> = snippet.split_whitespace().collect();
    let mut commands = Vec::new();
    for (i, pair) in words.windows(2).enumerate() {
        if pair[0] != "cargo" || !matches!(pair[1], "run" | "bench" | "test" | "build") {
            continue;
        }
        let mut command = CargoCommand {
            subcommand: pair[1].to_owned(),
            ..CargoCommand::default()
        };
        let args = &words[i + 2..];
        let end = args
            .iter()
            .position(|w| matches!(*w, "--" | "#" | "|" | "&&" | ";" | "<" | ">" | "&"));
        let args = &args[..end.unwrap_or(args.len())];
        for (j, word) in args.iter().enumerate() {
            let value = args.get(j + 1).map(|v| v.trim_end_matches(['.', ',', ')']).to_owned());
            match (*word, value) {
                ("-p" | "--package", Some(v)) => command.package = Some(v),
                (flag @ ("--bench" | "--example" | "--test"), Some(v)) => command.targets.push((flag.to_owned(), v)),
                _ => {}
            }
        }
        commands.push(command);
    }
    commands
}

/// Whether target `name` of kind `flag` exists in the package at `dir` (or at the root).
fn target_exists(flag: &str, name: &str, dir: &Path) -> bool {
    let sub = match flag {
        "--bench" => "benches",
        "--example" => "examples",
        _ => "tests",
    };
    let file = format!("{name}.rs");
    [
        dir.join(sub).join(&file),
        Path::new(sub).join(&file),
        dir.join(sub).join(name).join("main.rs"),
    ]
    .iter()
    .any(|p| p.is_file())
}

/// What is wrong with the cargo commands quoted in `file`'s `snippet`.
fn cargo_failures(file: &Path, snippet: &str, packages: &BTreeMap<String, PathBuf>) -> Vec<String> {
    let mut failures = Vec::new();
    for command in cargo_commands(snippet) {
        let dir = match &command.package {
            Some(name) => match packages.get(name) {
                Some(dir) => dir.clone(),
                None => {
                    failures.push(format!(
                        "{}: `cargo {} -p {name}` names no package of the workspace (`{snippet}`)",
                        file.display(),
                        command.subcommand
                    ));
                    continue;
                }
            },
            None => PathBuf::from("."),
        };
        for (flag, name) in &command.targets {
            if !target_exists(flag, name, &dir) {
                failures.push(format!(
                    "{}: `{flag} {name}` names no target of {} (`{snippet}`)",
                    file.display(),
                    dir.display()
                ));
            }
        }
    }
    failures
}

#[track_caller]
fn assert_none(failures: &[String]) {
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_page_the_book_summary_links_exists() {
    let summary = Path::new(BOOK_SRC).join("SUMMARY.md");
    let targets = link_targets(&read(&summary));
    assert!(!targets.is_empty(), "{} links no page", summary.display());
    let failures: Vec<String> = targets
        .iter()
        .filter(|t| !Path::new(BOOK_SRC).join(t).is_file())
        .map(|t| format!("{}: links {t}, which is not in {BOOK_SRC}", summary.display()))
        .collect();
    assert_none(&failures);
}

#[test]
fn every_relative_link_of_the_docs_names_a_file() {
    let mut failures = Vec::new();
    for file in documents() {
        let dir = file.parent().unwrap_or(Path::new("."));
        for target in link_targets(&read(&file)) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            if !dir.join(&target).exists() {
                failures.push(format!("{}: links {target}, which does not exist", file.display()));
            }
        }
    }
    assert_none(&failures);
}

#[test]
fn the_readme_is_a_front_page_of_at_most_150_lines() {
    let lines = read(Path::new("README.md")).lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md: {lines} lines, more than {README_MAX_LINES}"
    );
}

#[test]
fn every_ops_command_quoted_in_the_docs_exists() {
    let mut failures = Vec::new();
    for file in documents() {
        for snippet in quoted(&read(&file)) {
            for name in ops_names(&snippet) {
                if !Path::new("ops").join(&name).exists() {
                    failures.push(format!(
                        "{}: `ops/{name}` is not under ops/ (`{snippet}`)",
                        file.display()
                    ));
                }
            }
        }
    }
    assert_none(&failures);
}

#[test]
fn every_cargo_package_bench_and_example_quoted_in_the_docs_exists() {
    let packages = packages();
    assert!(
        packages.contains_key("throwcell"),
        "the root package is named throwcell: {packages:?}"
    );
    let mut failures = Vec::new();
    let mut commands = 0;
    for file in documents() {
        for snippet in quoted(&read(&file)) {
            commands += cargo_commands(&snippet).len();
            failures.extend(cargo_failures(&file, &snippet, &packages));
        }
    }
    assert!(commands > 0, "the docs quote no cargo command");
    assert_none(&failures);
}

#[test]
fn the_quoting_functions_read_what_the_docs_write() {
    let text = "Run `ops/launch --scenario sort`.\n```sh\ncargo bench -p throwcell --bench planner # x\n```\n";
    let snippets = quoted(text);
    assert_eq!(
        snippets,
        [
            "cargo bench -p throwcell --bench planner # x",
            "ops/launch --scenario sort"
        ]
    );
    assert_eq!(ops_names("shared/ops/x ops/cell.toml, ops/"), ["cell.toml"]);
    let commands = cargo_commands(&snippets[0]);
    assert_eq!(commands.len(), 1);
    assert_eq!(commands[0].package.as_deref(), Some("throwcell"));
    assert_eq!(commands[0].targets, [("--bench".to_owned(), "planner".to_owned())]);
    let after = cargo_commands("cargo run --release -p throwcell-planner -- once --bench no");
    assert!(after[0].targets.is_empty(), "arguments after -- are the program's");
    assert_eq!(link_targets("[a](b.md#c) [d](https://e/f)"), ["b.md", "https://e/f"]);
}

//! The repository explains itself (docs/architecture.md §9): no text file refers to a design document
//! or data folder outside the repository, or to issue numbers of the tracker, and every
//! reference to a section of `docs/architecture.md` points at a section that exists.
//!
//! The patterns are assembled at run time so that this file does not match itself.

use std::path::{Path, PathBuf};

/// Folders that are not part of the source: build output and version control.
const SKIP_DIRS: [&str; 2] = ["target", ".git"];

/// Every text file of the repository, except data files and the lock file.
fn text_files(root: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("readable directory") {
            let path = entry.expect("directory entry").path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if path.is_dir() {
                if !SKIP_DIRS.contains(&name) {
                    stack.push(path);
                }
                continue;
            }
            if name == "Cargo.lock" || name.ends_with(".csv") || name.ends_with(".svg") {
                continue;
            }
            if let Ok(text) = std::fs::read_to_string(&path) {
                out.push((path, text));
            }
        }
    }
    out
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_path_buf()
}

/// Whether `line` mentions a tracker number: the word, an optional plural `s`, spaces or `#`, then a digit.
fn mentions_issue_number(line: &str) -> bool {
    let lower = line.to_ascii_lowercase();
    let bytes = lower.as_bytes();
    let word = ["iss", "ue"].concat();
    let mut from = 0;
    while let Some(at) = lower[from..].find(&word) {
        let mut i = from + at + word.len();
        if bytes.get(i) == Some(&b's') {
            i += 1;
        }
        while matches!(bytes.get(i), Some(b' ') | Some(b'#')) {
            i += 1;
        }
        if i > from + at + word.len() && bytes.get(i).is_some_and(u8::is_ascii_digit) {
            return true;
        }
        from += at + word.len();
    }
    false
}

#[test]
fn no_reference_outside_the_repository_or_to_issue_numbers() {
    let outside = [["DESIGN", ".md"].concat(), ["../", "shared"].concat(), ["shared", "/data"].concat()];
    let mut found = Vec::new();
    for (path, text) in text_files(&root()) {
        for (n, line) in text.lines().enumerate() {
            if outside.iter().any(|p| line.contains(p.as_str())) || mentions_issue_number(line) {
                found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "references outside the repository or to issue numbers:\n{}", found.join("\n"));
}

#[test]
fn every_architecture_reference_names_a_section_that_exists() {
    let root = root();
    let doc = std::fs::read_to_string(root.join("docs/architecture.md")).expect("docs/architecture.md exists");
    let sections: Vec<String> = doc
        .lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|l| l.split('.').next())
        .map(str::to_owned)
        .collect();
    assert!(sections.len() >= 9, "the architecture document has its sections: {sections:?}");
    let needle = ["architecture.md", " §"].concat();
    let mut bad = Vec::new();
    let mut references = 0;
    for (path, text) in text_files(&root) {
        for (n, line) in text.lines().enumerate() {
            for (at, _) in line.match_indices(needle.as_str()) {
                let number: String = line[at + needle.len()..].chars().take_while(char::is_ascii_digit).collect();
                references += 1;
                if !sections.contains(&number) {
                    bad.push(format!("{}:{}: §{number}", path.display(), n + 1));
                }
            }
        }
    }
    assert!(references > 10, "the code points at the architecture document ({references} references)");
    assert!(bad.is_empty(), "references to sections that do not exist:\n{}", bad.join("\n"));
}

#[test]
fn the_issue_number_detector_works() {
    let word = ["Iss", "ue"].concat();
    assert!(mentions_issue_number(&format!("see {word} 6")));
    assert!(mentions_issue_number(&format!("{}s 2–5", word.to_lowercase())));
    assert!(mentions_issue_number(&format!("{word} #12")));
    assert!(!mentions_issue_number(&format!("a known {word} of the format")));
    assert!(!mentions_issue_number(&format!("{}s with 3 tables", word.to_lowercase())));
}

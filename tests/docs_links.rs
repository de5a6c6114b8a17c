//! The documentation's internal links resolve, and no file of the project cites a path outside
//! the repository (a clone has only what is in it).

use std::path::{Path, PathBuf};

/// Files under `dir` (recursively) whose name ends with one of `exts`, skipping build output,
/// study output and hidden directories.
fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            if !(name.starts_with('.') || name == "target" || name == "runs") {
                files(&path, exts, out);
            }
        } else if exts.iter().any(|e| name.ends_with(e)) {
            out.push(path);
        }
    }
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The targets of the Markdown links `[text](target)` in `text`.
fn link_targets(text: &str) -> Vec<&str> {
    let mut targets = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        if let Some(end) = rest.find(')') {
            targets.push(&rest[..end]);
        }
    }
    targets
}

#[test]
fn every_internal_markdown_link_resolves() {
    let mut docs = Vec::new();
    files(root(), &[".md"], &mut docs);
    assert!(docs.len() > 10, "found {} Markdown files", docs.len());
    let mut broken = Vec::new();
    let mut checked = 0;
    for doc in &docs {
        let text = std::fs::read_to_string(doc).unwrap();
        for target in link_targets(&text) {
            if target.contains("://") || target.starts_with('#') || target.starts_with("mailto:") {
                continue;
            }
            let path = target.split('#').next().unwrap();
            checked += 1;
            if !doc.parent().unwrap().join(path).exists() {
                broken.push(format!(
                    "{}: {target}",
                    doc.strip_prefix(root()).unwrap().display()
                ));
            }
        }
    }
    assert!(checked > 30, "only {checked} links checked");
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn no_file_cites_a_path_outside_the_repository() {
    let mut sources = Vec::new();
    files(
        root(),
        &[".rs", ".md", ".toml", ".py", ".sh", ".txt", ".sbatch"],
        &mut sources,
    );
    // Assembled so that this file does not match itself.
    let needle = ["shared", "reference"].join("/");
    let offenders: Vec<String> = sources
        .iter()
        .filter(|p| std::fs::read_to_string(p).is_ok_and(|t| t.contains(&needle)))
        .map(|p| p.strip_prefix(root()).unwrap().display().to_string())
        .collect();
    assert!(offenders.is_empty(), "cite {needle}: {offenders:?}");
}

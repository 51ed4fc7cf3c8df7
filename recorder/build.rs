//! Stamps the binary with the commit it was built from (`GLIDE_COMMIT`), "unknown" outside a
//! git checkout, and with the target triple it was built for (`GLIDE_TARGET`).

use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_owned());
    println!("cargo:rustc-env=GLIDE_COMMIT={commit}");
    let target = std::env::var("TARGET").unwrap_or_else(|_| "unknown".to_owned());
    println!("cargo:rustc-env=GLIDE_TARGET={target}");
    // A new commit moves HEAD: the branch ref it names (a file, or a line of packed-refs),
    // or HEAD itself when detached.
    let mut watched = vec!["../.git/HEAD".to_owned(), "../.git/packed-refs".to_owned()];
    if let Some(branch) = std::fs::read_to_string("../.git/HEAD")
        .ok()
        .and_then(|h| h.strip_prefix("ref: ").map(str::trim).map(str::to_owned))
    {
        watched.push(format!("../.git/{branch}"));
    }
    for path in watched {
        if std::path::Path::new(&path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}

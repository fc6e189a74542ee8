//! Bakes the build id into the binary: `ELEVIB_BUILD_ID`, 16 hex digits of a 128-bit
//! FNV-1a hash over every file of `src/` and `shaders/`, `Cargo.toml`, `Cargo.lock` and
//! this script (paths and bytes, in path order). A sweep's identity carries it, so rows
//! made by two builds are never mixed silently, while a rebuild of the same sources (on
//! any machine) gives the same id. FNV and not SHA-256: a build script's dependencies are
//! compiled once more for the host, and the id only has to tell source trees apart.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        match e.file_type() {
            Ok(t) if t.is_dir() => files(&p, out),
            Ok(t) if t.is_file() => out.push(p),
            _ => {}
        }
    }
}

struct Fnv128(u128);

impl Fnv128 {
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    fn new() -> Fnv128 {
        Fnv128(0x6c62272e07bb014262b821756295c58d)
    }
    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u128::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }
}

fn main() {
    let mut list = Vec::new();
    for d in ["src", "shaders"] {
        files(Path::new(d), &mut list);
        println!("cargo:rerun-if-changed={d}");
    }
    for f in ["Cargo.toml", "Cargo.lock", "build.rs"] {
        list.push(PathBuf::from(f));
        println!("cargo:rerun-if-changed={f}");
    }
    list.sort();
    let mut h = Fnv128::new();
    for p in &list {
        let bytes = std::fs::read(p).unwrap_or_default();
        h.update(p.to_string_lossy().as_bytes());
        h.update(&(bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    let id = (h.0 >> 64) as u64 ^ h.0 as u64;
    println!("cargo:rustc-env=ELEVIB_BUILD_ID={id:016x}");
}

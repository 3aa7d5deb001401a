//! The FMU library is shipped inside every .fmu: link it without the debug information the
//! workspace's release profile keeps for backtraces (270 MB of DWARF against 10 MB of code).
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--strip-debug");
}

//! Writes the memory map of the QEMU board for the target into OUT_DIR as `memory.x` (which
//! cortex-m-rt's link.x includes) and puts OUT_DIR on the linker's search path.
//!
//! Do not add a `memory.x` to the crate root: the linker would find it first and silently use
//! it for every target (a wrong map shows up as a lock-up in QEMU, not as a link error).
//!
//! - thumbv7em (Cortex-M4F on mps2-an386, M7 on mps2-an500): flash at 0x0000_0000, RAM at
//!   0x2000_0000.
//! - thumbv8m.main (Cortex-M33 on mps2-an505): flash at 0x1000_0000, RAM at 0x3800_0000.
//!
//! The boards have 4 MiB of each (2 MiB of RAM on the AN505); the map declares 1 MiB of RAM. The
//! controller and the tick's stack fit a typical microcontroller (docs/firmware.md); what needs
//! the room is the example's simulated plant, about 50 KB with its power-stage tables, which is
//! copied through several constructor frames while it is built (a board has no simulated plant).

use std::{env, fs, path::PathBuf};

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    let (flash, ram) = if target.starts_with("thumbv8m") {
        (0x1000_0000u32, 0x3800_0000u32)
    } else {
        (0x0000_0000, 0x2000_0000)
    };
    let map = format!(
        "MEMORY\n{{\n  FLASH : ORIGIN = {flash:#010x}, LENGTH = 4M\n  RAM : ORIGIN = {ram:#010x}, LENGTH = 1M\n}}\n"
    );
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), map).expect("OUT_DIR is writable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=build.rs");
}

//! Semihosting: output lines, the command line, and the exit code QEMU returns.

use core::fmt;

use cortex_m_semihosting::{debug, hprintln};

/// Prints one line on the host's standard output.
pub fn println(args: fmt::Arguments<'_>) {
    hprintln!("{}", args);
}

/// Prints `FAIL: …` and ends QEMU with exit code 1.
pub fn fail(args: fmt::Arguments<'_>) -> ! {
    hprintln!("FAIL: {}", args);
    loop {
        debug::exit(debug::EXIT_FAILURE);
    }
}

/// Ends QEMU with exit code 0.
pub fn exit_success() -> ! {
    loop {
        debug::exit(debug::EXIT_SUCCESS);
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    fail(format_args!("panic: {info}"))
}

/// The semihosting command line (QEMU: `-semihosting-config …,arg=WORD,arg=WORD`).
pub struct Cmdline {
    buf: [u8; 256],
    len: usize,
}

impl Cmdline {
    /// Asks the host; empty if it has none.
    pub fn read() -> Self {
        let mut buf = [0u8; 256];
        // SAFETY: SYS_GET_CMDLINE writes at most `len` bytes (NUL included) into `buf`.
        let rc = unsafe { cortex_m_semihosting::syscall!(GET_CMDLINE, buf.as_mut_ptr(), buf.len() - 1) };
        let len = if rc == 0 { buf.iter().position(|&b| b == 0).unwrap_or(0) } else { 0 };
        Self { buf, len }
    }

    fn words(&self) -> impl Iterator<Item = &str> {
        core::str::from_utf8(&self.buf[..self.len]).unwrap_or("").split_ascii_whitespace()
    }

    /// Whether `word` is on the command line.
    pub fn has(&self, word: &str) -> bool {
        self.words().any(|w| w == word)
    }

    /// The number after `key=`, if given.
    pub fn value(&self, key: &str) -> Option<u64> {
        self.words().filter_map(|w| w.strip_prefix(key)?.strip_prefix('=')).find_map(|v| v.parse().ok())
    }
}

//! Stack high-water mark by painting: every free word below the stack pointer is filled with a
//! pattern; the lowest word no longer holding it is the deepest the stack has been since.

use core::ptr::{addr_of, read_volatile, write_volatile};
use core::sync::atomic::{AtomicUsize, Ordering};

const PAINT: u32 = 0xDDAB_5EED;
/// Bytes left unpainted just below the stack pointer (the painting function's own spill room).
const MARGIN: usize = 64;

extern "C" {
    /// Top of the stack (cortex-m-rt's link.x: the end of RAM).
    static _stack_start: u32;
    /// Lowest address the stack may use (end of .bss/.uninit).
    static _stack_end: u32;
}

/// Deepest stack seen before the last repaint, bytes below `_stack_start`.
static DEEPEST: AtomicUsize = AtomicUsize::new(0);
/// Bytes painted by the first call.
static PAINTED: AtomicUsize = AtomicUsize::new(0);

fn top() -> usize {
    addr_of!(_stack_start) as usize
}

fn bottom() -> usize {
    addr_of!(_stack_end) as usize
}

/// Lowest address whose word no longer holds the paint.
fn lowest_touched() -> usize {
    let mut a = bottom();
    // SAFETY: [bottom, top) is RAM reserved for the stack; reading it is always valid.
    while a < top() && unsafe { read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    a
}

/// Paints the free stack below the current stack pointer (keeping the deepest mark seen so
/// far) and returns that stack pointer.
#[inline(never)]
pub fn paint_below_sp() -> usize {
    if painted() > 0 {
        DEEPEST.fetch_max(top() - lowest_touched(), Ordering::Relaxed);
    }
    let sp = cortex_m::register::msp::read() as usize;
    let end = (sp - MARGIN) & !3;
    let mut a = bottom();
    while a < end {
        // SAFETY: [bottom, sp − MARGIN) is unused stack: nothing lives there.
        unsafe { write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
    let _ = PAINTED.compare_exchange(0, end - bottom(), Ordering::Relaxed, Ordering::Relaxed);
    sp
}

/// Deepest stack use since the first paint, bytes below the top of RAM.
pub fn high_water() -> usize {
    DEEPEST.load(Ordering::Relaxed).max(top() - lowest_touched())
}

/// Deepest use below `sp` since it was painted, bytes.
pub fn used_below(sp: usize) -> usize {
    sp.saturating_sub(lowest_touched())
}

/// Bytes the first paint covered (the stack available to the program).
pub fn painted() -> usize {
    PAINTED.load(Ordering::Relaxed)
}

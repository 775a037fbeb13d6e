//! Whole-tick delays: a fixed-capacity ring buffer that returns what was pushed `delay` pushes
//! ago (constant work, no allocation).

/// Longest delay, in base ticks, of a sensor or actuator path.
pub const MAX_DELAY: u32 = 15;

/// Ring capacity: a power of two above [`MAX_DELAY`], so the index wraps with a mask.
const CAP: usize = 16;

/// A delay of `delay` pushes (0 = none) of `T`. Before `delay` pushes have been made it returns
/// the value it was filled with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayLine<T> {
    buf: [T; CAP],
    head: usize,
    delay: usize,
}

impl<T: Copy> DelayLine<T> {
    /// A line of `delay` ticks (at most [`MAX_DELAY`]; more is clamped, validated configurations
    /// never ask for it) filled with `fill`.
    pub fn new(delay: u32, fill: T) -> Self {
        Self { buf: [fill; CAP], head: 0, delay: delay.min(MAX_DELAY) as usize }
    }

    /// Every slot set to `fill` (what the line returns until it has been pushed through).
    pub fn fill(&mut self, fill: T) {
        self.buf = [fill; CAP];
        self.head = 0;
    }

    /// Stores `x` and returns the value pushed `delay` pushes ago (`x` itself for no delay).
    #[inline]
    pub fn push(&mut self, x: T) -> T {
        self.buf[self.head & (CAP - 1)] = x;
        let out = self.buf[(self.head + CAP - self.delay) & (CAP - 1)];
        self.head = (self.head + 1) & (CAP - 1);
        out
    }

    /// The delay, ticks.
    pub fn delay(&self) -> u32 {
        self.delay as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn returns_what_was_pushed_delay_pushes_ago() {
        for d in 0..=MAX_DELAY {
            let mut line = DelayLine::new(d, -1i64);
            for k in 0..100i64 {
                let want = if k < i64::from(d) { -1 } else { k - i64::from(d) };
                assert_eq!(line.push(k), want, "delay {d}, push {k}");
            }
            line.fill(-7);
            assert_eq!(line.push(0), if d == 0 { 0 } else { -7 });
        }
        assert_eq!(DelayLine::new(99, 0u8).delay(), MAX_DELAY);
    }
}

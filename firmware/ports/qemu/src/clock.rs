//! Instruction counts from SysTick. QEMU's DWT cycle counter reads 0, but with `-icount shift=0`
//! every instruction advances virtual time by 1 ns and SysTick (on the 25 MHz core clock) ticks
//! every 40 of them, deterministically. The ratio is measured, not assumed: [`Clock::calibrate`]
//! times a loop of known length.

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

const RELOAD: u32 = 0x00FF_FFFF;

/// SysTick running free, and the calibrated instructions per tick (in thousandths).
pub struct Clock {
    milli_instructions_per_tick: u64,
    /// What [`Clock::instructions`] counts around an empty call, in thousandths, on average over
    /// dithered starts.
    milli_overhead: u64,
}

/// Samples of the overhead's mean: every dither phase as often.
const OVERHEAD_SAMPLES: u32 = 20 * 50;

/// Exactly `2 * n` instructions (`subs`, `bne` per iteration), `n >= 1`.
#[inline(never)]
fn spin(n: u32) {
    // SAFETY: the loop only decrements a register the asm owns and branches on the result; it
    // touches no memory and no stack, so it cannot break any Rust invariant.
    unsafe {
        core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) n.max(1) => _, options(nomem, nostack));
    }
}

impl Clock {
    /// Starts SysTick on the core clock and calibrates it against [`spin`].
    pub fn calibrate(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_counter();
        let mut clock = Self { milli_instructions_per_tick: 1000, milli_overhead: 0 };
        // The difference of two loop lengths cancels the call and measurement overhead.
        let (short, long) = (100_000u32, 1_100_000u32);
        let t_short = clock.ticks(|| spin(short)).1;
        let t_long = clock.ticks(|| spin(long)).1;
        let instructions = 2 * u64::from(long - short);
        clock.milli_instructions_per_tick = instructions * 1000 / u64::from(t_long - t_short).max(1);
        let mut total = 0;
        for sample in 0..OVERHEAD_SAMPLES {
            clock.dither(sample);
            total += clock.instructions(|| core::hint::black_box(())).1;
        }
        clock.milli_overhead = total * 1000 / u64::from(OVERHEAD_SAMPLES);
        clock
    }

    /// Spins 2 to 40 instructions, by `sample`: a count taken just after starts at another phase of
    /// the 40-instruction tick for each of 20 samples in a row, so that the mean of many counts of a
    /// short call is its length to within an instruction, not to within a tick.
    pub fn dither(&self, sample: u32) {
        spin(1 + sample % 20);
    }

    /// `total` instructions counted over `samples` dithered calls, less the counting's own
    /// instructions: the mean of the calls alone, in thousandths.
    pub fn mean_milli(&self, total: u64, samples: u64) -> u64 {
        (total * 1000 / samples.max(1)).saturating_sub(self.milli_overhead)
    }

    /// Calibrated instructions per SysTick tick, in thousandths.
    pub fn milli_instructions_per_tick(&self) -> u64 {
        self.milli_instructions_per_tick
    }

    /// What a count costs itself, in thousandths of an instruction.
    pub fn milli_overhead(&self) -> u64 {
        self.milli_overhead
    }

    /// The result of `f` and the SysTick ticks it took (at most 2^24 - 1).
    pub fn ticks<R>(&self, f: impl FnOnce() -> R) -> (R, u32) {
        let start = SYST::get_current();
        let r = f();
        let end = SYST::get_current();
        (r, start.wrapping_sub(end) & RELOAD)
    }

    /// The result of `f` and the instructions it took, to within one tick.
    pub fn instructions<R>(&self, f: impl FnOnce() -> R) -> (R, u64) {
        let (r, ticks) = self.ticks(f);
        (r, u64::from(ticks) * self.milli_instructions_per_tick / 1000)
    }
}

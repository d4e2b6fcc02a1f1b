//! The Cortex-M4 multiply-accumulate kernel: the whole matrix-vector product in one assembly loop,
//! `LDRD` two weight pairs and two activation pairs, `SMLALD` two MACs at a time into a 64-bit
//! accumulator (a register pair), sixteen MACs per inner iteration and one block of eight after it
//! where the row length asks. The result is the exact integer sum, as from the portable kernel, so the golden
//! vectors come out the same (checked by `main`).

use snake_policy::{Kernel, Portable, ROW_ALIGN};

/// The DSP-extension kernel.
pub struct Dsp;

/// The product for `rows` accumulators at `o`; each row reads from `w` on and from `x` to `xe`, the
/// end of its whole 16-value blocks, then runs the extra `tail` lines. Operands as in [`Dsp`]'s
/// safety comment.
macro_rules! rows {
    ($w:expr, $x:expr, $xe:expr, $o:expr, $oe:expr $(, $tail:literal)*) => {
        core::arch::asm!(
            "2:",
            "ldrd {lo}, {hi}, [{o}]",
            "mov {xc}, {xb}",
            "3:",
            "ldrd {a}, {b}, [{w}], #8",
            "ldrd {c}, {d}, [{xc}], #8",
            "smlald {lo}, {hi}, {a}, {c}",
            "smlald {lo}, {hi}, {b}, {d}",
            "ldrd {a}, {b}, [{w}], #8",
            "ldrd {c}, {d}, [{xc}], #8",
            "smlald {lo}, {hi}, {a}, {c}",
            "smlald {lo}, {hi}, {b}, {d}",
            "ldrd {a}, {b}, [{w}], #8",
            "ldrd {c}, {d}, [{xc}], #8",
            "smlald {lo}, {hi}, {a}, {c}",
            "smlald {lo}, {hi}, {b}, {d}",
            "ldrd {a}, {b}, [{w}], #8",
            "ldrd {c}, {d}, [{xc}], #8",
            "smlald {lo}, {hi}, {a}, {c}",
            "smlald {lo}, {hi}, {b}, {d}",
            "cmp {xc}, {xe}",
            "bne 3b",
            $($tail,)*
            "strd {lo}, {hi}, [{o}], #8",
            "cmp {o}, {oe}",
            "bne 2b",
            w = inout(reg) $w => _,
            xb = in(reg) $x,
            xe = in(reg) $xe,
            o = inout(reg) $o => _,
            oe = in(reg) $oe,
            xc = out(reg) _,
            lo = out(reg) _,
            hi = out(reg) _,
            a = out(reg) _,
            b = out(reg) _,
            c = out(reg) _,
            d = out(reg) _,
            options(nostack),
        )
    };
}

impl Kernel for Dsp {
    fn accumulate(&self, w: &[i16], stride: usize, x: &[i16], acc: &mut [i64]) {
        let rows = acc.len();
        let blocks = stride / 16;
        // The pair loads want aligned words, and LDRD/STRD of the accumulators aligned ones too; the
        // policy keeps rows aligned when the store is.
        let aligned = (w.as_ptr() as usize | x.as_ptr() as usize | acc.as_ptr() as usize).is_multiple_of(4);
        if rows == 0
            || blocks == 0
            || !stride.is_multiple_of(ROW_ALIGN)
            || x.len() < stride
            || w.len() < rows * stride
            || !aligned
        {
            return Portable.accumulate(w, stride, x, acc);
        }
        let x_blocks_end = x.as_ptr().wrapping_add(16 * blocks);
        let o = acc.as_mut_ptr_range();
        // SAFETY: the outer loop visits each of the `rows` accumulators once (`acc` is exclusively
        // borrowed); for each, the inner loop reads the first `16 * blocks` i16 of `x` and the tail
        // the next 8 when `stride` has them (`16 * blocks + 8 == stride <= x.len()`, checked), and
        // the same number of `w`'s next values (`w.len() >= rows * stride`, checked), from 4-byte
        // aligned addresses (checked above; every step is a multiple of 8 bytes). It writes only the
        // registers declared, and uses no stack.
        unsafe {
            if stride.is_multiple_of(16) {
                rows!(w.as_ptr(), x.as_ptr(), x_blocks_end, o.start, o.end);
            } else {
                rows!(
                    w.as_ptr(),
                    x.as_ptr(),
                    x_blocks_end,
                    o.start,
                    o.end,
                    "ldrd {a}, {b}, [{w}], #8",
                    "ldrd {c}, {d}, [{xc}], #8",
                    "smlald {lo}, {hi}, {a}, {c}",
                    "smlald {lo}, {hi}, {b}, {d}",
                    "ldrd {a}, {b}, [{w}], #8",
                    "ldrd {c}, {d}, [{xc}], #8",
                    "smlald {lo}, {hi}, {a}, {c}",
                    "smlald {lo}, {hi}, {b}, {d}"
                );
            }
        }
    }
}

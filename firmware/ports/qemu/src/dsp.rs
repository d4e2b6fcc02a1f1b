//! The Cortex-M4 multiply-accumulate kernel: `LDM` four weight pairs, `LDRD` the activation pairs,
//! `SMLAD` two MACs at a time, sixteen MACs per loop iteration and a pair loop for the rest, as
//! CMSIS-NN's int16 kernels do. The result is the exact integer sum, as from the portable kernel,
//! so the golden vectors come out the same (checked by `main`).

use snake_policy::{Kernel, Portable};

/// Values per iteration of the main loop: two loads of four words of weights.
const BLOCK: usize = 16;

/// The DSP-extension kernel.
pub struct Dsp;

impl Kernel for Dsp {
    fn dot(&self, acc: i32, w: &[i16], x: &[i16]) -> i32 {
        let n = w.len().min(x.len());
        // LDM and LDRD fault on unaligned addresses; the policy keeps rows aligned when the store is.
        if !(w.as_ptr() as usize | x.as_ptr() as usize).is_multiple_of(4) {
            return Portable.dot(acc, w, x);
        }
        let (blocks, pairs) = (n / BLOCK, n % BLOCK / 2);
        let mut acc = acc;
        // SAFETY: the loops read `2 * (blocks * BLOCK / 2 + pairs) <= n` i16 from each of `w` and `x`,
        // within both slices, the block loop from 4-byte aligned addresses (checked above, and each
        // iteration advances by 32 bytes), and write only the registers declared here; no stack.
        unsafe {
            core::arch::asm!(
                "cmp {n}, #0",
                "beq 3f",
                "2:",
                "ldm {w}!, {{r2, r3, r4, r5}}",
                "ldrd {e}, {f}, [{x}], #8",
                "smlad {acc}, r2, {e}, {acc}",
                "smlad {acc}, r3, {f}, {acc}",
                "ldrd {e}, {f}, [{x}], #8",
                "smlad {acc}, r4, {e}, {acc}",
                "smlad {acc}, r5, {f}, {acc}",
                "ldm {w}!, {{r2, r3, r4, r5}}",
                "ldrd {e}, {f}, [{x}], #8",
                "smlad {acc}, r2, {e}, {acc}",
                "smlad {acc}, r3, {f}, {acc}",
                "ldrd {e}, {f}, [{x}], #8",
                "smlad {acc}, r4, {e}, {acc}",
                "smlad {acc}, r5, {f}, {acc}",
                "subs {n}, {n}, #1",
                "bne 2b",
                "3:",
                "cmp {p}, #0",
                "beq 5f",
                "4:",
                "ldr {e}, [{w}], #4",
                "ldr {f}, [{x}], #4",
                "smlad {acc}, {e}, {f}, {acc}",
                "subs {p}, {p}, #1",
                "bne 4b",
                "5:",
                w = inout(reg) w.as_ptr() => _,
                x = inout(reg) x.as_ptr() => _,
                n = inout(reg) blocks => _,
                p = inout(reg) pairs => _,
                acc = inout(reg) acc,
                e = out(reg) _,
                f = out(reg) _,
                out("r2") _,
                out("r3") _,
                out("r4") _,
                out("r5") _,
                options(readonly, nostack),
            );
        }
        // An odd last value, which the policy's even strides never leave.
        let done = n - n % 2;
        Portable.dot(acc, w.get(done..n).unwrap_or(&[]), x.get(done..n).unwrap_or(&[]))
    }
}

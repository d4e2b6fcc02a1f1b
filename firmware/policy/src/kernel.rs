//! The multiply-accumulate kernel, the one place where a port may bring its own code: the portable
//! one here, or an MCU port's assembly (`firmware/ports/qemu` has `SMLAD` with `LDM`, as CMSIS-NN's
//! kernels do). Integer sums are exact, so every correct kernel gives the same bits; the golden
//! vectors check that on each target.

/// `acc + sum(w[i] * x[i])`.
pub trait Kernel {
    /// The exact sum over `w` and `x`, which have the same even length; the caller guarantees
    /// (through `BIAS_LIMIT` and the width bounds) that it fits an i32. Rows and activations start
    /// 4-byte aligned when the weight store does.
    fn dot(&self, acc: i32, w: &[i16], x: &[i16]) -> i32;
}

/// The kernel in plain Rust, for every target. On a Cortex-M4 LLVM turns its pairs into `SMLAD`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Portable;

impl Kernel for Portable {
    fn dot(&self, acc: i32, w: &[i16], x: &[i16]) -> i32 {
        // Wrapping only to keep overflow checks out of the loop: the caller rules overflow out.
        let mac = |acc: i32, w: i16, x: i16| acc.wrapping_add(i32::from(w) * i32::from(x));
        let (w_pairs, w_last) = w.as_chunks::<2>();
        let (x_pairs, x_last) = x.as_chunks::<2>();
        let acc = w_pairs
            .iter()
            .zip(x_pairs)
            .fold(acc, |acc, (&[w0, w1], &[x0, x1])| mac(mac(acc, w0, x0), w1, x1));
        w_last.iter().zip(x_last).fold(acc, |acc, (&w, &x)| mac(acc, w, x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn portable_is_the_exact_sum(pairs in proptest::collection::vec((-128i16..128, any::<i16>()), 0..96), acc in -(1i32 << 30)..(1 << 30)) {
            let (w, x): (Vec<i16>, Vec<i16>) = pairs.into_iter().unzip();
            let exact = i64::from(acc) + w.iter().zip(&x).map(|(&w, &x)| i64::from(w) * i64::from(x)).sum::<i64>();
            prop_assert_eq!(i64::from(Portable.dot(acc, &w, &x)), exact);
        }
    }
}

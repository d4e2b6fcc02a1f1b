//! The multiply-accumulate kernel, the one place where a port may bring its own code: the portable
//! one here, or an MCU port's assembly (`firmware/ports/qemu` has one with `SMLALD`, the 64-bit
//! accumulating dual multiply). Integer sums are exact, so every correct kernel gives the same bits; the golden
//! vectors check that on each target.

/// Row lengths are multiples of this many values (16 bytes), so a kernel can take 8 at a time.
pub const ROW_ALIGN: usize = 8;

/// Matrix-vector multiply-accumulate.
pub trait Kernel {
    /// `acc[j] += sum(w[j * stride + i] * x[i] for i < stride)` for every `j < acc.len()`. The caller
    /// guarantees: `stride` is a non-zero multiple of [`ROW_ALIGN`], `w` holds `acc.len()` rows of it,
    /// `x` at least `stride` values, and (through `BIAS_LIMIT` and the width bounds) every sum stays
    /// below 2^47. `w` and `x` start 4-byte aligned when the weight store does.
    fn accumulate(&self, w: &[i16], stride: usize, x: &[i16], acc: &mut [i64]);
}

/// The kernel in plain Rust, for every target.
#[derive(Clone, Copy, Debug, Default)]
pub struct Portable;

impl Portable {
    /// `acc + sum(w[i] * x[i])` over the shorter of the two.
    fn dot(acc: i64, w: &[i16], x: &[i16]) -> i64 {
        // Wrapping only to keep overflow checks out of the loop: the caller rules overflow out.
        let mac = |acc: i64, w: i16, x: i16| acc.wrapping_add(i64::from(i32::from(w) * i32::from(x)));
        let (w_pairs, w_last) = w.as_chunks::<2>();
        let (x_pairs, x_last) = x.as_chunks::<2>();
        let acc = w_pairs
            .iter()
            .zip(x_pairs)
            .fold(acc, |acc, (&[w0, w1], &[x0, x1])| mac(mac(acc, w0, x0), w1, x1));
        w_last.iter().zip(x_last).fold(acc, |acc, (&w, &x)| mac(acc, w, x))
    }
}

impl Kernel for Portable {
    fn accumulate(&self, w: &[i16], stride: usize, x: &[i16], acc: &mut [i64]) {
        let x = x.get(..stride).unwrap_or(x);
        for (a, row) in acc.iter_mut().zip(w.chunks_exact(stride.max(1))) {
            *a = Self::dot(*a, row, x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn portable_is_the_exact_sum(
            rows in 1usize..5,
            blocks in 1usize..5,
            values in proptest::collection::vec((any::<i16>(), any::<i16>()), 4 * 5 * ROW_ALIGN),
            bias in -crate::BIAS_LIMIT..=crate::BIAS_LIMIT,
        ) {
            let stride = blocks * ROW_ALIGN;
            let w: Vec<i16> = values.iter().take(rows * stride).map(|v| v.0).collect();
            let x: Vec<i16> = values.iter().take(stride).map(|v| v.1).collect();
            let mut acc = vec![bias; rows];
            Portable.accumulate(&w, stride, &x, &mut acc);
            for (j, a) in acc.iter().enumerate() {
                let row = &w[j * stride..(j + 1) * stride];
                let exact = bias + row.iter().zip(&x).map(|(&w, &x)| i64::from(w) * i64::from(x)).sum::<i64>();
                prop_assert_eq!(*a, exact);
            }
        }
    }
}

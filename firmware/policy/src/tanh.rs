//! tanh on integers: a table of tanh at steps of 1/32 over [0, 8], linearly interpolated, odd
//! symmetric. Integer arithmetic only, so every target gives the same bits.

use crate::{Q3_12, Q15};

/// Fractional bits of the input: the output layer's pre-activation is Q3.12 (range [-8, 8)).
pub const INPUT_FRAC_BITS: u32 = Q3_12::FRAC_NBITS;
/// Fractional bits of the output (Q15, range (-1, 1)).
pub const OUTPUT_FRAC_BITS: u32 = Q15::FRAC_NBITS;

/// Input bits below a table step (a step is 2^-5).
const STEP_BITS: u32 = INPUT_FRAC_BITS - 5;

/// `round(tanh(i / 32) * 2^15)` for i in 0..=256, capped at `i16::MAX` (checked by a test).
#[rustfmt::skip]
const TABLE: [i16; 257] = [
    0, 1024, 2045, 3063, 4075, 5079, 6073, 7056, 8025, 8980, 9919, 10840,
    11743, 12625, 13486, 14326, 15143, 15936, 16706, 17452, 18173, 18870, 19542, 20189,
    20813, 21411, 21986, 22538, 23066, 23571, 24054, 24516, 24956, 25376, 25776, 26157,
    26519, 26864, 27191, 27502, 27797, 28076, 28341, 28592, 28830, 29055, 29268, 29470,
    29660, 29840, 30010, 30170, 30322, 30465, 30600, 30727, 30847, 30960, 31067, 31167,
    31262, 31351, 31435, 31515, 31589, 31659, 31726, 31788, 31846, 31901, 31953, 32002,
    32048, 32091, 32132, 32170, 32206, 32240, 32271, 32301, 32329, 32356, 32381, 32404,
    32426, 32447, 32466, 32484, 32501, 32517, 32532, 32547, 32560, 32573, 32584, 32596,
    32606, 32616, 32625, 32634, 32642, 32649, 32657, 32663, 32670, 32676, 32681, 32686,
    32691, 32696, 32700, 32704, 32708, 32712, 32715, 32718, 32721, 32724, 32727, 32729,
    32732, 32734, 32736, 32738, 32740, 32741, 32743, 32745, 32746, 32747, 32749, 32750,
    32751, 32752, 32753, 32754, 32755, 32755, 32756, 32757, 32758, 32758, 32759, 32759,
    32760, 32760, 32761, 32761, 32762, 32762, 32762, 32763, 32763, 32763, 32764, 32764,
    32764, 32764, 32765, 32765, 32765, 32765, 32765, 32766, 32766, 32766, 32766, 32766,
    32766, 32766, 32766, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767, 32767,
    32767, 32767, 32767, 32767, 32767,];

/// tanh of a Q3.12 value, in Q15. Largest error against the exact value: 4 units of 2^-15 (test).
pub fn tanh(x: Q3_12) -> Q15 {
    let x = x.to_bits();
    let magnitude = u32::from(x.unsigned_abs());
    let i = (magnitude >> STEP_BITS) as usize;
    let frac = (magnitude & ((1 << STEP_BITS) - 1)) as i32;
    let at = |k: usize| i32::from(TABLE.get(k).copied().unwrap_or(i16::MAX));
    let (lo, hi) = (at(i), at(i + 1));
    let y = lo + (((hi - lo) * frac + (1 << (STEP_BITS - 1))) >> STEP_BITS);
    // |y| <= i16::MAX: it lies between two table entries.
    let y = y as i16;
    Q15::from_bits(if x < 0 { -y } else { y })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(x: i16) -> i16 {
        tanh(Q3_12::from_bits(x)).to_bits()
    }

    #[test]
    fn table_is_tanh() {
        for (i, &t) in TABLE.iter().enumerate() {
            let exact = ((i as f64 / 32.0).tanh() * 32768.0).round().min(32767.0);
            assert_eq!(f64::from(t), exact, "entry {i}");
        }
    }

    #[test]
    fn every_input_within_four_units() {
        let mut worst = 0.0f64;
        for x in i16::MIN..=i16::MAX {
            let exact = (f64::from(x) / 4096.0).tanh() * 32768.0;
            worst = worst.max((f64::from(q(x)) - exact).abs());
        }
        assert!(worst <= 4.0, "worst error {worst} units");
    }

    #[test]
    fn odd_and_monotonic() {
        let mut last = q(i16::MIN + 1);
        for x in (i16::MIN + 1)..=i16::MAX {
            let y = q(x);
            assert_eq!(y, -q(-x));
            assert!(y >= last);
            last = y;
        }
        assert_eq!(q(i16::MIN), -i16::MAX);
    }
}

//! The modular policy's observation: one row of features per yaw joint, and a few values of the whole
//! body, so that one network with weights shared across joints drives a snake of any length.
//!
//! Joint `j`'s network reads the rows of joints `j - REACH ..= j + REACH` (rows past either end of
//! the body are zeros, their presence flag 0) followed by the body's values ([`window`]). A joint
//! so sees its own state, its neighbours' (through which a travelling wave passes), where along the
//! body it sits and how the body moves in the commanded frame, but never N: the same weights run on
//! 5 modules and on 13.
//!
//! Each row holds, in order, [`ROW`] values, every one in [-1, 1]:
//! 1. presence: 1 for a joint of the robot, 0 for padding;
//! 2. place along the body: -1 at the head end, +1 at the tail end ((2j + 1) / (N - 1) - 1);
//! 3. the joint's angle, 4. speed, 5. previous torque (the flat observation's, [`crate::obs`]);
//! 6. to 8. `v_x`, `v_y` and `p_y` where the joint is: the mean of its two modules';
//! 9. in the fault-aware observation ([`Window::FAULTS`], [`Window::CLOCK`]) only, the joint's fault
//!    flag: 1 for a joint the brain no longer drives (a latched fault, or a lost node's), else 0;
//! 10. and 11. with the clock ([`Window::CLOCK`]) only, the sine and cosine of the joint's phase of a
//!     travelling wave at [`CLOCK_TICKS`] control periods a cycle, each joint [`CLOCK_LAG_TICKS`]
//!     behind the one ahead of it: a rhythm that does not need the body to keep it.
//!
//! Then [`BODY`] values: the mean `v_x`, `v_y` and `p_y` of all modules.
//!
//! Both are computed from the flat observation of [`crate::Layout`], so the brain builds them from
//! the Q15 observation it already has and the trainer from its float one, with one definition
//! ([`Sample`]); the two agree to within a unit of 2^-15 (test).

use serde::{Deserialize, Serialize};

use crate::obs::{Layout, MAX_ACTIONS};

/// Values per joint row.
pub const ROW: usize = 8;
/// Values of the whole body, after the rows.
pub const BODY: usize = 3;
/// Rows on each side of a joint that its network reads.
pub const REACH: usize = 2;
/// Values per joint row of the fault-aware observation: [`ROW`] and the fault flag.
pub const FAULT_ROW: usize = ROW + 1;
/// Values per joint row with the clock: [`FAULT_ROW`] and the phase's sine and cosine.
pub const CLOCK_ROW: usize = FAULT_ROW + 2;
/// The longest modular observation: a row with the clock per joint of the longest snake, and the
/// body's values.
pub const MAX_MODULAR: usize = MAX_ACTIONS * CLOCK_ROW + BODY;

/// The clock's cycle in control periods: 2 s at 50 Hz (0.5 Hz, where the serpenoid crawled
/// fastest with a joint stuck at 17 deg, docs/EXPERIMENTS.md experiment 12).
pub const CLOCK_TICKS: u32 = 100;
/// How far each joint's phase lags the one ahead of it, control periods (43.2 deg).
pub const CLOCK_LAG_TICKS: u32 = 12;

/// `sin(2 pi k / CLOCK_TICKS)` in Q15 (32767 for 1), so that the brain's integers and the trainer's
/// floats read the same clock.
const SINE: [i16; CLOCK_TICKS as usize] = [
    0, 2057, 4107, 6140, 8149, 10126, 12062, 13952, 15786, 17557, 19260, 20886, 22431, 23886, 25247, 26509,
    27666, 28714, 29648, 30466, 31163, 31738, 32187, 32509, 32702, 32767, 32702, 32509, 32187, 31738, 31163,
    30466, 29648, 28714, 27666, 26509, 25247, 23886, 22431, 20886, 19260, 17557, 15786, 13952, 12062, 10126,
    8149, 6140, 4107, 2057, 0, -2057, -4107, -6140, -8149, -10126, -12062, -13952, -15786, -17557, -19260,
    -20886, -22431, -23886, -25247, -26509, -27666, -28714, -29648, -30466, -31163, -31738, -32187, -32509,
    -32702, -32767, -32702, -32509, -32187, -31738, -31163, -30466, -29648, -28714, -27666, -26509, -25247,
    -23886, -22431, -20886, -19260, -17557, -15786, -13952, -12062, -10126, -8149, -6140, -4107, -2057,
];

/// What the modular observation reads besides the flat observation: which joints are flagged and
/// the clock's tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Context {
    /// The joints the brain no longer drives.
    pub flagged: Flagged,
    /// Control periods counted since any start (the phase origin is arbitrary).
    pub tick: u32,
}

impl Context {
    /// No joint flagged, at tick 0.
    pub const NONE: Self = Self { flagged: Flagged::NONE, tick: 0 };

    /// The joints `flagged`, at tick 0.
    pub const fn flagged(flagged: Flagged) -> Self {
        Self { flagged, tick: 0 }
    }

    /// Joint `j`'s clock, sine and cosine in Q15.
    pub fn clock(self, j: usize) -> [i16; 2] {
        let lag = (j as u32 % CLOCK_TICKS) * CLOCK_LAG_TICKS % CLOCK_TICKS;
        let phase = (self.tick % CLOCK_TICKS + CLOCK_TICKS - lag) % CLOCK_TICKS;
        let at = |k: u32| SINE.get(k as usize % SINE.len()).copied().unwrap_or(0);
        [at(phase), at(phase + CLOCK_TICKS / 4)]
    }
}

/// The yaw joints the brain no longer drives, bit `j` for joint `j` (module `j + 1`): what the
/// fault-aware observation flags.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Flagged(pub u16);

impl Flagged {
    /// None flagged.
    pub const NONE: Self = Self(0);

    /// Whether joint `j` is flagged.
    pub const fn contains(self, j: usize) -> bool {
        j < 16 && self.0 >> j & 1 == 1
    }

    /// `self` with joint `j` flagged (past the 16th, unchanged).
    pub const fn with(self, j: usize) -> Self {
        if j < 16 { Self(self.0 | 1 << j) } else { self }
    }
}

impl FromIterator<usize> for Flagged {
    fn from_iter<I: IntoIterator<Item = usize>>(joints: I) -> Self {
        joints.into_iter().fold(Self::NONE, Self::with)
    }
}

/// The shape of a modular observation as a network reads it: rows of `row` values, then `body`
/// values; each joint's input is the rows within `reach` of its own, then the body's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Window {
    /// Values per row; the first is the row's presence (1 or 0).
    pub row: usize,
    /// Rows on each side.
    pub reach: usize,
    /// Values after the rows, read by every joint.
    pub body: usize,
}

impl Window {
    /// This crate's observation.
    pub const SNAKE: Self = Self { row: ROW, reach: REACH, body: BODY };
    /// This crate's observation with each joint's fault flag.
    pub const FAULTS: Self = Self { row: FAULT_ROW, reach: REACH, body: BODY };
    /// This crate's observation with each joint's fault flag and clock.
    pub const CLOCK: Self = Self { row: CLOCK_ROW, reach: REACH, body: BODY };
    /// The windows a shared policy can read.
    pub const SHARED: [Self; 3] = [Self::SNAKE, Self::FAULTS, Self::CLOCK];

    /// The shared window a network of `inputs` inputs reads, if any does: a blob tells its window
    /// by its first layer's width alone.
    pub fn for_inputs(inputs: usize) -> Option<Self> {
        Self::SHARED.into_iter().find(|w| w.inputs() == inputs)
    }

    /// One joint's inputs: `2 reach + 1` rows and the body's values.
    pub const fn inputs(self) -> usize {
        (2 * self.reach + 1) * self.row + self.body
    }

    /// The rows of an observation of `len` values, if it has whole rows after the body's.
    pub const fn rows(self, len: usize) -> Option<usize> {
        match len.checked_sub(self.body) {
            Some(rows) if self.row > 0 && rows % self.row == 0 => Some(rows / self.row),
            _ => None,
        }
    }

    /// Whether row `row` of `observation` is a joint (its presence is set), not padding.
    pub fn present<T: Sample>(self, observation: &[T], row: usize) -> bool {
        observation.get(row * self.row).is_some_and(|p| *p != T::default())
    }

    /// Writes joint `joint`'s inputs from `observation` (rows then body values) into `out`, which
    /// must hold [`Window::inputs`] values: rows outside the observation are zeros.
    #[inline]
    pub fn gather<T: Sample>(self, observation: &[T], joint: usize, out: &mut [T]) {
        let rows = self.rows(observation.len()).unwrap_or(0);
        let body = observation.get(rows * self.row..).unwrap_or(&[]);
        let (window, tail) = out.split_at_mut(((2 * self.reach + 1) * self.row).min(out.len()));
        for (k, chunk) in window.chunks_exact_mut(self.row.max(1)).enumerate() {
            let source = (joint + k).checked_sub(self.reach).filter(|&r| r < rows);
            match source.and_then(|r| observation.get(r * self.row..(r + 1) * self.row)) {
                Some(values) => chunk.copy_from_slice(values),
                None => chunk.fill(T::default()),
            }
        }
        tail.iter_mut().zip(body).for_each(|(o, b)| *o = *b);
    }
}

/// A value of an observation: the trainer's f32 or the brain's Q15 (1.0 = 32768, clamped to
/// ±32767). The modular observation takes means and fractions of them.
pub trait Sample: Copy + Default + PartialEq {
    /// The value 1 (Q15: 32767).
    const ONE: Self;
    /// `(a + b) / 2`.
    fn mid(a: Self, b: Self) -> Self;
    /// The mean of `values` (0 for none).
    fn mean(values: &[Self]) -> Self;
    /// `num / den` for `|num| <= den`, `den > 0`.
    fn fraction(num: i32, den: i32) -> Self;
    /// A Q15 value (1.0 = 32768).
    fn q15(value: i16) -> Self;
}

impl Sample for f32 {
    const ONE: Self = 1.0;

    fn mid(a: Self, b: Self) -> Self {
        0.5 * (a + b)
    }

    fn mean(values: &[Self]) -> Self {
        if values.is_empty() { 0.0 } else { values.iter().sum::<f32>() / values.len() as f32 }
    }

    fn fraction(num: i32, den: i32) -> Self {
        num as f32 / den as f32
    }

    fn q15(value: i16) -> Self {
        f32::from(value) / 32768.0
    }
}

impl Sample for i16 {
    const ONE: Self = i16::MAX;

    fn mid(a: Self, b: Self) -> Self {
        rounded(i32::from(a) + i32::from(b), 2)
    }

    fn mean(values: &[Self]) -> Self {
        rounded(values.iter().map(|&v| i32::from(v)).sum(), values.len().max(1) as i32)
    }

    fn fraction(num: i32, den: i32) -> Self {
        rounded(num << 15, den)
    }

    fn q15(value: i16) -> Self {
        value
    }
}

/// `num / den`, rounded half away from zero and clamped to ±32767, as the flat observation rounds.
fn rounded(num: i32, den: i32) -> i16 {
    let half = if num < 0 { -den / 2 } else { den / 2 };
    ((num + half) / den.max(1)).clamp(-i32::from(i16::MAX), i32::from(i16::MAX)) as i16
}

/// A modular observation: up to [`MAX_ACTIONS`] rows and the body's values.
pub type Modular<T> = heapless::Vec<T, MAX_MODULAR>;

/// The modular observation of `layout`'s robot from its flat observation (6N-3 values in layout
/// order), padded with absent rows to `rows` rows (at least the N-1 joints; more than
/// [`MAX_ACTIONS`] are not padded), with rows of `window`'s width: [`Window::FAULTS`] appends
/// each joint's flag from `context`, [`Window::CLOCK`] the flag and the joint's clock,
/// [`Window::SNAKE`] neither. A flat observation of another length, or a window of none of these
/// widths, gives `None`.
#[inline]
pub fn observe<T: Sample>(
    window: Window,
    layout: Layout,
    flat: &[T],
    context: Context,
    rows: usize,
) -> Option<Modular<T>> {
    if flat.len() != layout.observation_len() || !Window::SHARED.contains(&window) {
        return None;
    }
    let (n, joints) = (usize::from(layout.modules()), layout.action_len());
    let signal = |k: usize| flat.get(k * n..(k + 1) * n).unwrap_or(&[]);
    let joint = |k: usize, j: usize| flat.get(3 * n + k * joints + j).copied().unwrap_or_default();
    let mut out = Modular::new();
    for j in 0..rows.max(joints).min(MAX_ACTIONS) {
        if j < joints {
            let place = T::fraction(2 * j as i32 + 1 - joints as i32, joints as i32);
            let at = |k: usize| {
                let s = signal(k);
                T::mid(s.get(j).copied().unwrap_or_default(), s.get(j + 1).copied().unwrap_or_default())
            };
            let flag = if context.flagged.contains(j) { T::ONE } else { T::default() };
            let [sin, cos] = if window == Window::CLOCK { context.clock(j) } else { [0; 2] };
            let row = [
                T::ONE,
                place,
                joint(0, j),
                joint(1, j),
                joint(2, j),
                at(0),
                at(1),
                at(2),
                flag,
                T::q15(sin),
                T::q15(cos),
            ];
            out.extend_from_slice(row.get(..window.row)?).ok()?;
        } else {
            out.extend_from_slice([T::default(); CLOCK_ROW].get(..window.row)?).ok()?;
        }
    }
    for k in 0..BODY {
        out.push(T::mean(signal(k))).ok()?;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Signal;

    fn layout(n: u8) -> Layout {
        Layout::new(n).unwrap()
    }

    /// A flat observation whose every value tells its signal and index.
    fn flat(n: u8) -> Vec<f32> {
        layout(n)
            .entries()
            .map(|(s, i)| {
                (Signal::ORDER.iter().position(|&o| o == s).unwrap() as f32 + 1.0) * 0.1 + i as f32 * 0.01
            })
            .collect()
    }

    #[test]
    fn rows_hold_each_joints_own_values_and_its_modules_means() {
        let obs = observe(Window::SNAKE, layout(5), &flat(5), Context::NONE, 6).unwrap();
        assert_eq!(obs.len(), 6 * ROW + BODY);
        let row = |j: usize| &obs[j * ROW..(j + 1) * ROW];
        // Joint 1 sits between modules 1 and 2 of 5; the place runs -0.75, -0.25, 0.25, 0.75.
        let expected = [1.0, -0.25, 0.41, 0.51, 0.61, 0.115, 0.215, 0.315];
        row(1).iter().zip(expected).for_each(|(a, b)| assert!((a - b).abs() < 1e-6, "{:?}", row(1)));
        assert!((row(3)[1] - 0.75).abs() < 1e-6);
        assert!(row(4).iter().chain(row(5)).all(|&v| v == 0.0), "padding");
        let body = &obs[6 * ROW..];
        [0.12, 0.22, 0.32].iter().zip(body).for_each(|(a, b)| assert!((a - b).abs() < 1e-6, "{body:?}"));
        assert_eq!(observe(Window::SNAKE, layout(5), &flat(6), Context::NONE, 6), None);
    }

    #[test]
    fn a_window_past_the_ends_reads_absent_rows() {
        let w = Window::SNAKE;
        let obs = observe(Window::SNAKE, layout(4), &flat(4), Context::NONE, 3).unwrap();
        assert_eq!(w.rows(obs.len()), Some(3));
        let mut input = [9.0f32; Window::SNAKE.inputs()];
        w.gather(&obs, 0, &mut input);
        assert!(input[..2 * ROW].iter().all(|&v| v == 0.0));
        assert_eq!(&input[2 * ROW..5 * ROW], &obs[..3 * ROW]);
        assert_eq!(&input[5 * ROW..], &obs[3 * ROW..]);
        w.gather(&obs, 2, &mut input);
        assert_eq!(&input[..3 * ROW], &obs[..3 * ROW]);
        assert!(input[3 * ROW..5 * ROW].iter().all(|&v| v == 0.0));
        assert!(
            w.present(&obs, 2)
                && !w.present(&observe(Window::SNAKE, layout(4), &flat(4), Context::NONE, 5).unwrap(), 3)
        );
        assert_eq!(w.rows(obs.len() + 1), None);
    }

    #[test]
    fn the_brains_integers_see_the_trainers_floats() {
        let context = Context { flagged: Flagged(0b101), tick: 37 };
        for (n, w) in [(4u8, Window::SNAKE), (7, Window::FAULTS), (13, Window::CLOCK)] {
            let float = flat(n);
            let q15: Vec<i16> = float.iter().map(|&x| (x * 32768.0).round() as i16).collect();
            let (a, b) = (
                observe(w, layout(n), &float, context, 0).unwrap(),
                observe(w, layout(n), &q15, context, 0).unwrap(),
            );
            for (x, q) in a.iter().zip(&b) {
                assert!((f64::from(*x) * 32768.0 - f64::from(*q)).abs() <= 1.5, "{n}: {x} {q}");
            }
        }
    }

    #[test]
    fn the_fault_aware_rows_end_in_the_flag() {
        let (plain, flagged) = (Context::NONE, [1usize, 3].into_iter().collect::<Flagged>());
        assert_eq!(flagged, Flagged(0b1010));
        let flagged = Context { flagged, tick: 0 };
        let snake = observe(Window::SNAKE, layout(5), &flat(5), flagged, 6).unwrap();
        let faults = observe(Window::FAULTS, layout(5), &flat(5), flagged, 6).unwrap();
        assert_eq!(faults.len(), 6 * FAULT_ROW + BODY);
        for r in 0..6 {
            let row = &faults[r * FAULT_ROW..(r + 1) * FAULT_ROW];
            assert_eq!(&row[..ROW], &snake[r * ROW..(r + 1) * ROW], "the same values before the flag");
            assert_eq!(row[ROW], if r == 1 || r == 3 { 1.0 } else { 0.0 }, "row {r}");
        }
        assert_eq!(&faults[6 * FAULT_ROW..], &snake[6 * ROW..]);
        let unflagged = observe(Window::FAULTS, layout(5), &flat(5), plain, 6).unwrap();
        assert!(unflagged.iter().skip(ROW).step_by(FAULT_ROW).all(|&f| f == 0.0));
        let mut input = [9.0f32; Window::FAULTS.inputs()];
        Window::FAULTS.gather(&faults, 1, &mut input);
        assert_eq!(&input[FAULT_ROW..4 * FAULT_ROW], &faults[..3 * FAULT_ROW]);
        let odd = Window { row: 7, ..Window::SNAKE };
        assert_eq!(observe(odd, layout(5), &flat(5), plain, 6), None);
        assert!(!Flagged::NONE.with(20).contains(20));
    }

    #[test]
    fn the_clock_is_a_wave_travelling_to_the_tail() {
        let at = |tick, j| Context { flagged: Flagged::NONE, tick }.clock(j);
        assert_eq!(at(0, 0), [0, 32767]);
        assert_eq!(at(25, 0), [32767, 0]);
        assert_eq!(at(CLOCK_TICKS + 50, 0), [0, -32767]);
        for tick in [0, 7, 99, 1234] {
            for j in 0..15 {
                // Joint j + 1 is where joint j was CLOCK_LAG_TICKS before.
                assert_eq!(at(tick + CLOCK_LAG_TICKS, j + 1), at(tick, j), "tick {tick} joint {j}");
                let [s, c] = at(tick, j);
                let norm = (f64::from(s).powi(2) + f64::from(c).powi(2)).sqrt();
                assert!((norm - 32767.0).abs() < 2.0, "{norm}");
            }
        }
        let context = Context { flagged: Flagged(0b10), tick: 30 };
        let clock = observe(Window::CLOCK, layout(5), &flat(5), context, 6).unwrap();
        let faults = observe(Window::FAULTS, layout(5), &flat(5), context, 6).unwrap();
        assert_eq!(clock.len(), 6 * CLOCK_ROW + BODY);
        for r in 0..4 {
            let row = &clock[r * CLOCK_ROW..(r + 1) * CLOCK_ROW];
            assert_eq!(&row[..FAULT_ROW], &faults[r * FAULT_ROW..(r + 1) * FAULT_ROW]);
            let [s, c] = context.clock(r);
            assert_eq!(&row[FAULT_ROW..], &[f32::from(s) / 32768.0, f32::from(c) / 32768.0]);
        }
        assert!(clock[4 * CLOCK_ROW..6 * CLOCK_ROW].iter().all(|&v| v == 0.0), "padding has no clock");
    }
}

//! Float actor -> integer policy: per-output-channel int16 weights, int16 activations whose scales
//! come from a calibration set, int64 biases, TFLM multipliers.

use snake_policy::blob::{SHARED, encode};
use snake_policy::modular::Window;
use snake_policy::requant::{MANTISSA_MIN, SHIFT_MAX, SHIFT_MIN};
use snake_policy::residual::Base;
use snake_policy::{BIAS_LIMIT, LAYERS, Layer, MAX_WEIGHTS, Policy, Requant, Scratch, Shape};

use super::actor::{FloatActor, Input, Observations};

/// Scale of the observation: Q15.
pub const OBSERVATION_SCALE: f64 = 1.0 / 32768.0;
/// Scale of the output layer's pre-activation: Q3.12, what the integer tanh takes.
pub const PRE_TANH_SCALE: f64 = 1.0 / 4096.0;
/// Head-room over the largest hidden activation seen in calibration. A trained actor's episodes
/// differ: held-out ones reached 1.34 times the calibration peak of 4 episodes (td3-n11-defective,
/// layer 1), where a saturated activation cost 0.088 of action error. A factor of 2 costs one bit of
/// the 15 and about 0.001 of error.
pub const CALIBRATION_MARGIN: f64 = 2.0;

/// One quantized layer and the real scales it was made with.
#[derive(Clone, Debug, PartialEq)]
pub struct QuantLayer {
    pub inputs: usize,
    pub outputs: usize,
    /// int16, little-endian.
    pub weights: Vec<u8>,
    pub bias: Vec<i64>,
    pub scale: Vec<Requant>,
    pub input_scale: f64,
    pub weight_scales: Vec<f64>,
    pub output_scale: f64,
    /// Biases that did not fit `BIAS_LIMIT` and were clamped.
    pub clamped_biases: usize,
}

/// A quantized actor, owning its weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantized {
    /// The blob's N: the robot's for a dense actor, [`SHARED`] for a shared one.
    pub modules: u8,
    pub layers: Vec<QuantLayer>,
    /// A residual actor's base, carried by the blob.
    pub base: Option<Base>,
}

/// The Q15 value nearest `x` in [-1, 1], as `Layout::observe` would give.
pub fn to_q15(x: f32) -> i16 {
    (f64::from(x) * 32768.0).round().clamp(-32767.0, 32767.0) as i16
}

/// TFLM's `QuantizeMultiplier`: `m = mantissa / 2^31 * 2^shift` with the mantissa in [2^30, 2^31);
/// multipliers too small for a shift of -31 become 0 (as TFLM does); `None` for `m` that rounds to 1
/// or more, which the policy does not take.
pub fn quantize_multiplier(m: f64) -> Option<Requant> {
    if m <= 0.0 || !m.is_finite() {
        return Some(Requant { multiplier: 0, shift: 0 });
    }
    let mut exponent = m.log2().floor() as i32 + 1;
    let mut mantissa = (m / 2f64.powi(exponent) * 2f64.powi(31)).round() as i64;
    // log2 can land one off near powers of two; renormalise into [2^30, 2^31).
    while mantissa >= 1 << 31 {
        mantissa = (mantissa + 1) / 2;
        exponent += 1;
    }
    while mantissa < i64::from(MANTISSA_MIN) {
        mantissa *= 2;
        exponent -= 1;
    }
    if exponent < i32::from(SHIFT_MIN) {
        return Some(Requant { multiplier: 0, shift: 0 });
    }
    (exponent <= i32::from(SHIFT_MAX))
        .then_some(Requant { multiplier: mantissa as i32, shift: exponent as i8 })
}

/// Largest weight magnitude: symmetric, so that -w quantizes to -q.
const WEIGHT_MAX: f64 = i16::MAX as f64;

/// The weight scale of one output channel: `max |w| / 32767`, or 1 for an all-zero row.
fn weight_scale(row: &[f32]) -> f64 {
    let max = row.iter().fold(0f64, |m, &w| m.max(f64::from(w.abs())));
    if max > 0.0 { max / WEIGHT_MAX } else { 1.0 }
}

/// Quantizes `actor`, choosing each hidden layer's activation scale from its largest output over
/// `calibration` (normalised observations; a shared actor's every joint window of them) with
/// [`CALIBRATION_MARGIN`], but never finer than its accumulator's resolution (so every multiplier is
/// below 1). Fails only for an output layer whose accumulator is coarser than the Q3.12
/// pre-activation, which takes weights beyond any trained actor's, or for observations of a robot
/// a dense actor is not for.
pub fn quantize(actor: &FloatActor, calibration: &[Observations]) -> Result<Quantized, String> {
    let mut peaks = [0f64; LAYERS];
    for set in calibration {
        if let Some(why) = actor.misfit(set.layout) {
            return Err(format!("calibration observations: {why}"));
        }
        for input in set.values.iter().flat_map(|(obs, context)| actor.inputs(set.layout, obs, *context)) {
            for (peak, out) in peaks.iter_mut().zip(actor.activations(&input)) {
                *peak = out.iter().fold(*peak, |p, &v| p.max(f64::from(v.abs())));
            }
        }
    }
    let mut input_scale = OBSERVATION_SCALE;
    let layers = actor
        .layers
        .iter()
        .zip(peaks)
        .enumerate()
        .map(|(l, (layer, peak))| {
            let finest =
                layer.weight.chunks_exact(layer.inputs).map(weight_scale).fold(0f64, f64::max) * input_scale;
            let output_scale = if l + 1 < LAYERS {
                (peak * CALIBRATION_MARGIN / f64::from(i16::MAX)).max(finest * 1.001)
            } else {
                PRE_TANH_SCALE
            };
            let mut q = QuantLayer {
                inputs: layer.inputs,
                outputs: layer.outputs,
                weights: Vec::with_capacity(layer.weight.len()),
                bias: Vec::with_capacity(layer.outputs),
                scale: Vec::with_capacity(layer.outputs),
                input_scale,
                weight_scales: Vec::with_capacity(layer.outputs),
                output_scale,
                clamped_biases: 0,
            };
            for (row, &b) in layer.weight.chunks_exact(layer.inputs).zip(&layer.bias) {
                let ws = weight_scale(row);
                q.weights.extend(row.iter().flat_map(|&w| {
                    ((f64::from(w) / ws).round().clamp(-WEIGHT_MAX, WEIGHT_MAX) as i16).to_le_bytes()
                }));
                let acc_scale = input_scale * ws;
                let bias = (f64::from(b) / acc_scale).round();
                let limit = BIAS_LIMIT as f64;
                q.clamped_biases += usize::from(bias.abs() > limit);
                q.bias.push(bias.clamp(-limit, limit) as i64);
                let m = acc_scale / output_scale;
                q.scale.push(
                    quantize_multiplier(m)
                        .ok_or(format!("layer {}: multiplier {m} is not below 1", l + 1))?,
                );
                q.weight_scales.push(ws);
            }
            input_scale = output_scale;
            Ok(q)
        })
        .collect::<Result<_, String>>()?;
    let modules = match actor.input {
        Input::Dense(layout) => layout.modules(),
        Input::Shared(_) => SHARED,
    };
    Ok(Quantized { modules, layers, base: actor.base })
}

impl Quantized {
    /// The layers as the blob holds them, borrowing these weights.
    pub fn layers(&self) -> Result<[Layer<'_>; LAYERS], String> {
        fn layer(q: &QuantLayer) -> Result<Layer<'_>, String> {
            Ok(Layer {
                inputs: u16::try_from(q.inputs).map_err(|e| e.to_string())?,
                outputs: u16::try_from(q.outputs).map_err(|e| e.to_string())?,
                weights: &q.weights,
                bias: heapless::Vec::from_slice(&q.bias).map_err(|_| "layer too wide")?,
                scale: heapless::Vec::from_slice(&q.scale).map_err(|_| "layer too wide")?,
            })
        }
        let layers: Vec<Layer<'_>> = self.layers.iter().map(layer).collect::<Result<_, _>>()?;
        layers.try_into().map_err(|_| format!("the actor has {LAYERS} layers"))
    }

    /// Whether the actor is dense or shared, and then over which window: the first layer's width
    /// says, as it does when the blob loads.
    pub fn shape(&self) -> Shape {
        let inputs = self.layers.first().map_or(0, |l| l.inputs);
        match Window::for_inputs(inputs) {
            Some(window) if self.modules == SHARED => Shape::Shared(window),
            _ => Shape::Dense,
        }
    }

    /// The checked policy for a robot of `modules` modules, its weights unpacked into `store`.
    pub fn policy<'w>(&self, modules: u8, store: &'w mut [i16]) -> Result<Policy<'w>, String> {
        if self.shape() == Shape::Dense && modules != self.modules {
            return Err(format!("a dense actor for {} modules, not {modules}", self.modules));
        }
        Policy::new(modules, self.shape(), &self.layers()?, store)
            .map_err(|e| format!("refused by the policy checks: {e:?}"))
    }

    /// The blob, after checking that it loads.
    pub fn blob(&self) -> Result<Vec<u8>, String> {
        let layers = self.layers()?;
        let weight_bytes: usize = self.layers.iter().map(|l| l.weights.len()).sum();
        let mut buf = vec![0; weight_bytes + 16 * self.layers.iter().map(|l| l.outputs).sum::<usize>() + 64];
        let len = encode(self.modules, &layers, self.base, &mut buf)
            .map_err(|_| "blob buffer too small".to_string())?;
        buf.truncate(len);
        // A shared blob loads for any robot; 9 modules stand for them.
        let modules = if self.modules == SHARED { 9 } else { self.modules };
        let mut store = vec![0; MAX_WEIGHTS];
        let loaded =
            Policy::load(&buf, modules, &mut store).map_err(|e| format!("the blob does not load: {e:?}"))?;
        if loaded.base() != self.base {
            return Err(format!(
                "the blob's residual base {:?} is not the actor's {:?}",
                loaded.base(),
                self.base
            ));
        }
        Ok(buf)
    }
}

/// The largest float-versus-quantized action error a blob may have (issue 15: on rollout
/// observations), unless the user sets another.
pub const MAX_ACTION_ERROR: f64 = 0.02;

/// A blob that passed the error bound, with what was measured on the way.
#[derive(Clone, Debug)]
pub struct Checked {
    pub quantized: Quantized,
    pub blob: Vec<u8>,
    pub error: ActionError,
    /// Multiply-accumulates of one inference on each robot of the evaluation.
    pub macs: Vec<(u8, usize)>,
}

/// Quantizes `actor` on `calibration`, measures the action error on `evaluation`, and refuses the
/// result when the largest error reaches `max_error`: a blob that drives the robot differently from
/// the network it was trained as is never written.
pub fn quantize_checked(
    actor: &FloatActor,
    calibration: &[Observations],
    evaluation: &[Observations],
    max_error: f64,
) -> Result<Checked, String> {
    let quantized = quantize(actor, calibration)?;
    let error = action_error(actor, &quantized, evaluation)?;
    if error.max >= max_error {
        return Err(format!(
            "the quantized actor's largest action error, {:.6} (mean {:.6}) over {} actions, reaches the bound \
             {max_error}: no blob written",
            error.max, error.mean, error.actions
        ));
    }
    let mut store = vec![0; MAX_WEIGHTS];
    let macs = evaluation
        .iter()
        .map(|set| Ok((set.layout.modules(), quantized.policy(set.layout.modules(), &mut store)?.macs())))
        .collect::<Result<_, String>>()?;
    let blob = quantized.blob()?;
    Ok(Checked { quantized, blob, error, macs })
}

/// Float-versus-quantized action error over a set of observations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionError {
    pub mean: f64,
    pub max: f64,
    pub actions: usize,
}

/// Runs both actors on each normalised observation, the quantized one as the brain does (Q15
/// observation, integer inference), and compares every action.
pub fn action_error(
    actor: &FloatActor,
    quantized: &Quantized,
    observations: &[Observations],
) -> Result<ActionError, String> {
    let mut scratch = Scratch::new();
    let mut store = vec![0; MAX_WEIGHTS];
    let (mut sum, mut max, mut actions) = (0f64, 0f64, 0usize);
    for set in observations {
        let policy = quantized.policy(set.layout.modules(), &mut store)?;
        for (obs, context) in &set.values {
            let q: Vec<i16> = obs.iter().map(|&x| to_q15(x)).collect();
            let fixed =
                policy.act_in(&q, *context, &mut scratch).map_err(|_| "observation length".to_string())?;
            for (f, &i) in actor.act(set.layout, obs, *context).iter().zip(&fixed) {
                let e = (f64::from(*f) - f64::from(i) / 32768.0).abs();
                sum += e;
                max = max.max(e);
                actions += 1;
            }
        }
    }
    Ok(ActionError { mean: sum / actions.max(1) as f64, max, actions })
}

#[cfg(test)]
mod tests {
    use super::super::random_observations;
    use super::*;
    use snake_policy::Layout;
    use snake_policy::modular::{Context, FAULT_ROW, Flagged, ROW};

    #[test]
    fn multipliers_are_tflm_multipliers() {
        assert_eq!(quantize_multiplier(0.5), Some(Requant { multiplier: 1 << 30, shift: 0 }));
        assert_eq!(quantize_multiplier(0.75), Some(Requant { multiplier: 3 << 29, shift: 0 }));
        assert_eq!(quantize_multiplier(1e-12), Some(Requant { multiplier: 0, shift: 0 }));
        assert_eq!(quantize_multiplier(1.0), None);
        assert_eq!(quantize_multiplier(1.0 - 1e-12), None, "rounds to 1");
        for m in [1e-9, 3.7e-5, 0.0123, 0.999_999, 0.5 + 1e-12] {
            let r = quantize_multiplier(m).unwrap();
            assert!(r.is_valid());
            let back = f64::from(r.multiplier) / 2f64.powi(31) * 2f64.powi(r.shift.into());
            assert!((back / m - 1.0).abs() < 1e-9, "{m}: {r:?}");
        }
    }

    /// The bar: 10,000 in-range observations through a randomly initialised 9-module actor
    /// with 64x64 hidden layers; `snake quantize --random-init 1` prints the same figures.
    #[test]
    fn random_actor_within_two_hundredths() {
        let nine = Layout::new(9).unwrap();
        let actor = FloatActor::random(Input::Dense(nine), [64, 64], 1);
        let q = quantize(&actor, &[random_observations(nine, 1000, 2)]).unwrap();
        let e = action_error(&actor, &q, &[random_observations(nine, 10_000, 3)]).unwrap();
        println!("mean {:.6} max {:.6} over {} actions", e.mean, e.max, e.actions);
        assert!(e.max < 0.02, "{e:?}");
        assert!(q.layers.iter().all(|l| l.clamped_biases == 0));
    }

    /// A shared actor calibrated on two lengths keeps the bound on two others; its blob's N is 0,
    /// and a dense actor refuses another length's observations.
    #[test]
    fn a_shared_actor_quantizes_within_the_bound_on_lengths_it_was_not_calibrated_on() {
        let layout = |n| Layout::new(n).unwrap();
        let actor = FloatActor::random(Input::Shared(Window::SNAKE), [64, 64], 7);
        let calibration = [random_observations(layout(5), 300, 1), random_observations(layout(13), 300, 2)];
        let evaluation = [random_observations(layout(8), 1000, 3), random_observations(layout(11), 1000, 4)];
        let checked = quantize_checked(&actor, &calibration, &evaluation, MAX_ACTION_ERROR).unwrap();
        println!("{:?}", checked.error);
        assert_eq!(checked.error.actions, 1000 * 7 + 1000 * 10);
        assert_eq!(checked.quantized.modules, SHARED);
        // Per joint: 43 x 64 + 64 x 64 + 64 x 1.
        assert_eq!(checked.macs, vec![(8, 7 * 6912), (11, 10 * 6912)]);
        let dense = FloatActor::random(Input::Dense(layout(9)), [8, 8], 1);
        assert!(quantize(&dense, &calibration).unwrap_err().contains("dense actor for 9 modules"));
    }

    /// The fault-aware actor: its blob loads as one, and the firmware's integers read the flags as
    /// the float network does (a wrong flag would move the actions far past the bound).
    #[test]
    fn a_fault_aware_actor_quantizes_within_the_bound_and_its_blob_reads_the_flags() {
        let layout = |n| Layout::new(n).unwrap();
        let mut actor = FloatActor::random(Input::Shared(Window::FAULTS), [64, 64], 9);
        // Make the flag matter: its weights are those of a strong input.
        let row = actor.layers[0].inputs;
        for (k, w) in actor.layers[0].weight.iter_mut().enumerate() {
            if (k % row) % FAULT_ROW == ROW && k % row < 5 * FAULT_ROW {
                *w *= 20.0;
            }
        }
        let flag = |set: Observations| Observations {
            values: set
                .values
                .into_iter()
                .enumerate()
                .map(|(i, (o, _))| (o, Context::flagged(Flagged(i as u16 * 37))))
                .collect(),
            ..set
        };
        let calibration = [flag(random_observations(layout(9), 300, 1))];
        let evaluation = [flag(random_observations(layout(11), 500, 2))];
        let checked = quantize_checked(&actor, &calibration, &evaluation, MAX_ACTION_ERROR).unwrap();
        println!("{:?}", checked.error);
        assert_eq!(checked.quantized.shape(), Shape::Shared(Window::FAULTS));
        let mut store = vec![0; MAX_WEIGHTS];
        let policy = Policy::load(&checked.blob, 11, &mut store).unwrap();
        assert_eq!(policy.shape(), Shape::Shared(Window::FAULTS));
        assert_eq!(policy.base(), None);
        // A residual actor's blob carries its base.
        let residual = FloatActor { base: Some(Base::SERPENOID), ..actor.clone() };
        let blob = quantize_checked(&residual, &calibration, &evaluation, MAX_ACTION_ERROR).unwrap().blob;
        assert_eq!(Policy::load(&blob, 11, &mut vec![0; MAX_WEIGHTS]).unwrap().base(), Some(Base::SERPENOID));
        let (obs, _) = &evaluation[0].values[3];
        let q: Vec<i16> = obs.iter().map(|&x| to_q15(x)).collect();
        let (none, some) = (Context::NONE, Context::flagged(Flagged(0b10)));
        let mut scratch = Scratch::new();
        let unflagged = policy.act_in(&q, none, &mut scratch).unwrap();
        let flagged = policy.act_in(&q, some, &mut scratch).unwrap();
        for (j, (a, b)) in unflagged.iter().zip(&flagged).enumerate() {
            let float = actor.act(layout(11), obs, some)[j];
            assert!((f64::from(float) - f64::from(*b) / 32768.0).abs() < MAX_ACTION_ERROR, "joint {j}");
            // Joints 0 to 3 see joint 1's flag; the others do not.
            assert_eq!(j >= 4, a == b, "joint {j}: {a} {b}");
        }
    }
}

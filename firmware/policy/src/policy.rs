//! The actor: observation -> hidden (ReLU) -> hidden (ReLU) -> actions (tanh), in integers. A dense
//! actor maps the whole observation to every action, for one N; a shared one maps each joint's
//! window of the modular observation ([`crate::modular`]) to that joint's action, with the same
//! weights for every joint and any N.

use crate::blob::BlobError;
use crate::kernel::{Kernel, Portable};
use crate::layer::{Activation, Dense, Layer, MAX_HIDDEN, stride};
use crate::modular::{self, Context, Window};
use crate::obs::{Layout, MAX_ACTIONS, MAX_OBSERVATION};
use crate::residual::Base;

/// Layers of the actor: two hidden and the output.
pub const LAYERS: usize = 3;

/// Weight-store entries that every policy fits in (22.5 KiB): rows padded to `ROW_ALIGN`.
pub const MAX_WEIGHTS: usize =
    MAX_HIDDEN * stride(MAX_OBSERVATION) + MAX_HIDDEN * MAX_HIDDEN + MAX_ACTIONS * MAX_HIDDEN;

/// Actions in Q15 (1.0 = 32768), one per yaw joint; scale by the torque limit with
/// [`crate::action::torque`].
pub type Actions = heapless::Vec<i16, MAX_ACTIONS>;

/// The observation does not have 6N-3 values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObservationLength;

/// Activation buffers the caller owns, so the policy itself stays immutable. Every field's size is a
/// multiple of 8 bytes and the i64 field aligns the struct, so each buffer starts 8-byte aligned.
#[derive(Clone, Debug)]
pub struct Scratch {
    acc: [i64; MAX_HIDDEN],
    input: [i16; stride(MAX_OBSERVATION)],
    a: [i16; MAX_HIDDEN],
    b: [i16; MAX_HIDDEN],
}

impl Scratch {
    /// Zeroed buffers.
    pub const fn new() -> Self {
        Self {
            acc: [0; MAX_HIDDEN],
            input: [0; stride(MAX_OBSERVATION)],
            a: [0; MAX_HIDDEN],
            b: [0; MAX_HIDDEN],
        }
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}

/// What the actor's network reads and gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// The whole observation (6N-3) to every action (N-1): the thesis's actor, for one N.
    Dense,
    /// One joint's window of the modular observation ([`Window::SNAKE`], [`Window::FAULTS`] with the
    /// joints' fault flags, or [`Window::CLOCK`] with the flags and the clock) to that joint's action,
    /// run once per joint: one network for any N.
    Shared(Window),
}

impl Shape {
    /// The network's input and output widths on `layout`'s robot.
    const fn widths(self, layout: Layout) -> (usize, usize) {
        match self {
            Shape::Dense => (layout.observation_len(), layout.action_len()),
            Shape::Shared(window) => (window.inputs(), 1),
        }
    }
}

/// A checked quantized actor for an N-module robot. Its weights live, unpacked into aligned rows, in
/// a store the caller owns (the blob itself can be dropped once loaded).
#[derive(Clone, Debug, PartialEq)]
pub struct Policy<'w> {
    layout: Layout,
    shape: Shape,
    layers: [Dense<'w>; LAYERS],
    base: Option<Base>,
}

impl<'w> Policy<'w> {
    /// The `shape` actor of an N-module snake from its layers, with the checks a loaded blob gets:
    /// the first layer takes the shape's inputs (6N-3, or a window's), each layer takes the previous
    /// one's outputs, the last gives the shape's outputs (N-1, or 1), and every width, scale and bias
    /// is in range. The weights are unpacked into `store`, which needs one entry per weight plus the
    /// padding of each row to a multiple of `ROW_ALIGN` values ([`MAX_WEIGHTS`] always do);
    /// inference runs fastest with a 4-byte aligned store.
    pub fn new(
        modules: u8,
        shape: Shape,
        layers: &[Layer<'_>; LAYERS],
        store: &'w mut [i16],
    ) -> Result<Self, BlobError> {
        let layout = Layout::new(modules).map_err(|_| BlobError::ModulesOutOfRange)?;
        let (mut inputs, outputs) = shape.widths(layout);
        for layer in layers {
            layer.check(inputs)?;
            inputs = usize::from(layer.outputs);
        }
        if inputs != outputs {
            return Err(BlobError::BadShape);
        }
        let [l1, l2, l3] = layers;
        let (s1, rest) = store.split_at_mut_checked(Dense::store_len(l1)).ok_or(BlobError::NoRoom)?;
        let (s2, rest) = rest.split_at_mut_checked(Dense::store_len(l2)).ok_or(BlobError::NoRoom)?;
        let (s3, _) = rest.split_at_mut_checked(Dense::store_len(l3)).ok_or(BlobError::NoRoom)?;
        let layers = [Dense::unpack(l1, s1), Dense::unpack(l2, s2), Dense::unpack(l3, s3)];
        Ok(Self { layout, shape, layers, base: None })
    }

    /// The same actor, residual over `base` (or not).
    pub fn with_base(self, base: Option<Base>) -> Self {
        Self { base, ..self }
    }

    /// A residual actor's base: the serpenoid whose torques the brain adds its actions to.
    pub fn base(&self) -> Option<Base> {
        self.base
    }

    /// The observation and action sizes it was loaded for (a shared actor acts on any).
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Whether the actor is dense or shared.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Multiply-accumulates of one inference: the weights of the network, once per joint for a
    /// shared actor.
    pub fn macs(&self) -> usize {
        let (mut inputs, _) = self.shape.widths(self.layout);
        let network: usize =
            self.layers.iter().map(|l| core::mem::replace(&mut inputs, l.outputs()) * l.outputs()).sum();
        match self.shape {
            Shape::Dense => network,
            Shape::Shared(_) => network * self.layout.action_len(),
        }
    }

    /// Weight-store entries in use.
    pub fn store_len(&self) -> usize {
        self.layers.iter().map(Dense::store_used).sum()
    }

    /// The actions for a Q15 observation (from [`Layout::observe`]), with the portable kernel. A
    /// dense actor takes its own N's observation; a shared one any N's (its length, 6N-3, says N):
    /// the brain runs it on whatever chain it finds, on the same weights.
    /// No joint is flagged and the clock is at 0: [`Policy::act_in`] says otherwise.
    pub fn act(&self, observation: &[i16], scratch: &mut Scratch) -> Result<Actions, ObservationLength> {
        self.act_with(&Portable, observation, Context::NONE, scratch)
    }

    /// [`Policy::act`] in `context`: the joints the brain no longer drives, which a shared actor over
    /// [`Window::FAULTS`] or [`Window::CLOCK`] reads, and the clock's tick, which the latter reads
    /// (the others ignore them).
    pub fn act_in(
        &self,
        observation: &[i16],
        context: Context,
        scratch: &mut Scratch,
    ) -> Result<Actions, ObservationLength> {
        self.act_with(&Portable, observation, context, scratch)
    }

    /// [`Policy::act_in`] with a port's own multiply-accumulate kernel.
    pub fn act_with(
        &self,
        kernel: &impl Kernel,
        observation: &[i16],
        context: Context,
        scratch: &mut Scratch,
    ) -> Result<Actions, ObservationLength> {
        match self.shape {
            Shape::Dense if observation.len() == self.layout.observation_len() => {
                Ok(self.network(kernel, observation, scratch).iter().copied().collect())
            }
            Shape::Dense => Err(ObservationLength),
            // Each window a constant of its own call, so that the row loops compile for its width
            // (3 % of a 9-module inference on the Cortex-M4 when the width is read at run time).
            Shape::Shared(Window::SNAKE) => self.shared(kernel, Window::SNAKE, observation, context, scratch),
            Shape::Shared(Window::FAULTS) => {
                self.shared(kernel, Window::FAULTS, observation, context, scratch)
            }
            Shape::Shared(_) => self.shared(kernel, Window::CLOCK, observation, context, scratch),
        }
    }

    #[inline(always)]
    fn shared(
        &self,
        kernel: &impl Kernel,
        window: Window,
        observation: &[i16],
        context: Context,
        scratch: &mut Scratch,
    ) -> Result<Actions, ObservationLength> {
        let layout = Layout::for_observation_len(observation.len()).ok_or(ObservationLength)?;
        // Rows past the robot's last joint read as absent either way: no padding is needed.
        let rows = modular::observe(window, layout, observation, context, 0).ok_or(ObservationLength)?;
        let mut inputs = [0; Window::CLOCK.inputs()];
        let inputs = inputs.get_mut(..window.inputs()).ok_or(ObservationLength)?;
        let mut actions = Actions::new();
        for joint in 0..layout.action_len() {
            window.gather(&rows, joint, inputs);
            let action = self.network(kernel, inputs, scratch).first().copied().unwrap_or(0);
            actions.push(action).map_err(|_| ObservationLength)?;
        }
        Ok(actions)
    }

    /// The network's outputs for `x`, of its input width (the caller checked it).
    fn network<'s>(&self, kernel: &impl Kernel, x: &[i16], scratch: &'s mut Scratch) -> &'s [i16] {
        let [hidden1, hidden2, output] = &self.layers;
        let Scratch { acc, input, a, b } = scratch;
        // Copied so that the first layer, like the others, reads an aligned buffer of whole blocks.
        input.iter_mut().zip(x).for_each(|(i, &o)| *i = o);
        hidden1.forward(kernel, input, acc, a, Activation::Relu);
        hidden2.forward(kernel, a, acc, b, Activation::Relu);
        output.forward(kernel, b, acc, a, Activation::Tanh);
        a.get(..output.outputs()).unwrap_or(&[])
    }
}

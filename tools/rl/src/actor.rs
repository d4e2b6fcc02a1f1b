//! The actor's shape: one dense network from the whole observation to every action (the thesis's
//! actor, one per robot length), or one small network whose weights every joint shares.
//!
//! The shared actor reads a modular observation (`snake_policy::modular`): a row of features per
//! joint, padded with absent rows to a fixed count so that robots of several lengths train in one
//! replay buffer. Joint `j`'s action is `tanh(net(window_j))`, the window being the rows within
//! `reach` of `j` and the body's values; an absent row's action is 0. The critics stay dense over
//! the padded observation and the actions, absent joints' actions masked to 0, so they see which
//! joints exist and cannot credit noise on a joint that is not there.

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};
pub use snake_policy::modular::Window;

use crate::Sizes;
use crate::mlp::{LAYERS, Mlp, Net, matrix};

/// How the actor maps an observation to actions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActorShape {
    /// `observation -> every action`: the observation and action lengths are the network's.
    #[default]
    Dense,
    /// One network per joint with shared weights, `window -> that joint's action`: the observation
    /// is rows of `window.row` values and the body's, one action per row.
    Shared(Window),
}

impl ActorShape {
    /// The actor network's widths for a task of `sizes`.
    pub fn widths(self, sizes: Sizes, hidden: [usize; 2]) -> [usize; LAYERS + 1] {
        match self {
            Self::Dense => [sizes.observation, hidden[0], hidden[1], sizes.action],
            Self::Shared(w) => [w.inputs(), hidden[0], hidden[1], 1],
        }
    }

    /// Why a task of `sizes` does not fit this shape, if it does not.
    pub fn misfit(self, sizes: Sizes) -> Option<String> {
        match self {
            Self::Dense => None,
            Self::Shared(w) => match w.rows(sizes.observation) {
                Some(rows) if rows == sizes.action => None,
                rows => Some(format!(
                    "a shared actor with rows of {} values and {} body values needs one action per row; \
                     the task has {} observations ({rows:?} rows) and {} actions",
                    w.row, w.body, sizes.observation, sizes.action
                )),
            },
        }
    }

    /// `tanh` of the actor for one observation, in plain f32.
    pub fn act(self, mlp: &Mlp, observation: &[f32]) -> Vec<f32> {
        match self {
            Self::Dense => mlp.forward(observation).into_iter().map(f32::tanh).collect(),
            Self::Shared(w) => {
                let mut window = vec![0.0; w.inputs()];
                (0..w.rows(observation.len()).unwrap_or(0))
                    .map(|j| {
                        if !w.present(observation, j) {
                            return 0.0;
                        }
                        w.gather(observation, j, &mut window);
                        mlp.forward(&window).first().map_or(0.0, |y| y.tanh())
                    })
                    .collect()
            }
        }
    }

    /// The actions of `n` observations (row-major, `sizes.observation` each) through the uploaded
    /// actor: [n, sizes.action] on `device`.
    pub(crate) fn forward(
        self,
        net: &Net,
        observations: &[f32],
        n: usize,
        sizes: Sizes,
        device: &Device,
    ) -> Tensor<2> {
        match self {
            Self::Dense => net.forward(matrix(observations.to_vec(), n, sizes.observation, device)).tanh(),
            Self::Shared(w) => {
                let rows = sizes.action;
                let inputs = w.inputs();
                let mut windows = vec![0.0; n * rows * inputs];
                for (o, out) in
                    observations.chunks_exact(sizes.observation).zip(windows.chunks_exact_mut(rows * inputs))
                {
                    for (j, window) in out.chunks_exact_mut(inputs).enumerate() {
                        w.gather(o, j, window);
                    }
                }
                let actions =
                    net.forward(matrix(windows, n * rows, inputs, device)).tanh().reshape([n, rows]);
                let mask = self.mask(observations, n, sizes).unwrap_or_default();
                actions * matrix(mask, n, rows, device)
            }
        }
    }

    /// For a shared actor, 1 for each joint of the `n` observations that is present and 0 for
    /// padding ([n, sizes.action], row-major); a dense actor has no absent joints.
    pub(crate) fn mask(self, observations: &[f32], n: usize, sizes: Sizes) -> Option<Vec<f32>> {
        let Self::Shared(w) = self else { return None };
        let mask = observations
            .chunks_exact(sizes.observation)
            .take(n)
            .flat_map(|o| (0..sizes.action).map(move |j| if w.present(o, j) { 1.0 } else { 0.0 }))
            .collect();
        Some(mask)
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::Device;

    use super::*;
    use crate::mlp::host;
    use crate::rng::Rng;

    const W: Window = Window { row: 2, reach: 1, body: 1 };

    #[test]
    fn the_batch_forward_is_the_per_joint_forward_and_absent_joints_act_zero() {
        let shape = ActorShape::Shared(W);
        let sizes = Sizes { observation: 4 * 2 + 1, action: 4 };
        let mlp = Mlp::new(shape.widths(sizes, [5, 4]), &mut Rng::new(2));
        // Two observations of four rows; the second has its last two rows absent.
        let observations = [
            [1.0, 0.3, 1.0, -0.2, 1.0, 0.9, 1.0, -0.7, 0.4],
            [1.0, -0.5, 1.0, 0.6, 0.0, 0.0, 0.0, 0.0, -0.1],
        ]
        .concat();
        let net = mlp.upload(&Device::flex(), false);
        let batch = host(shape.forward(&net, &observations, 2, sizes, &Device::flex()));
        let single: Vec<f32> = observations.chunks(9).flat_map(|o| shape.act(&mlp, o)).collect();
        for (a, b) in batch.iter().zip(&single) {
            assert!((a - b).abs() < 1e-6, "{batch:?} {single:?}");
        }
        assert_eq!(&single[6..], &[0.0, 0.0]);
        assert!(single[..6].iter().all(|&a| a != 0.0));
        assert_eq!(shape.mask(&observations, 2, sizes), Some(vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0]));
    }

    #[test]
    fn a_shared_actor_fits_only_a_task_of_whole_rows_and_one_action_per_row() {
        let shape = ActorShape::Shared(W);
        assert_eq!(shape.misfit(Sizes { observation: 9, action: 4 }), None);
        assert!(shape.misfit(Sizes { observation: 9, action: 3 }).is_some());
        assert!(shape.misfit(Sizes { observation: 10, action: 4 }).is_some());
        assert_eq!(ActorShape::Dense.misfit(Sizes { observation: 10, action: 4 }), None);
    }
}

//! Adam (PyTorch's formulation and defaults: betas 0.9, 0.999, eps 1e-8) on host parameters.

/// The optimiser state of one parameter list: first and second moments and the step count.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    pub steps: u64,
    pub first: Vec<Vec<f32>>,
    pub second: Vec<Vec<f32>>,
}

const BETA1: f32 = 0.9;
const BETA2: f32 = 0.999;
const EPS: f32 = 1e-8;

impl Adam {
    /// Zero moments for parameters of these sizes.
    pub fn new(sizes: impl Iterator<Item = usize>) -> Self {
        let first: Vec<Vec<f32>> = sizes.map(|n| vec![0.0; n]).collect();
        Self { steps: 0, second: first.clone(), first }
    }

    /// Sizes of the parameters this state belongs to, to check a loaded state against its network.
    pub fn sizes(&self) -> Vec<usize> {
        self.first.iter().map(Vec::len).collect()
    }

    /// One descent step with learning rate `lr`; `grads` in the order of `params`.
    pub fn step<'a>(&mut self, lr: f32, params: impl Iterator<Item = &'a mut Vec<f32>>, grads: &[Vec<f32>]) {
        self.steps += 1;
        let t = self.steps as i32;
        let step_size = lr / (1.0 - BETA1.powi(t));
        let correction2 = (1.0 - BETA2.powi(t)).sqrt();
        let moments = self.first.iter_mut().zip(self.second.iter_mut());
        for ((p, g), (m, v)) in params.zip(grads).zip(moments) {
            for (((p, g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                *m = BETA1 * *m + (1.0 - BETA1) * g;
                *v = BETA2 * *v + (1.0 - BETA2) * g * g;
                *p -= step_size * *m / (v.sqrt() / correction2 + EPS);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_a_quadratic() {
        let mut p = vec![vec![3.0_f32, -2.0]];
        let mut adam = Adam::new([2].into_iter());
        for _ in 0..2000 {
            let g = vec![p[0].iter().map(|x| 2.0 * x).collect::<Vec<_>>()];
            adam.step(0.01, p.iter_mut(), &g);
        }
        assert!(p[0].iter().all(|x| x.abs() < 1e-2), "{p:?}");
    }

    #[test]
    fn first_step_moves_each_parameter_by_lr() {
        // Adam's first step is lr * sign(g) whatever the gradient's scale.
        let mut p = vec![vec![0.0_f32, 0.0]];
        Adam::new([2].into_iter()).step(0.1, p.iter_mut(), &[vec![5.0, -0.001]]);
        assert!((p[0][0] + 0.1).abs() < 1e-4 && (p[0][1] - 0.1).abs() < 1e-3, "{p:?}");
    }
}

//! A small multilayer perceptron with hand-written backpropagation and Adam, on nalgebra's
//! f32 matrices (whose large products run on `matrixmultiply`'s sgemm, pure Rust).
//!
//! Agents use it through the [`Network`] trait, so another framework can replace it without
//! touching them. Layouts: a batch is a `features × batch` matrix (one column per sample, so a
//! column-major batch is the samples laid end to end); a layer's weight is `out × in`, as
//! PyTorch's `nn.Linear.weight`.

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// What an agent needs from a function approximator.
pub trait Network: Clone {
    /// Forward pass over a batch (`inputs × batch`), keeping what `backward` needs.
    fn forward(&mut self, input: &DMatrix<f32>) -> &DMatrix<f32>;
    /// Backpropagates `dL/d(output)` of the last `forward`, storing parameter gradients.
    fn backward(&mut self, grad_output: &DMatrix<f32>);
    /// `dL/d(input)` of the last `backward` (`inputs × batch`).
    fn input_gradient(&self) -> &DMatrix<f32>;
    /// The output for one sample, without touching the training caches.
    fn predict(&self, input: &[f32]) -> Vec<f32>;
    /// Scales gradients so their global L2 norm is at most `max_norm`; returns the norm before.
    fn clip_grad_norm(&mut self, max_norm: f32) -> f32;
    /// The squared L2 norm of all parameter gradients.
    fn grad_norm_squared(&self) -> f32;
    /// Multiplies all parameter gradients by `scale`.
    fn scale_grads(&mut self, scale: f32);
    /// One Adam step with the stored gradients.
    fn adam_step(&mut self, adam: &mut Adam);
    /// `self ← tau · other + (1 − tau) · self` (tau = 1 copies).
    fn soft_update_from(&mut self, other: &Self, tau: f32);
}

/// Adam (Kingma & Ba 2015) as PyTorch implements it, with PyTorch's optional L2 penalty
/// (`weight_decay`: `decay · θ` added to each gradient before the moments, as
/// `torch.optim.Adam(weight_decay=…)`, not AdamW's decoupled decay).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adam {
    /// Learning rate.
    pub learning_rate: f32,
    /// First-moment decay β1.
    pub beta1: f32,
    /// Second-moment decay β2.
    pub beta2: f32,
    /// Denominator epsilon: 1e-8 as PyTorch and Stable-Baselines3 use.
    pub epsilon: f32,
    /// L2 penalty coefficient (0: none, PyTorch's default). Absent from files saved before it
    /// existed, which had none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub weight_decay: f32,
    step: i32,
}

fn is_zero(value: &f32) -> bool {
    *value == 0.0
}

impl Adam {
    /// Adam with PyTorch's defaults (β = 0.9, 0.999; ε = 1e-8) and the given learning rate.
    pub fn new(learning_rate: f32) -> Self {
        Self { learning_rate, beta1: 0.9, beta2: 0.999, epsilon: 1e-8, weight_decay: 0.0, step: 0 }
    }

    /// The same optimizer with an L2 penalty of `weight_decay` on every parameter.
    pub fn with_weight_decay(mut self, weight_decay: f32) -> Self {
        self.weight_decay = weight_decay;
        self
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Linear {
    weight: DMatrix<f32>,
    bias: DVector<f32>,
    grad_weight: DMatrix<f32>,
    grad_bias: DVector<f32>,
    m_weight: DMatrix<f32>,
    v_weight: DMatrix<f32>,
    m_bias: DVector<f32>,
    v_bias: DVector<f32>,
}

impl Linear {
    /// PyTorch's default `nn.Linear` initialization: weights and biases uniform in
    /// `±1/sqrt(fan_in)` (Kaiming uniform with a = √5).
    fn new(inputs: usize, outputs: usize, rng: &mut ChaCha8Rng) -> Self {
        let bound = 1.0 / (inputs as f32).sqrt();
        let weight = DMatrix::from_fn(outputs, inputs, |_, _| rng.random_range(-bound..bound));
        let bias = DVector::from_fn(outputs, |_, _| rng.random_range(-bound..bound));
        Self {
            grad_weight: DMatrix::zeros(outputs, inputs),
            grad_bias: DVector::zeros(outputs),
            m_weight: DMatrix::zeros(outputs, inputs),
            v_weight: DMatrix::zeros(outputs, inputs),
            m_bias: DVector::zeros(outputs),
            v_bias: DVector::zeros(outputs),
            weight,
            bias,
        }
    }
}

fn adam_update(
    param: &mut [f32],
    grad: &[f32],
    m: &mut [f32],
    v: &mut [f32],
    adam: &Adam,
    step_size: f32,
    correction2_sqrt: f32,
) {
    for (((p, &g), m), v) in param.iter_mut().zip(grad).zip(m.iter_mut()).zip(v.iter_mut()) {
        // Only with a penalty, so an optimizer without one computes exactly what it did before.
        let g = if adam.weight_decay != 0.0 { g + adam.weight_decay * *p } else { g };
        *m = adam.beta1 * *m + (1.0 - adam.beta1) * g;
        *v = adam.beta2 * *v + (1.0 - adam.beta2) * g * g;
        let denominator = v.sqrt() / correction2_sqrt + adam.epsilon;
        *p -= step_size * *m / denominator;
    }
}

/// A fully connected network with ReLU between layers and a linear output.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    layers: Vec<Linear>,
    /// Squash the output with tanh (deterministic actors with bounded actions).
    tanh_output: bool,
    /// tanh instead of ReLU between layers (Stable-Baselines3's actor-critic default).
    tanh_hidden: bool,
    /// `activations[i]`: the input of layer `i` in the last forward pass; the last entry is the
    /// output.
    activations: Vec<DMatrix<f32>>,
    /// Scratch for transposes and backpropagated gradients, reused across calls.
    transposed_input: Vec<DMatrix<f32>>,
    transposed_weight: Vec<DMatrix<f32>>,
    grads: Vec<DMatrix<f32>>,
}

impl Mlp {
    /// A network with layer sizes `sizes` (input first, output last), initialized from `rng`.
    pub fn new(sizes: &[usize], rng: &mut ChaCha8Rng) -> Self {
        let layers: Vec<Linear> = sizes.windows(2).map(|w| Linear::new(w[0], w[1], rng)).collect();
        Self {
            transposed_weight: layers.iter().map(|l| DMatrix::zeros(l.weight.ncols(), l.weight.nrows())).collect(),
            transposed_input: Vec::new(),
            activations: Vec::new(),
            grads: Vec::new(),
            tanh_output: false,
            tanh_hidden: false,
            layers,
        }
    }

    /// The same network with a tanh on its output (actions in [-1, 1]).
    pub fn with_tanh_output(mut self) -> Self {
        self.tanh_output = true;
        self
    }

    /// The same network with tanh instead of ReLU between layers.
    pub fn with_tanh_hidden(mut self) -> Self {
        self.tanh_hidden = true;
        self
    }

    /// Whether the output is squashed by tanh.
    pub fn has_tanh_output(&self) -> bool {
        self.tanh_output
    }

    /// Layer sizes, input first.
    pub fn sizes(&self) -> Vec<usize> {
        let mut sizes = vec![self.layers[0].weight.ncols()];
        sizes.extend(self.layers.iter().map(|l| l.weight.nrows()));
        sizes
    }

    /// `(weight as row-major out × in, bias)` per layer, PyTorch's `state_dict` layout.
    pub fn parameters(&self) -> Vec<(Vec<usize>, Vec<f32>, Vec<f32>)> {
        self.layers
            .iter()
            .map(|l| {
                (
                    vec![l.weight.nrows(), l.weight.ncols()],
                    l.weight.transpose().as_slice().to_vec(),
                    l.bias.as_slice().to_vec(),
                )
            })
            .collect()
    }

    /// Rebuilds a network from [`parameters`](Self::parameters); `None` if shapes don't chain.
    pub fn from_parameters(parameters: &[(Vec<usize>, Vec<f32>, Vec<f32>)]) -> Option<Self> {
        let mut sizes = Vec::new();
        let mut layers = Vec::new();
        for (shape, weight, bias) in parameters {
            let [outputs, inputs] = shape.as_slice() else { return None };
            if weight.len() != outputs * inputs || bias.len() != *outputs || sizes.last().is_some_and(|&s| s != *inputs)
            {
                return None;
            }
            if sizes.is_empty() {
                sizes.push(*inputs);
            }
            sizes.push(*outputs);
            let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
            let mut layer = Linear::new(*inputs, *outputs, &mut rng);
            layer.weight = DMatrix::from_row_slice(*outputs, *inputs, weight);
            layer.bias = DVector::from_column_slice(bias);
            layers.push(layer);
        }
        if layers.is_empty() {
            return None;
        }
        let mut mlp = Mlp::new(&sizes, &mut <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0));
        mlp.layers = layers;
        Some(mlp)
    }

    fn ensure_buffers(&mut self, batch: usize) {
        if self.activations.first().is_some_and(|a| a.ncols() == batch) {
            return;
        }
        let sizes = self.sizes();
        self.activations = sizes.iter().map(|&s| DMatrix::zeros(s, batch)).collect();
        self.grads = sizes.iter().map(|&s| DMatrix::zeros(s, batch)).collect();
        self.transposed_input = sizes[..sizes.len() - 1].iter().map(|&s| DMatrix::zeros(batch, s)).collect();
    }
}

impl Mlp {
    /// Adam's moment estimates per layer, `[m_weight, v_weight, m_bias, v_bias]` (weights in
    /// nalgebra's column-major order): with the weights and [`Adam`] they are the whole
    /// optimizer state a resumed run needs.
    pub fn moments(&self) -> Vec<[Vec<f32>; 4]> {
        self.layers
            .iter()
            .map(|l| {
                [
                    l.m_weight.as_slice().to_vec(),
                    l.v_weight.as_slice().to_vec(),
                    l.m_bias.as_slice().to_vec(),
                    l.v_bias.as_slice().to_vec(),
                ]
            })
            .collect()
    }

    /// Copies `other`'s weights and biases (same layer sizes) into this network, keeping this
    /// network's activations and optimizer moments.
    pub fn set_parameters_from(&mut self, other: &Mlp) {
        for (layer, source) in self.layers.iter_mut().zip(&other.layers) {
            layer.weight.copy_from(&source.weight);
            layer.bias.copy_from(&source.bias);
        }
    }

    /// Restores [`moments`](Self::moments); `false` (and nothing changed) if shapes differ.
    pub fn set_moments(&mut self, moments: &[[Vec<f32>; 4]]) -> bool {
        let fits = moments.len() == self.layers.len()
            && self.layers.iter().zip(moments).all(|(l, [mw, vw, mb, vb])| {
                mw.len() == l.weight.len()
                    && vw.len() == l.weight.len()
                    && mb.len() == l.bias.len()
                    && vb.len() == l.bias.len()
            });
        if fits {
            for (l, [mw, vw, mb, vb]) in self.layers.iter_mut().zip(moments) {
                l.m_weight.as_mut_slice().copy_from_slice(mw);
                l.v_weight.as_mut_slice().copy_from_slice(vw);
                l.m_bias.as_mut_slice().copy_from_slice(mb);
                l.v_bias.as_mut_slice().copy_from_slice(vb);
            }
        }
        fits
    }
}

/// A free parameter vector trained with its own [`Adam`] (a Gaussian policy's log standard
/// deviations, which do not depend on the state).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamVector {
    /// The parameters.
    pub value: Vec<f32>,
    /// Their gradient, set by the caller before [`adam_step`](Self::adam_step).
    pub grad: Vec<f32>,
    /// Adam's first-moment estimates.
    pub m: Vec<f32>,
    /// Adam's second-moment estimates.
    pub v: Vec<f32>,
}

impl ParamVector {
    /// The vector `value` with zero gradient and moments.
    pub fn new(value: Vec<f32>) -> Self {
        let n = value.len();
        Self { value, grad: vec![0.0; n], m: vec![0.0; n], v: vec![0.0; n] }
    }

    /// One Adam step with the stored gradient.
    pub fn adam_step(&mut self, adam: &mut Adam) {
        adam.step += 1;
        let correction1 = 1.0 - adam.beta1.powi(adam.step);
        let correction2_sqrt = (1.0 - adam.beta2.powi(adam.step)).sqrt();
        let step_size = adam.learning_rate / correction1;
        adam_update(&mut self.value, &self.grad, &mut self.m, &mut self.v, adam, step_size, correction2_sqrt);
    }
}

impl Network for Mlp {
    fn forward(&mut self, input: &DMatrix<f32>) -> &DMatrix<f32> {
        self.ensure_buffers(input.ncols());
        self.activations[0].copy_from(input);
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            let (before, after) = self.activations.split_at_mut(i + 1);
            let output = &mut after[0];
            output.gemm(1.0, &layer.weight, &before[i], 0.0);
            for mut column in output.column_iter_mut() {
                column += &layer.bias;
                if i != last {
                    if self.tanh_hidden {
                        column.apply(|v| *v = v.tanh());
                    } else {
                        column.apply(|v| *v = v.max(0.0));
                    }
                } else if self.tanh_output {
                    column.apply(|v| *v = v.tanh());
                }
            }
        }
        &self.activations[last + 1]
    }

    fn backward(&mut self, grad_output: &DMatrix<f32>) {
        let n = self.layers.len();
        self.grads[n].copy_from(grad_output);
        if self.tanh_output {
            // d tanh(z)/dz = 1 - tanh(z)².
            self.grads[n].zip_apply(&self.activations[n], |g, y| *g *= 1.0 - y * y);
        }
        for i in (0..n).rev() {
            if i != n - 1 {
                let (grad, activation) = (&mut self.grads[i + 1], &self.activations[i + 1]);
                if self.tanh_hidden {
                    grad.zip_apply(activation, |g, a| *g *= 1.0 - a * a);
                } else {
                    // ReLU: the gradient passes where the activation was positive.
                    grad.zip_apply(activation, |g, a| {
                        if a <= 0.0 {
                            *g = 0.0;
                        }
                    });
                }
            }
            let layer = &mut self.layers[i];
            let grad = &self.grads[i + 1];
            self.activations[i].transpose_to(&mut self.transposed_input[i]);
            layer.grad_weight.gemm(1.0, grad, &self.transposed_input[i], 0.0);
            layer.grad_bias.copy_from(&grad.column_sum());
            {
                layer.weight.transpose_to(&mut self.transposed_weight[i]);
                let (before, after) = self.grads.split_at_mut(i + 1);
                before[i].gemm(1.0, &self.transposed_weight[i], &after[0], 0.0);
            }
        }
    }

    fn predict(&self, input: &[f32]) -> Vec<f32> {
        let mut x = DVector::from_column_slice(input);
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            let mut y = &layer.weight * &x + &layer.bias;
            if i != last {
                if self.tanh_hidden {
                    y.apply(|v| *v = v.tanh());
                } else {
                    y.apply(|v| *v = v.max(0.0));
                }
            } else if self.tanh_output {
                y.apply(|v| *v = v.tanh());
            }
            x = y;
        }
        x.as_slice().to_vec()
    }

    fn input_gradient(&self) -> &DMatrix<f32> {
        &self.grads[0]
    }

    fn clip_grad_norm(&mut self, max_norm: f32) -> f32 {
        let norm = self.grad_norm_squared().sqrt();
        // PyTorch's clip_grad_norm_: scale by max_norm / (norm + 1e-6) when that is below 1.
        let scale = max_norm / (norm + 1e-6);
        if scale < 1.0 {
            self.scale_grads(scale);
        }
        norm
    }

    fn grad_norm_squared(&self) -> f32 {
        self.layers.iter().map(|l| l.grad_weight.norm_squared() + l.grad_bias.norm_squared()).sum()
    }

    fn scale_grads(&mut self, scale: f32) {
        for layer in &mut self.layers {
            layer.grad_weight *= scale;
            layer.grad_bias *= scale;
        }
    }

    fn adam_step(&mut self, adam: &mut Adam) {
        adam.step += 1;
        let correction1 = 1.0 - adam.beta1.powi(adam.step);
        let correction2_sqrt = (1.0 - adam.beta2.powi(adam.step)).sqrt();
        let step_size = adam.learning_rate / correction1;
        for layer in &mut self.layers {
            adam_update(
                layer.weight.as_mut_slice(),
                layer.grad_weight.as_slice(),
                layer.m_weight.as_mut_slice(),
                layer.v_weight.as_mut_slice(),
                adam,
                step_size,
                correction2_sqrt,
            );
            adam_update(
                layer.bias.as_mut_slice(),
                layer.grad_bias.as_slice(),
                layer.m_bias.as_mut_slice(),
                layer.v_bias.as_mut_slice(),
                adam,
                step_size,
                correction2_sqrt,
            );
        }
    }

    fn soft_update_from(&mut self, other: &Self, tau: f32) {
        for (mine, theirs) in self.layers.iter_mut().zip(&other.layers) {
            if tau >= 1.0 {
                mine.weight.copy_from(&theirs.weight);
                mine.bias.copy_from(&theirs.bias);
            } else {
                mine.weight.zip_apply(&theirs.weight, |a, b| *a = tau * b + (1.0 - tau) * *a);
                mine.bias.zip_apply(&theirs.bias, |a, b| *a = tau * b + (1.0 - tau) * *a);
            }
        }
    }
}

/// Seconds per training step (forward, MSE backward, Adam) of an MLP with layer sizes `sizes`
/// on a batch of `batch` random samples: the issue's framework comparison (34→400→300→2,
/// batch 128). Returns the median of `rounds` timings of `steps` steps.
pub fn time_mlp_step(sizes: &[usize], batch: usize, steps: usize, rounds: usize) -> f64 {
    use rand::SeedableRng;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut net = Mlp::new(sizes, &mut rng);
    let mut adam = Adam::new(1e-3);
    let (inputs, outputs) = (sizes[0], sizes[sizes.len() - 1]);
    let input = DMatrix::from_fn(inputs, batch, |_, _| rng.random_range(-1.0f32..1.0));
    let target = DMatrix::from_fn(outputs, batch, |_, _| rng.random_range(-1.0f32..1.0));
    let mut grad = DMatrix::zeros(outputs, batch);
    let mut timings: Vec<f64> = (0..rounds.max(1) + 1)
        .map(|_| {
            let start = std::time::Instant::now();
            for _ in 0..steps.max(1) {
                let out = net.forward(&input);
                grad.copy_from(out);
                grad -= &target;
                grad *= 2.0 / (batch * outputs) as f32;
                net.backward(&grad);
                net.adam_step(&mut adam);
            }
            start.elapsed().as_secs_f64() / steps.max(1) as f64
        })
        .skip(1)
        .collect();
    timings.sort_by(f64::total_cmp);
    timings[timings.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Central differences agree with backpropagation on a small network.
    #[test]
    fn gradients_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut net = Mlp::new(&[3, 7, 6, 2], &mut rng);
        let input = DMatrix::from_fn(3, 9, |_, _| rng.random_range(-1.0f32..1.0));
        // Loss: sum of outputs times fixed weights.
        let weights = DMatrix::from_fn(2, 9, |_, _| rng.random_range(-1.0f32..1.0));
        let loss = |net: &mut Mlp| net.forward(&input).component_mul(&weights).sum();
        loss(&mut net);
        net.backward(&weights);
        let analytic = net.layers[1].grad_weight.clone();
        let h = 1e-2;
        for (r, c) in [(0, 0), (3, 4), (5, 6)] {
            let mut plus = net.clone();
            plus.layers[1].weight[(r, c)] += h;
            let mut minus = net.clone();
            minus.layers[1].weight[(r, c)] -= h;
            let numeric = (loss(&mut plus) - loss(&mut minus)) / (2.0 * h);
            assert!((numeric - analytic[(r, c)]).abs() < 1e-2, "{numeric} vs {}", analytic[(r, c)]);
        }
        let bias_numeric = {
            let mut plus = net.clone();
            plus.layers[0].bias[2] += h;
            let mut minus = net.clone();
            minus.layers[0].bias[2] -= h;
            (loss(&mut plus) - loss(&mut minus)) / (2.0 * h)
        };
        assert!((bias_numeric - net.layers[0].grad_bias[2]).abs() < 1e-2);
    }

    #[test]
    fn input_gradient_and_tanh_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut net = Mlp::new(&[3, 8, 2], &mut rng).with_tanh_output().with_tanh_hidden();
        let input = DMatrix::from_fn(3, 5, |_, _| rng.random_range(-1.0f32..1.0));
        let weights = DMatrix::from_fn(2, 5, |_, _| rng.random_range(-1.0f32..1.0));
        net.forward(&input);
        net.backward(&weights);
        let analytic = net.input_gradient()[(1, 2)];
        let h = 1e-2;
        let value = |delta: f32| {
            let mut x = input.clone();
            x[(1, 2)] += delta;
            net.clone().forward(&x).component_mul(&weights).sum()
        };
        let numeric = (value(h) - value(-h)) / (2.0 * h);
        assert!((numeric - analytic).abs() < 1e-2, "{numeric} vs {analytic}");
        assert!(net.predict(&[0.3, -0.2, 0.9]).iter().all(|v| v.abs() < 1.0));
    }

    #[test]
    fn adam_fits_a_linear_map() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut net = Mlp::new(&[2, 16, 1], &mut rng);
        let mut adam = Adam::new(1e-2);
        let input = DMatrix::from_fn(2, 64, |_, _| rng.random_range(-1.0f32..1.0));
        let target = DMatrix::from_fn(1, 64, |_, c| 2.0 * input[(0, c)] - input[(1, c)]);
        let mut mse = f32::INFINITY;
        for _ in 0..500 {
            let out = net.forward(&input).clone();
            let diff = &out - &target;
            mse = diff.norm_squared() / 64.0;
            net.backward(&(diff * (2.0 / 64.0)));
            net.adam_step(&mut adam);
        }
        assert!(mse < 1e-3, "mse {mse}");
        let single = net.predict(&[input[(0, 3)], input[(1, 3)]])[0];
        assert!((single - net.forward(&input)[(0, 3)]).abs() < 1e-5);
    }

    #[test]
    fn parameters_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let net = Mlp::new(&[4, 5, 2], &mut rng);
        let back = Mlp::from_parameters(&net.parameters()).unwrap();
        assert_eq!(back.predict(&[0.1, 0.2, -0.3, 0.4]), net.predict(&[0.1, 0.2, -0.3, 0.4]));
    }

    #[test]
    fn weight_decay_pulls_parameters_towards_zero_and_none_leaves_them() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let start = Mlp::new(&[3, 4, 2], &mut rng);
        let input = DMatrix::from_fn(3, 8, |_, _| rng.random_range(-1.0f32..1.0));
        // A zero loss gradient: only the penalty moves anything.
        let step = |adam: &mut Adam| {
            let mut net = start.clone();
            net.forward(&input);
            net.backward(&DMatrix::zeros(2, 8));
            net.adam_step(adam);
            net
        };
        let plain = step(&mut Adam::new(1e-2));
        assert_eq!(plain.parameters(), start.parameters());
        // Adam's first step moves each parameter by the rate against its gradient's sign; the
        // penalty's gradient is decay · θ, so every parameter ends 0.01 nearer zero.
        let decayed = step(&mut Adam::new(1e-2).with_weight_decay(0.5));
        for ((_, w0, b0), (_, w1, b1)) in start.parameters().iter().zip(&decayed.parameters()) {
            for (before, after) in w0.iter().chain(b0).zip(w1.iter().chain(b1)) {
                assert!((after - (before - 1e-2 * before.signum())).abs() < 1e-5, "{before} -> {after}");
            }
        }
    }

    #[test]
    fn an_adam_without_decay_serializes_as_before() {
        let json = serde_json::to_string(&Adam::new(1e-3)).unwrap();
        assert!(!json.contains("weight_decay"), "{json}");
        let old: Adam =
            serde_json::from_str(r#"{"learning_rate":0.001,"beta1":0.9,"beta2":0.999,"epsilon":1e-8,"step":7}"#)
                .unwrap();
        assert_eq!(old.weight_decay, 0.0);
        let decayed = Adam::new(1e-3).with_weight_decay(0.01);
        let back: Adam = serde_json::from_str(&serde_json::to_string(&decayed).unwrap()).unwrap();
        assert_eq!(back, decayed);
    }
}

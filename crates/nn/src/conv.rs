//! A small convolutional network for image-like inputs (depth patches): a trunk of 2-D
//! convolutions (stride, zero padding), ReLUs and 2×2 max pools, flattened into the crate's
//! [`Mlp`] as the dense head, trained with binary cross-entropy on logits and the crate's
//! [`Adam`].
//!
//! Convolutions run as im2col + one nalgebra sgemm per layer over the whole batch. Layout: an
//! activation is a `channels × (batch · height · width)` matrix, so in memory it is NHWC — the
//! samples laid end to end, each row-major with channels fastest (a one-channel batch is just
//! the images one after another). Flattening a sample is then free: its `height · width ·
//! channels` values are already contiguous, and the matrix reinterpreted as `features × batch`
//! is the head's input. Checkpoints store PyTorch's layouts (`[out, in, kh, kw]` kernels, a
//! CHW-ordered flatten), so a `torch.nn.Sequential` of the same architecture loads them.

use crate::error::NnError;
use crate::mlp::{Adam, Mlp, Network, ParamVector};
use crate::safetensors::{Tensor, TensorData, from_safetensors, to_safetensors};
use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::BTreeMap;
use std::path::Path;

/// One layer of a [`Cnn`]'s convolutional trunk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ConvLayer {
    /// A 2-D convolution (cross-correlation, as PyTorch's `nn.Conv2d`) with a square kernel and
    /// zero padding on every side.
    Conv {
        /// Output channels.
        out_channels: usize,
        /// Kernel side (pixels).
        kernel: usize,
        /// Step between output positions (pixels).
        stride: usize,
        /// Zero rows/columns added on each side (pixels).
        padding: usize,
    },
    /// Elementwise `max(x, 0)`.
    Relu,
    /// 2×2 max pooling with stride 2; an odd last row or column is dropped (PyTorch's floor
    /// mode).
    MaxPool2,
}

/// The architecture of a [`Cnn`].
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CnnConfig {
    /// Input channels.
    pub channels: usize,
    /// Input height (pixels).
    pub height: usize,
    /// Input width (pixels).
    pub width: usize,
    /// The convolutional trunk, in order.
    pub trunk: Vec<ConvLayer>,
    /// Hidden sizes of the dense head (ReLU after each); the flattened trunk output comes first.
    pub hidden: Vec<usize>,
    /// Outputs (logits).
    pub outputs: usize,
}

impl CnnConfig {
    /// The grasp-quality network for a one-channel `side × side` patch: conv 3×3 → 8, ReLU,
    /// pool, conv 3×3 → 16, ReLU, pool, dense 64, ReLU, one logit (for 32×32: 16·8·8 = 1024
    /// features, 67 k parameters).
    pub fn grasp_quality(side: usize) -> Self {
        let conv = |out_channels| ConvLayer::Conv { out_channels, kernel: 3, stride: 1, padding: 1 };
        Self {
            channels: 1,
            height: side,
            width: side,
            trunk: vec![conv(8), ConvLayer::Relu, ConvLayer::MaxPool2, conv(16), ConvLayer::Relu, ConvLayer::MaxPool2],
            hidden: vec![64],
            outputs: 1,
        }
    }

    /// `(channels, height, width)` of the input and after every trunk layer; an error names the
    /// first layer that does not fit.
    pub fn shapes(&self) -> Result<Vec<[usize; 3]>, NnError> {
        let bad = |name, message: String| Err(NnError::Parameter { name, message });
        if self.channels == 0 || self.height == 0 || self.width == 0 {
            return bad("input", format!("{} × {} × {} has no values", self.channels, self.height, self.width));
        }
        if self.outputs == 0 || self.hidden.contains(&0) {
            return bad("hidden", "dense layers need at least one unit".into());
        }
        let mut shapes = vec![[self.channels, self.height, self.width]];
        for (i, layer) in self.trunk.iter().enumerate() {
            let [c, h, w] = shapes[shapes.len() - 1];
            let next = match *layer {
                ConvLayer::Conv { out_channels, kernel, stride, padding } => {
                    if out_channels == 0 || kernel == 0 || stride == 0 {
                        return bad(
                            "trunk",
                            format!("layer {i}: out_channels, kernel and stride must be ≥ 1, got {layer:?}"),
                        );
                    }
                    let (ph, pw) = (h + 2 * padding, w + 2 * padding);
                    if ph < kernel || pw < kernel || padding >= kernel {
                        return bad(
                            "trunk",
                            format!("layer {i}: kernel {kernel} with padding {padding} does not fit {h} × {w}"),
                        );
                    }
                    [out_channels, (ph - kernel) / stride + 1, (pw - kernel) / stride + 1]
                }
                ConvLayer::Relu => [c, h, w],
                ConvLayer::MaxPool2 => {
                    if h < 2 || w < 2 {
                        return bad("trunk", format!("layer {i}: cannot 2×2-pool a {h} × {w} map"));
                    }
                    [c, h / 2, w / 2]
                }
            };
            shapes.push(next);
        }
        Ok(shapes)
    }
}

/// A convolution's geometry and where its parameters sit in the trunk's parameter vector.
#[derive(Debug, Clone, PartialEq)]
struct ConvGeometry {
    input: [usize; 3],
    output: [usize; 3],
    kernel: usize,
    stride: usize,
    padding: usize,
    /// Offset of the `out × (kernel² · in)` weight (column-major, columns ordered `(ky, kx, ci)`
    /// with `ci` fastest — the order im2col writes) and of the bias that follows it.
    weight_offset: usize,
    bias_offset: usize,
}

impl ConvGeometry {
    fn patch_len(&self) -> usize {
        self.kernel * self.kernel * self.input[0]
    }

    /// Fills `col` (`kernel² · in × batch · out_h · out_w`) with the input patch under every
    /// output position, zeros where the kernel overhangs the padded border.
    fn im2col(&self, input: &[f32], batch: usize, col: &mut DMatrix<f32>) {
        let [cin, h, w] = self.input;
        let [_, oh, ow] = self.output;
        let (k, s, p) = (self.kernel, self.stride, self.padding);
        let rows = self.patch_len();
        let data = sized(col, rows, batch * oh * ow).as_mut_slice();
        for b in 0..batch {
            for oy in 0..oh {
                for ox in 0..ow {
                    let j = (b * oh + oy) * ow + ox;
                    let column = &mut data[j * rows..(j + 1) * rows];
                    for ky in 0..k {
                        let iy = (oy * s + ky) as isize - p as isize;
                        for kx in 0..k {
                            let ix = (ox * s + kx) as isize - p as isize;
                            let dst = &mut column[(ky * k + kx) * cin..(ky * k + kx + 1) * cin];
                            if iy < 0 || ix < 0 || iy as usize >= h || ix as usize >= w {
                                dst.fill(0.0);
                            } else {
                                let src = ((b * h + iy as usize) * w + ix as usize) * cin;
                                dst.copy_from_slice(&input[src..src + cin]);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The adjoint of [`im2col`](Self::im2col): sums every patch gradient back into the input
    /// positions it was read from.
    fn col2im(&self, col: &DMatrix<f32>, batch: usize, grad_input: &mut [f32]) {
        let [cin, h, w] = self.input;
        let [_, oh, ow] = self.output;
        let (k, s, p) = (self.kernel, self.stride, self.padding);
        let rows = self.patch_len();
        grad_input.fill(0.0);
        let data = col.as_slice();
        for b in 0..batch {
            for oy in 0..oh {
                for ox in 0..ow {
                    let j = (b * oh + oy) * ow + ox;
                    let column = &data[j * rows..(j + 1) * rows];
                    for ky in 0..k {
                        let iy = (oy * s + ky) as isize - p as isize;
                        if iy < 0 || iy as usize >= h {
                            continue;
                        }
                        for kx in 0..k {
                            let ix = (ox * s + kx) as isize - p as isize;
                            if ix < 0 || ix as usize >= w {
                                continue;
                            }
                            let dst = ((b * h + iy as usize) * w + ix as usize) * cin;
                            let src = &column[(ky * k + kx) * cin..(ky * k + kx + 1) * cin];
                            for (g, v) in grad_input[dst..dst + cin].iter_mut().zip(src) {
                                *g += v;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A trunk layer with its training caches.
#[derive(Debug, Clone, PartialEq)]
enum TrunkLayer {
    Conv {
        geometry: ConvGeometry,
        /// im2col of the last forward input, its transpose, and scratch for `Wᵀ` and `dL/dcol`.
        col: DMatrix<f32>,
        col_t: DMatrix<f32>,
        weight_t: DMatrix<f32>,
        grad_col: DMatrix<f32>,
    },
    Relu,
    MaxPool2 {
        input: [usize; 3],
        /// For every output value, the index of the input value that won.
        argmax: Vec<usize>,
    },
}

/// A convolutional network: a trunk of [`ConvLayer`]s, then the flattened features through an
/// [`Mlp`] head (ReLU between its layers, linear output — logits).
///
/// Parameters are initialized from a seed with He (Kaiming) normal weights, `N(0, 2 / fan_in)`,
/// and zero biases; the last dense layer uses `N(0, 1 / fan_in)` because no ReLU follows it.
/// The same seed and the same batches give the same bytes of weights.
///
/// ```
/// use ferrobot_nn::{Adam, Cnn, CnnConfig};
///
/// let mut net = Cnn::new(&CnnConfig::grasp_quality(32), 0)?;
/// let patches = vec![0.5f32; 4 * 32 * 32]; // four 32 × 32 one-channel images
/// let mut adam = Adam::new(1e-3);
/// let loss = net.train_bce(&patches, &[1.0, 0.0, 0.0, 1.0], &mut adam)?;
/// assert!(loss > 0.0);
/// assert_eq!(net.predict(&patches, 4)?.len(), 4); // one logit each
/// # Ok::<(), ferrobot_nn::NnError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Cnn {
    config: CnnConfig,
    shapes: Vec<[usize; 3]>,
    layers: Vec<TrunkLayer>,
    /// Every convolution's weight and bias with their gradients and Adam moments.
    params: ParamVector,
    head: Mlp,
    /// `activations[i]`: the input of trunk layer `i` in the last forward pass (NHWC); the last
    /// entry is the flattened head input (`features × batch`).
    activations: Vec<DMatrix<f32>>,
    /// `dL/d(activations[i])` of the last backward pass.
    grads: Vec<DMatrix<f32>>,
    batch: usize,
}

impl Cnn {
    /// A network with architecture `config`, initialized from `seed`.
    pub fn new(config: &CnnConfig, seed: u64) -> Result<Self, NnError> {
        let shapes = config.shapes()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut values = Vec::new();
        let mut layers = Vec::new();
        for (i, layer) in config.trunk.iter().enumerate() {
            layers.push(match *layer {
                ConvLayer::Conv { kernel, stride, padding, .. } => {
                    let geometry = ConvGeometry {
                        input: shapes[i],
                        output: shapes[i + 1],
                        kernel,
                        stride,
                        padding,
                        weight_offset: values.len(),
                        bias_offset: values.len() + shapes[i + 1][0] * kernel * kernel * shapes[i][0],
                    };
                    let fan_in = geometry.patch_len();
                    values.extend(he_normal(&mut rng, fan_in, 2.0, shapes[i + 1][0] * fan_in));
                    values.extend(std::iter::repeat_n(0.0, shapes[i + 1][0]));
                    TrunkLayer::Conv {
                        geometry,
                        col: DMatrix::zeros(0, 0),
                        col_t: DMatrix::zeros(0, 0),
                        weight_t: DMatrix::zeros(0, 0),
                        grad_col: DMatrix::zeros(0, 0),
                    }
                }
                ConvLayer::Relu => TrunkLayer::Relu,
                ConvLayer::MaxPool2 => TrunkLayer::MaxPool2 { input: shapes[i], argmax: Vec::new() },
            });
        }
        let [c, h, w] = shapes[shapes.len() - 1];
        let mut sizes = vec![c * h * w];
        sizes.extend(&config.hidden);
        sizes.push(config.outputs);
        let parameters: Vec<_> = sizes
            .windows(2)
            .enumerate()
            .map(|(i, pair)| {
                let gain = if i + 2 == sizes.len() { 1.0 } else { 2.0 };
                (vec![pair[1], pair[0]], he_normal(&mut rng, pair[0], gain, pair[0] * pair[1]), vec![0.0; pair[1]])
            })
            .collect();
        let head = Mlp::from_parameters(&parameters)
            .ok_or_else(|| NnError::Parameter { name: "hidden", message: "dense sizes do not chain".into() })?;
        Ok(Self {
            config: config.clone(),
            shapes,
            layers,
            params: ParamVector::new(values),
            head,
            activations: Vec::new(),
            grads: Vec::new(),
            batch: 0,
        })
    }

    /// The architecture.
    pub fn config(&self) -> &CnnConfig {
        &self.config
    }

    /// Values per input sample (`channels · height · width`).
    pub fn input_len(&self) -> usize {
        self.config.channels * self.config.height * self.config.width
    }

    /// Number of trainable parameters.
    pub fn parameter_count(&self) -> usize {
        self.params.value.len() + self.head.parameters().iter().map(|(_, w, b)| w.len() + b.len()).sum::<usize>()
    }

    fn ensure_buffers(&mut self, batch: usize) {
        if self.batch == batch && !self.activations.is_empty() {
            return;
        }
        self.batch = batch;
        self.activations = self.shapes.iter().map(|&[c, h, w]| DMatrix::zeros(c, batch * h * w)).collect();
        self.grads = self.activations.clone();
    }

    /// Forward pass over `batch` samples laid end to end (each `height × width × channels`,
    /// channels fastest), keeping what [`backward`](Self::backward) needs. Returns the logits,
    /// `outputs` per sample, sample after sample.
    pub fn forward(&mut self, input: &[f32], batch: usize) -> Result<&[f32], NnError> {
        if batch == 0 || input.len() != batch * self.input_len() {
            return Err(NnError::Parameter {
                name: "input",
                message: format!(
                    "{} values for a batch of {batch} samples of {} (need a non-empty batch)",
                    input.len(),
                    self.input_len()
                ),
            });
        }
        self.ensure_buffers(batch);
        self.activations[0].as_mut_slice().copy_from_slice(input);
        for i in 0..self.layers.len() {
            let (before, after) = self.activations.split_at_mut(i + 1);
            let (x, y) = (&before[i], &mut after[0]);
            match &mut self.layers[i] {
                TrunkLayer::Conv { geometry, col, .. } => {
                    geometry.im2col(x.as_slice(), batch, col);
                    let out_channels = geometry.output[0];
                    let values = &self.params.value;
                    let weight = DMatrixView::from_slice(
                        &values[geometry.weight_offset..geometry.bias_offset],
                        out_channels,
                        geometry.patch_len(),
                    );
                    y.gemm(1.0, &weight, col, 0.0);
                    let bias = &values[geometry.bias_offset..geometry.bias_offset + out_channels];
                    for column in y.as_mut_slice().chunks_exact_mut(out_channels) {
                        for (v, b) in column.iter_mut().zip(bias) {
                            *v += b;
                        }
                    }
                }
                TrunkLayer::Relu => {
                    y.zip_apply(x, |out, v| *out = v.max(0.0));
                }
                TrunkLayer::MaxPool2 { input: [c, h, w], argmax } => {
                    let (c, h, w) = (*c, *h, *w);
                    let (oh, ow) = (h / 2, w / 2);
                    argmax.resize(batch * oh * ow * c, 0);
                    let (xs, ys) = (x.as_slice(), y.as_mut_slice());
                    for b in 0..batch {
                        for oy in 0..oh {
                            for ox in 0..ow {
                                let o = ((b * oh + oy) * ow + ox) * c;
                                let corner = ((b * h + 2 * oy) * w + 2 * ox) * c;
                                for ci in 0..c {
                                    let mut best = corner + ci;
                                    for candidate in [corner + c + ci, corner + w * c + ci, corner + (w + 1) * c + ci] {
                                        // Strictly greater: the first maximum wins ties, as PyTorch.
                                        if xs[candidate] > xs[best] {
                                            best = candidate;
                                        }
                                    }
                                    ys[o + ci] = xs[best];
                                    argmax[o + ci] = best;
                                }
                            }
                        }
                    }
                }
            }
        }
        let last = &self.activations[self.layers.len()];
        let flat = DMatrixView::from_slice(last.as_slice(), last.len() / batch, batch).into_owned();
        Ok(self.head.forward(&flat).as_slice())
    }

    /// Backpropagates `dL/d(logits)` of the last [`forward`](Self::forward) (same layout as the
    /// logits), storing every parameter gradient and the input gradient.
    pub fn backward(&mut self, grad_logits: &[f32]) -> Result<(), NnError> {
        self.backward_with(grad_logits, true)
    }

    /// [`backward`](Self::backward), skipping the first layer's input gradient unless
    /// `input_gradient` (training never needs it, and for a convolution it is a gemm and a
    /// col2im over the largest activation).
    fn backward_with(&mut self, grad_logits: &[f32], input_gradient: bool) -> Result<(), NnError> {
        let batch = self.batch;
        if batch == 0 || grad_logits.len() != batch * self.config.outputs {
            return Err(NnError::Parameter {
                name: "grad_logits",
                message: format!(
                    "{} values after a forward pass over {batch} samples of {} outputs",
                    grad_logits.len(),
                    self.config.outputs
                ),
            });
        }
        self.head.backward(&DMatrix::from_column_slice(self.config.outputs, batch, grad_logits));
        let n = self.layers.len();
        self.grads[n].as_mut_slice().copy_from_slice(self.head.input_gradient().as_slice());
        for i in (0..n).rev() {
            let (before, after) = self.grads.split_at_mut(i + 1);
            let (grad_in, grad_out) = (&mut before[i], &after[0]);
            match &mut self.layers[i] {
                TrunkLayer::Conv { geometry, col, col_t, weight_t, grad_col } => {
                    let out_channels = geometry.output[0];
                    let rows = geometry.patch_len();
                    // dL/dW = G · colᵀ (nalgebra's fast gemm needs the transpose spelled out).
                    col.transpose_to(sized(col_t, col.ncols(), rows));
                    {
                        let grad = &mut self.params.grad[geometry.weight_offset..geometry.bias_offset];
                        let mut grad_weight = DMatrixViewMut::from_slice(grad, out_channels, rows);
                        grad_weight.gemm(1.0, grad_out, col_t, 0.0);
                    }
                    let grad_bias = &mut self.params.grad[geometry.bias_offset..geometry.bias_offset + out_channels];
                    grad_bias.fill(0.0);
                    for column in grad_out.as_slice().chunks_exact(out_channels) {
                        for (g, v) in grad_bias.iter_mut().zip(column) {
                            *g += v;
                        }
                    }
                    if i == 0 && !input_gradient {
                        continue;
                    }
                    // dL/dcol = Wᵀ · G, then scattered back onto the input.
                    let weight = DMatrixView::from_slice(
                        &self.params.value[geometry.weight_offset..geometry.bias_offset],
                        out_channels,
                        rows,
                    );
                    weight.transpose_to(sized(weight_t, rows, out_channels));
                    sized(grad_col, rows, grad_out.ncols()).gemm(1.0, weight_t, grad_out, 0.0);
                    geometry.col2im(grad_col, batch, grad_in.as_mut_slice());
                }
                TrunkLayer::Relu => {
                    let output = &self.activations[i + 1];
                    grad_in.copy_from(grad_out);
                    grad_in.zip_apply(output, |g, y| {
                        if y <= 0.0 {
                            *g = 0.0;
                        }
                    });
                }
                TrunkLayer::MaxPool2 { argmax, .. } => {
                    let g = grad_in.as_mut_slice();
                    g.fill(0.0);
                    for (&index, v) in argmax.iter().zip(grad_out.as_slice()) {
                        g[index] += v;
                    }
                }
            }
        }
        Ok(())
    }

    /// `dL/d(input)` of the last [`backward`](Self::backward), in the input's layout.
    pub fn input_gradient(&self) -> &[f32] {
        self.grads.first().map_or(&[], |g| g.as_slice())
    }

    /// One Adam step over every parameter with the stored gradients (one optimizer step for the
    /// whole network: `adam`'s step count advances by one).
    pub fn adam_step(&mut self, adam: &mut Adam) {
        // The trunk and the head share the hyperparameters and the step count, exactly as one
        // torch.optim.Adam over all parameters would.
        let mut trunk_adam = adam.clone();
        self.params.adam_step(&mut trunk_adam);
        self.head.adam_step(adam);
    }

    /// One training step on a batch with 0/1 `labels` (one per output value): forward, mean
    /// binary cross-entropy on the logits, backward, Adam. Returns the loss before the step.
    /// (It does not compute [`input_gradient`](Self::input_gradient) when the first layer is a
    /// convolution.)
    pub fn train_bce(&mut self, input: &[f32], labels: &[f32], adam: &mut Adam) -> Result<f32, NnError> {
        let batch = input.len() / self.input_len().max(1);
        let logits = self.forward(input, batch)?;
        if labels.len() != logits.len() {
            return Err(NnError::Parameter {
                name: "labels",
                message: format!("{} labels for {} logits", labels.len(), logits.len()),
            });
        }
        let (loss, grad) = bce_with_logits(logits, labels);
        self.backward_with(&grad, false)?;
        self.adam_step(adam);
        Ok(loss)
    }

    /// Logits for `batch` samples (a forward pass without the need for a backward).
    pub fn predict(&mut self, input: &[f32], batch: usize) -> Result<Vec<f32>, NnError> {
        Ok(self.forward(input, batch)?.to_vec())
    }

    /// The parameters in PyTorch's `state_dict` naming and layout: `trunk.{i}.weight`
    /// (`[out, in, kh, kw]`), `trunk.{i}.bias`, `head.{j}.weight` (`[out, in]`, the first with
    /// inputs in CHW order as `nn.Flatten` gives them), `head.{j}.bias`.
    pub fn tensors(&self) -> BTreeMap<String, Tensor> {
        let mut tensors = BTreeMap::new();
        for (i, layer) in self.layers.iter().enumerate() {
            if let TrunkLayer::Conv { geometry: g, .. } = layer {
                let ([cin, ..], [cout, ..], k) = (g.input, g.output, g.kernel);
                let weight = &self.params.value[g.weight_offset..g.bias_offset];
                let mut torch = vec![0.0; weight.len()];
                for o in 0..cout {
                    for ci in 0..cin {
                        for ky in 0..k {
                            for kx in 0..k {
                                torch[((o * cin + ci) * k + ky) * k + kx] =
                                    weight[o + cout * ((ky * k + kx) * cin + ci)];
                            }
                        }
                    }
                }
                tensors.insert(
                    format!("trunk.{i}.weight"),
                    Tensor { shape: vec![cout, cin, k, k], data: TensorData::F32(torch) },
                );
                tensors.insert(
                    format!("trunk.{i}.bias"),
                    Tensor {
                        shape: vec![cout],
                        data: TensorData::F32(self.params.value[g.bias_offset..g.bias_offset + cout].to_vec()),
                    },
                );
            }
        }
        let order = self.flatten_order();
        for (j, (shape, mut weight, bias)) in self.head.parameters().into_iter().enumerate() {
            if j == 0 {
                // Row-major `[out, in]`: permute every row's inputs from HWC to CHW.
                let inputs = shape[1];
                let mut permuted = vec![0.0; weight.len()];
                for (row, out) in weight.chunks_exact(inputs).zip(permuted.chunks_exact_mut(inputs)) {
                    for (hwc, &chw) in order.iter().enumerate() {
                        out[chw] = row[hwc];
                    }
                }
                weight = permuted;
            }
            tensors.insert(format!("head.{j}.weight"), Tensor { shape: shape.clone(), data: TensorData::F32(weight) });
            tensors.insert(format!("head.{j}.bias"), Tensor { shape: vec![shape[0]], data: TensorData::F32(bias) });
        }
        tensors
    }

    /// `order[hwc] = chw`: where each of this crate's flattened features sits in PyTorch's.
    fn flatten_order(&self) -> Vec<usize> {
        let [c, h, w] = self.shapes[self.shapes.len() - 1];
        let mut order = Vec::with_capacity(c * h * w);
        for y in 0..h {
            for x in 0..w {
                for ci in 0..c {
                    order.push((ci * h + y) * w + x);
                }
            }
        }
        order
    }

    /// The network as safetensors bytes: [`tensors`](Self::tensors) plus the architecture as
    /// JSON under the metadata key `config`.
    pub fn to_safetensors(&self) -> Vec<u8> {
        let config = serde_json::to_string(&self.config).unwrap_or_default();
        let metadata = BTreeMap::from([("config".to_string(), config), ("format".to_string(), "ferrobot-cnn".into())]);
        to_safetensors(&self.tensors(), &metadata)
    }

    /// Rebuilds a network from [`to_safetensors`](Self::to_safetensors) bytes (`path` names the
    /// input in errors). Optimizer moments are not stored: a loaded network is for inference or
    /// fine-tuning from fresh moments.
    pub fn from_safetensors(bytes: &[u8], path: &Path) -> Result<Self, NnError> {
        let bad = |message: String| NnError::Parse { path: path.to_path_buf(), line: 1, message };
        let (tensors, metadata) = from_safetensors(bytes, path)?;
        let config: CnnConfig = serde_json::from_str(
            metadata.get("config").ok_or_else(|| bad("no `config` metadata: not a ferrobot CNN".into()))?,
        )
        .map_err(|e| bad(format!("`config` metadata: {e}")))?;
        let mut net = Cnn::new(&config, 0)?;
        let get = |name: &str, shape: &[usize]| -> Result<Vec<f32>, NnError> {
            match tensors.get(name) {
                Some(Tensor { shape: s, data: TensorData::F32(v) }) if s == shape => Ok(v.clone()),
                Some(t) => Err(bad(format!("tensor `{name}` has shape {:?}, expected F32 {shape:?}", t.shape))),
                None => Err(bad(format!("tensor `{name}` is missing"))),
            }
        };
        for (i, layer) in net.layers.iter().enumerate() {
            if let TrunkLayer::Conv { geometry: g, .. } = layer {
                let ([cin, ..], [cout, ..], k) = (g.input, g.output, g.kernel);
                let torch = get(&format!("trunk.{i}.weight"), &[cout, cin, k, k])?;
                let weight = &mut net.params.value[g.weight_offset..g.bias_offset];
                for o in 0..cout {
                    for ci in 0..cin {
                        for ky in 0..k {
                            for kx in 0..k {
                                weight[o + cout * ((ky * k + kx) * cin + ci)] =
                                    torch[((o * cin + ci) * k + ky) * k + kx];
                            }
                        }
                    }
                }
                let bias = get(&format!("trunk.{i}.bias"), &[cout])?;
                net.params.value[g.bias_offset..g.bias_offset + cout].copy_from_slice(&bias);
            }
        }
        let order = net.flatten_order();
        let mut parameters = Vec::new();
        for (j, (shape, _, _)) in net.head.parameters().into_iter().enumerate() {
            let mut weight = get(&format!("head.{j}.weight"), &shape)?;
            if j == 0 {
                let inputs = shape[1];
                let mut unpermuted = vec![0.0; weight.len()];
                for (row, out) in weight.chunks_exact(inputs).zip(unpermuted.chunks_exact_mut(inputs)) {
                    for (hwc, &chw) in order.iter().enumerate() {
                        out[hwc] = row[chw];
                    }
                }
                weight = unpermuted;
            }
            let bias = get(&format!("head.{j}.bias"), &[shape[0]])?;
            parameters.push((shape, weight, bias));
        }
        net.head = Mlp::from_parameters(&parameters).ok_or_else(|| bad("dense sizes do not chain".into()))?;
        Ok(net)
    }

    /// Writes [`to_safetensors`](Self::to_safetensors) to `path`.
    pub fn save(&self, path: &Path) -> Result<(), NnError> {
        std::fs::write(path, self.to_safetensors()).map_err(|source| NnError::Io { path: path.to_path_buf(), source })
    }

    /// Reads a network written by [`save`](Self::save).
    pub fn load(path: &Path) -> Result<Self, NnError> {
        let bytes = std::fs::read(path).map_err(|source| NnError::Io { path: path.to_path_buf(), source })?;
        Self::from_safetensors(&bytes, path)
    }
}

/// `m`, reallocated as `rows × cols` zeros if it has another shape (scratch reused across
/// steps of the same batch size).
fn sized(m: &mut DMatrix<f32>, rows: usize, cols: usize) -> &mut DMatrix<f32> {
    if m.shape() != (rows, cols) {
        *m = DMatrix::zeros(rows, cols);
    }
    m
}

/// `count` draws from `N(0, gain / fan_in)` (He/Kaiming normal for gain 2).
fn he_normal(rng: &mut ChaCha8Rng, fan_in: usize, gain: f32, count: usize) -> Vec<f32> {
    let std = (gain / fan_in.max(1) as f32).sqrt();
    (0..count)
        .map(|_| {
            let z: f32 = StandardNormal.sample(rng);
            std * z
        })
        .collect()
}

/// Mean binary cross-entropy of `logits` against 0/1 `labels` (PyTorch's
/// `BCEWithLogitsLoss`), computed stably as `max(z, 0) − z·y + ln(1 + e^−|z|)`, and its gradient
/// with respect to each logit, `(σ(z) − y) / n`.
pub fn bce_with_logits(logits: &[f32], labels: &[f32]) -> (f32, Vec<f32>) {
    let n = logits.len().max(1) as f64;
    let mut loss = 0.0f64;
    let grad = logits
        .iter()
        .zip(labels)
        .map(|(&z, &y)| {
            let (z, y) = (f64::from(z), f64::from(y));
            loss += z.max(0.0) - z * y + (-z.abs()).exp().ln_1p();
            ((sigmoid(z) - y) / n) as f32
        })
        .collect();
    ((loss / n) as f32, grad)
}

/// The logistic function, without overflow for large |z|.
fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn small_config() -> CnnConfig {
        CnnConfig {
            channels: 2,
            height: 7,
            width: 6,
            trunk: vec![
                ConvLayer::Conv { out_channels: 3, kernel: 3, stride: 1, padding: 1 },
                ConvLayer::Relu,
                ConvLayer::MaxPool2,
                ConvLayer::Conv { out_channels: 4, kernel: 2, stride: 2, padding: 1 },
            ],
            hidden: vec![5],
            outputs: 2,
        }
    }

    /// A loss linear in the logits, `Σ c·z`, whose gradient is `c`: every layer's gradient can
    /// then be compared with central differences of the whole network.
    fn linear_loss(net: &mut Cnn, input: &[f32], batch: usize, weights: &[f32]) -> f64 {
        net.forward(input, batch).unwrap().iter().zip(weights).map(|(z, c)| f64::from(*z) * f64::from(*c)).sum()
    }

    fn assert_close(numeric: f64, analytic: f64, what: &str) {
        let scale = numeric.abs().max(analytic.abs()).max(1e-2);
        assert!((numeric - analytic).abs() / scale < 1e-3, "{what}: numeric {numeric} vs analytic {analytic}");
    }

    fn setup(seed: u64) -> (Cnn, Vec<f32>, Vec<f32>, usize) {
        let mut net = Cnn::new(&small_config(), seed).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
        let batch = 3;
        let input: Vec<f32> = (0..batch * net.input_len()).map(|_| rng.random_range(-1.0..1.0)).collect();
        let weights: Vec<f32> = (0..batch * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
        linear_loss(&mut net, &input, batch, &weights);
        net.backward(&weights).unwrap();
        (net, input, weights, batch)
    }

    /// Central difference of the linear loss in one coordinate chosen by `poke`, with a step
    /// small enough that no ReLU or max-pool switches inside it.
    fn numeric(
        net: &Cnn,
        input: &[f32],
        batch: usize,
        weights: &[f32],
        poke: impl Fn(&mut Cnn, &mut [f32], f32),
    ) -> f64 {
        let at = |h: f32| {
            let mut n = net.clone();
            let mut x = input.to_vec();
            poke(&mut n, &mut x, h);
            linear_loss(&mut n, &x, batch, weights)
        };
        // The network is piecewise linear in any one coordinate, so a central difference that
        // straddles no kink is exact up to rounding: halve the step until two agree.
        let mut h = 1e-2f32;
        let mut d1 = (at(h) - at(-h)) / (2.0 * f64::from(h));
        while h > 1e-4 {
            let d2 = (at(h / 2.0) - at(-h / 2.0)) / f64::from(h);
            if (d1 - d2).abs() <= 1e-4 * (1.0 + d1.abs()) {
                return d1;
            }
            (h, d1) = (h / 2.0, d2);
        }
        panic!("no kink-free step down to {h}")
    }

    #[test]
    fn conv_weight_and_bias_gradients_match_finite_differences() {
        let (net, input, weights, batch) = setup(1);
        let convs: Vec<ConvGeometry> = net
            .layers
            .iter()
            .filter_map(|l| if let TrunkLayer::Conv { geometry, .. } = l { Some(geometry.clone()) } else { None })
            .collect();
        assert_eq!(convs.len(), 2);
        for g in &convs {
            for index in [g.weight_offset, g.weight_offset + 7, g.bias_offset - 1, g.bias_offset, g.bias_offset + 2] {
                let n = numeric(&net, &input, batch, &weights, |n, _, h| n.params.value[index] += h);
                assert_close(n, f64::from(net.params.grad[index]), &format!("conv parameter {index}"));
            }
        }
    }

    #[test]
    fn input_gradient_through_conv_and_pool_matches_finite_differences() {
        let (net, input, weights, batch) = setup(2);
        let mut nonzero = 0;
        for index in [0, 5, 17, 40, 83, 100, input.len() - 1] {
            let n = numeric(&net, &input, batch, &weights, |_, x, h| x[index] += h);
            let analytic = f64::from(net.input_gradient()[index]);
            nonzero += usize::from(analytic != 0.0);
            assert_close(n, analytic, &format!("input {index}"));
        }
        assert!(nonzero >= 4, "the check must exercise non-zero gradients");
    }

    #[test]
    fn dense_head_gradients_match_finite_differences() {
        let (net, input, weights, batch) = setup(3);
        // Numeric derivative in every head parameter (weights and biases of both layers).
        let parameters = net.head.parameters();
        let mut numerics = Vec::new();
        for (layer, (_, w, b)) in parameters.iter().enumerate() {
            for index in 0..w.len() + b.len() {
                numerics.push(numeric(&net, &input, batch, &weights, |n, _, h| {
                    let mut p = parameters.clone();
                    if index < w.len() {
                        p[layer].1[index] += h;
                    } else {
                        p[layer].2[index - w.len()] += h;
                    }
                    n.head = Mlp::from_parameters(&p).unwrap();
                }));
            }
        }
        // The head keeps its gradients private to nn.rs; its norm and Adam's first step (which
        // moves every parameter by −lr·sign(g)) expose their size and signs.
        let norm2: f64 = numerics.iter().map(|g| g * g).sum();
        assert_close(norm2, f64::from(net.head.grad_norm_squared()), "head gradient norm²");
        let mut stepped = net.clone();
        stepped.adam_step(&mut Adam::new(1e-3));
        let after: Vec<f32> = stepped
            .head
            .parameters()
            .iter()
            .flat_map(|(_, w, b)| w.iter().chain(b).copied().collect::<Vec<_>>())
            .collect();
        let before: Vec<f32> =
            parameters.iter().flat_map(|(_, w, b)| w.iter().chain(b).copied().collect::<Vec<_>>()).collect();
        let mut checked = 0;
        for ((g, a), b) in numerics.iter().zip(&after).zip(&before) {
            if g.abs() > 1e-3 {
                assert_eq!((a - b).signum(), -(g.signum() as f32), "gradient {g}");
                checked += 1;
            }
        }
        assert!(checked > 20, "{checked} signs checked");
        // The gradient the head hands back to the flattened trunk output.
        let last = net.layers.len();
        for feature in [0, 3, 9, 15] {
            let at = |h: f32| {
                let mut m = net.head.clone();
                let mut flat = DMatrixView::from_slice(net.activations[last].as_slice(), 16, batch).into_owned();
                flat[(feature, 1)] += h;
                m.forward(&flat)
                    .as_slice()
                    .iter()
                    .zip(&weights)
                    .map(|(z, c)| f64::from(*z) * f64::from(*c))
                    .sum::<f64>()
            };
            let n = (at(1e-2) - at(-1e-2)) / 2e-2;
            assert_close(n, f64::from(net.grads[last].as_slice()[16 + feature]), &format!("feature {feature}"));
        }
    }

    #[test]
    fn max_pool_routes_gradient_to_the_winner() {
        let config = CnnConfig {
            channels: 1,
            height: 2,
            width: 3,
            trunk: vec![ConvLayer::MaxPool2],
            hidden: vec![],
            outputs: 1,
        };
        let mut net = Cnn::new(&config, 0).unwrap();
        let input = [0.1, 0.7, 9.0, -0.2, 0.3, 9.0];
        let z = net.forward(&input, 1).unwrap()[0];
        let w = net.head.parameters()[0].1[0];
        assert!((z - w * 0.7).abs() < 1e-6, "pooled 0.7 then scaled: {z}");
        net.backward(&[1.0]).unwrap();
        // Only the winning pixel gets the gradient; the dropped odd column gets none.
        assert_eq!(net.input_gradient(), &[0.0, w, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn bce_matches_its_definition_and_gradient() {
        let (loss, grad) = bce_with_logits(&[0.0, 2.0, -30.0], &[1.0, 0.0, 0.0]);
        let expected = (2f64.ln() + (2.0 + (-2f64).exp().ln_1p()) + (-30f64).exp().ln_1p()) / 3.0;
        assert!((f64::from(loss) - expected).abs() < 1e-6);
        assert!((grad[0] + 0.5 / 3.0).abs() < 1e-7);
        let s = 1.0 / (1.0 + (-2f64).exp());
        assert!((f64::from(grad[1]) - s / 3.0).abs() < 1e-7);
        // A confident correct logit costs (almost) nothing and does not overflow.
        let (big, g) = bce_with_logits(&[1e4], &[1.0]);
        assert!(big.abs() < 1e-6 && g[0].abs() < 1e-6);
    }

    #[test]
    fn bad_shapes_are_errors() {
        let mut config = small_config();
        config.trunk.push(ConvLayer::Conv { out_channels: 1, kernel: 9, stride: 1, padding: 0 });
        assert!(matches!(Cnn::new(&config, 0), Err(NnError::Parameter { name: "trunk", .. })));
        let mut net = Cnn::new(&small_config(), 0).unwrap();
        assert!(matches!(net.forward(&[0.0; 5], 1), Err(NnError::Parameter { name: "input", .. })));
        assert!(net.backward(&[0.0]).is_err());
    }

    /// A naive convolution written from PyTorch's definition, on tensors in PyTorch's layout,
    /// agrees with the loaded network: the im2col path, stride, padding and both layout
    /// conversions are right.
    #[test]
    fn loaded_torch_layout_matches_a_naive_convolution() {
        let config = CnnConfig {
            channels: 2,
            height: 5,
            width: 4,
            trunk: vec![ConvLayer::Conv { out_channels: 3, kernel: 3, stride: 2, padding: 1 }],
            hidden: vec![],
            outputs: 1,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut random = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
        let (kernel, bias, head, head_bias, input) = (random(3 * 2 * 9), random(3), random(18), random(1), random(40));
        let tensor = |shape: Vec<usize>, v: &[f32]| Tensor { shape, data: TensorData::F32(v.to_vec()) };
        let tensors = BTreeMap::from([
            ("trunk.0.weight".to_string(), tensor(vec![3, 2, 3, 3], &kernel)),
            ("trunk.0.bias".to_string(), tensor(vec![3], &bias)),
            ("head.0.weight".to_string(), tensor(vec![1, 18], &head)),
            ("head.0.bias".to_string(), tensor(vec![1], &head_bias)),
        ]);
        let metadata = BTreeMap::from([("config".to_string(), serde_json::to_string(&config).unwrap())]);
        let mut net = Cnn::from_safetensors(&to_safetensors(&tensors, &metadata), Path::new("<test>")).unwrap();
        // input is HWC: value (y, x, c) at (y * 4 + x) * 2 + c.
        let at = |c: usize, y: isize, x: isize| {
            if y < 0 || x < 0 || y >= 5 || x >= 4 { 0.0 } else { input[(y as usize * 4 + x as usize) * 2 + c] }
        };
        let mut logit = head_bias[0];
        for o in 0..3 {
            for y in 0..3 {
                for x in 0..2 {
                    let mut v = bias[o];
                    for c in 0..2 {
                        for ky in 0..3 {
                            for kx in 0..3 {
                                let w = kernel[((o * 2 + c) * 3 + ky) * 3 + kx];
                                v += w * at(c, (2 * y + ky) as isize - 1, (2 * x + kx) as isize - 1);
                            }
                        }
                    }
                    logit += head[(o * 3 + y) * 2 + x] * v; // CHW flatten
                }
            }
        }
        let ours = net.forward(&input, 1).unwrap()[0];
        assert!((ours - logit).abs() < 1e-5, "{ours} vs {logit}");
        // And the bytes survive a round trip.
        assert_eq!(net.tensors(), tensors);
        let back = Cnn::from_safetensors(&net.to_safetensors(), Path::new("<test>")).unwrap();
        assert_eq!(back.tensors(), tensors);
    }

    /// Two blobs: bright in the left half (label 1) or the right half (label 0), at random
    /// positions and brightness; the CNN learns it, and the same seed gives the same weights.
    fn toy_batch(rng: &mut ChaCha8Rng, batch: usize) -> (Vec<f32>, Vec<f32>) {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..batch {
            let left = rng.random_bool(0.5);
            let cx = if left { rng.random_range(0..3) } else { rng.random_range(5..8) };
            let cy = rng.random_range(0..7);
            let level = rng.random_range(0.5..1.5);
            for r in 0..8 {
                for c in 0..8 {
                    let on = (r == cy || r == cy + 1) && c == cx;
                    x.push(if on { level } else { 0.0 } + rng.random_range(-0.1..0.1));
                }
            }
            y.push(f32::from(u8::from(left)));
        }
        (x, y)
    }

    fn toy_net(seed: u64) -> Cnn {
        let config = CnnConfig {
            channels: 1,
            height: 8,
            width: 8,
            trunk: vec![
                ConvLayer::Conv { out_channels: 4, kernel: 3, stride: 1, padding: 1 },
                ConvLayer::Relu,
                ConvLayer::MaxPool2,
            ],
            hidden: vec![8],
            outputs: 1,
        };
        Cnn::new(&config, seed).unwrap()
    }

    #[test]
    fn learns_a_separable_toy_task_deterministically() {
        let train = |seed: u64| {
            let mut net = toy_net(seed);
            let mut adam = Adam::new(1e-2);
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            for _ in 0..150 {
                let (x, y) = toy_batch(&mut rng, 32);
                net.train_bce(&x, &y, &mut adam).unwrap();
            }
            net
        };
        let mut net = train(1);
        let (x, y) = toy_batch(&mut ChaCha8Rng::seed_from_u64(77), 200);
        let logits = net.predict(&x, 200).unwrap();
        let correct = logits.iter().zip(&y).filter(|(z, y)| (**z > 0.0) == (**y > 0.5)).count();
        assert!(correct >= 196, "{correct} / 200 held-out samples right");
        assert_eq!(train(1).to_safetensors(), net.to_safetensors());
        assert_ne!(train(2).to_safetensors(), net.to_safetensors());
        assert_eq!(net.parameter_count(), 4 * 9 + 4 + 64 * 8 + 8 + 8 + 1);
    }
}

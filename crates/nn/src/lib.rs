//! Small neural networks for ferrobot, written out by hand so every byte of a trained network is
//! reproducible from its seed: a multilayer perceptron ([`Mlp`]) and a convolutional network
//! ([`Cnn`]) with hand-written backpropagation, PyTorch's [`Adam`], learning-rate schedules
//! ([`LrSchedule`]) and the safetensors file format ([`to_safetensors`] / [`from_safetensors`]).
//!
//! The reinforcement-learning agents of `ferrobot-learn` use the [`Mlp`] through the [`Network`]
//! trait; perception's grasp ranker is a [`Cnn`].
//!
//! ```
//! use ferrobot_nn::{Adam, Mlp, Network, Tensor, TensorData, from_safetensors, to_safetensors};
//! use nalgebra::DMatrix;
//! use rand::SeedableRng;
//! use std::collections::BTreeMap;
//!
//! // Fit y = 2x on four points with a mean-squared-error loss.
//! let mut net = Mlp::new(&[1, 16, 1], &mut rand_chacha::ChaCha8Rng::seed_from_u64(0));
//! let mut adam = Adam::new(1e-2);
//! let x = DMatrix::from_row_slice(1, 4, &[-1.0, -0.5, 0.5, 1.0]);
//! let y = x.map(|v| 2.0 * v);
//! for _ in 0..500 {
//!     let error = net.forward(&x) - &y;
//!     net.backward(&(error * 0.5)); // dL/d(output) of the mean squared error over 4 samples
//!     net.adam_step(&mut adam);
//! }
//! assert!((net.predict(&[0.5])[0] - 1.0).abs() < 0.1);
//!
//! // Its weights as a safetensors file, read back.
//! let (shape, weight, _bias) = net.parameters().remove(0);
//! let tensors = BTreeMap::from([("0.weight".to_string(), Tensor { shape, data: TensorData::F32(weight) })]);
//! let bytes = to_safetensors(&tensors, &BTreeMap::new());
//! let (read, _metadata) = from_safetensors(&bytes, "net.safetensors".as_ref())?;
//! assert_eq!(read, tensors);
//! # Ok::<(), ferrobot_nn::NnError>(())
//! ```

#![deny(missing_docs)]

mod conv;
mod error;
mod lr;
mod mlp;
mod safetensors;

pub use conv::{Cnn, CnnConfig, ConvLayer, bce_with_logits};
pub use error::NnError;
pub use lr::LrSchedule;
pub use mlp::{Adam, Mlp, Network, ParamVector, time_mlp_step};
pub use safetensors::{SafetensorsContent, Tensor, TensorData, from_safetensors, to_safetensors};

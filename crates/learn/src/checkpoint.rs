//! The files of a run below the algorithms: a network's tensors under Stable-Baselines3's names
//! (the policy checkpoint), and the train state's two files, which every trainer writes with a
//! [`StateWriter`] and reads back with a [`StateReader`] (tensors to `train_state.safetensors`,
//! everything else to `train_state.json`).

use crate::curve::{LearningCurve, write_file};
use crate::error::LearnError;
use ferrobot_env::EnvState;
use ferrobot_nn::{Adam, Mlp};
use ferrobot_nn::{Tensor, TensorData, from_safetensors, to_safetensors};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub(crate) fn io_error(path: &Path) -> impl Fn(std::io::Error) -> LearnError + '_ {
    move |source| LearnError::Io { path: path.to_path_buf(), source }
}

/// Layers saved under `{prefix}.{2i}.weight` / `.bias`, Stable-Baselines3's `nn.Sequential`
/// names (Linear layers at even indices, ReLUs between).
pub(crate) fn insert_network(tensors: &mut BTreeMap<String, Tensor>, prefix: &str, network: &Mlp) {
    for (i, (shape, weight, bias)) in network.parameters().into_iter().enumerate() {
        let name = format!("{prefix}.{}", 2 * i);
        tensors.insert(format!("{name}.bias"), Tensor { shape: vec![shape[0]], data: TensorData::F32(bias) });
        tensors.insert(format!("{name}.weight"), Tensor { shape, data: TensorData::F32(weight) });
    }
}

pub(crate) fn read_network(tensors: &BTreeMap<String, Tensor>, prefix: &str, path: &Path) -> Result<Mlp, LearnError> {
    let mut parameters = Vec::new();
    for i in 0.. {
        let name = format!("{prefix}.{}", 2 * i);
        let (Some(weight), Some(bias)) = (tensors.get(&format!("{name}.weight")), tensors.get(&format!("{name}.bias")))
        else {
            break;
        };
        let (TensorData::F32(w), TensorData::F32(b)) = (&weight.data, &bias.data) else {
            return Err(LearnError::Parse {
                path: path.to_path_buf(),
                line: 1,
                message: format!("{name} must be F32"),
            });
        };
        parameters.push((weight.shape.clone(), w.clone(), b.clone()));
    }
    Mlp::from_parameters(&parameters).ok_or_else(|| LearnError::Parse {
        path: path.to_path_buf(),
        line: 1,
        message: format!("the {prefix} tensors do not form a network"),
    })
}

/// A loaded network must fit the environment it will act in (or `predict` would panic).
pub(crate) fn check_network(
    network: &Mlp,
    inputs: usize,
    outputs: usize,
    name: &str,
    path: &Path,
) -> Result<(), LearnError> {
    let sizes = network.sizes();
    if sizes.first() != Some(&inputs) || sizes.last() != Some(&outputs) {
        return Err(LearnError::Parse {
            path: path.to_path_buf(),
            line: 1,
            message: format!(
                "network `{name}` has layer sizes {sizes:?}; the env needs {inputs} inputs and {outputs} outputs"
            ),
        });
    }
    Ok(())
}

pub(crate) fn check_bounds(low: &[f32], high: &[f32], act_dim: usize, path: &Path) -> Result<(), LearnError> {
    if low.len() != act_dim || high.len() != act_dim {
        return Err(LearnError::Parse {
            path: path.to_path_buf(),
            line: 1,
            message: format!(
                "action bounds have {} and {} values; the env has {act_dim} actions",
                low.len(),
                high.len()
            ),
        });
    }
    Ok(())
}

/// A ChaCha8 generator's position in `train_state.json`: the key as 64 hex digits, the stream
/// and the word position as a decimal string (a u128).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct RngState {
    seed: String,
    stream: u64,
    word_pos: String,
}

/// Collects a run's state, then writes the two files.
pub(crate) struct StateWriter {
    tensors: BTreeMap<String, Tensor>,
    json: serde_json::Map<String, serde_json::Value>,
}

/// A one-dimensional F32 tensor.
pub(crate) fn flat(values: &[f32]) -> Tensor {
    Tensor { shape: vec![values.len()], data: TensorData::F32(values.to_vec()) }
}

impl StateWriter {
    /// The state of an `algo` run on `env` at `step`.
    pub(crate) fn new(env: &str, algo: &str, step: usize) -> Self {
        let mut json = serde_json::Map::new();
        json.insert("env".into(), serde_json::json!(env));
        json.insert("algo".into(), serde_json::json!(algo));
        json.insert("step".into(), serde_json::json!(step));
        Self { tensors: BTreeMap::new(), json }
    }

    /// A trained network: weights and Adam moments.
    pub(crate) fn network(&mut self, prefix: &str, network: &Mlp) {
        self.weights(prefix, network);
        for (i, [mw, vw, mb, vb]) in network.moments().iter().enumerate() {
            let name = format!("{prefix}.{}", 2 * i);
            self.tensors.insert(format!("{name}.weight.exp_avg"), flat(mw));
            self.tensors.insert(format!("{name}.weight.exp_avg_sq"), flat(vw));
            self.tensors.insert(format!("{name}.bias.exp_avg"), flat(mb));
            self.tensors.insert(format!("{name}.bias.exp_avg_sq"), flat(vb));
        }
    }

    /// A network's weights only (a target network, never stepped by Adam).
    pub(crate) fn weights(&mut self, prefix: &str, network: &Mlp) {
        insert_network(&mut self.tensors, prefix, network);
    }

    pub(crate) fn f32s(&mut self, name: &str, values: &[f32]) {
        self.tensors.insert(name.into(), flat(values));
    }

    pub(crate) fn flags(&mut self, name: &str, values: &[bool]) {
        let values: Vec<f32> = values.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
        self.f32s(name, &values);
    }

    /// Any serializable value in the JSON file (exact for integers, strings and f32s).
    pub(crate) fn value<T: serde::Serialize>(&mut self, name: &str, value: &T) {
        let value = serde_json::to_value(value).unwrap_or(serde_json::Value::Null);
        self.json.insert(name.into(), value);
    }

    pub(crate) fn adam(&mut self, name: &str, adam: &Adam) {
        self.value(name, adam);
    }

    pub(crate) fn rng(&mut self, name: &str, rng: &ChaCha8Rng) {
        let state = RngState {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        };
        self.value(name, &state);
    }

    /// An environment's state words.
    pub(crate) fn env(&mut self, name: &str, env: &(impl EnvState + ?Sized)) {
        self.value(name, &env.save_state());
    }

    /// The learning curve so far.
    pub(crate) fn curve(&mut self, curve: &LearningCurve) {
        let steps: Vec<f64> = curve.points.iter().map(|p| p.0 as f64).collect();
        let returns: Vec<f64> = curve.points.iter().map(|p| p.1).collect();
        self.tensors.insert("curve.step".into(), Tensor { shape: vec![steps.len()], data: TensorData::F64(steps) });
        self.tensors
            .insert("curve.return".into(), Tensor { shape: vec![returns.len()], data: TensorData::F64(returns) });
    }

    /// Writes `dir/train_state.safetensors` and `dir/train_state.json`.
    pub(crate) fn write(self, dir: &Path) -> Result<(), LearnError> {
        write_file(&dir.join("train_state.safetensors"), &to_safetensors(&self.tensors, &BTreeMap::new()))?;
        let json = serde_json::to_string_pretty(&serde_json::Value::Object(self.json))
            .map_err(|e| LearnError::Parameter { name: "train_state", message: e.to_string() })?;
        write_file(&dir.join("train_state.json"), json.as_bytes())
    }
}

/// A saved run's state, read back; every getter names the file and the missing or misfitting
/// entry in its error.
pub(crate) struct StateReader {
    tensors: BTreeMap<String, Tensor>,
    json: serde_json::Map<String, serde_json::Value>,
    tensor_path: PathBuf,
    json_path: PathBuf,
}

/// A malformed entry of a run's file.
pub(crate) fn bad(path: &Path, message: String) -> LearnError {
    LearnError::Parse { path: path.to_path_buf(), line: 1, message }
}

impl StateReader {
    /// Opens `dir`'s train state, which must belong to an `algo` run on `env`.
    pub(crate) fn open(dir: &Path, env_name: &str, algo_name: &str) -> Result<Self, LearnError> {
        let json_path = dir.join("train_state.json");
        let text = std::fs::read_to_string(&json_path).map_err(io_error(&json_path))?;
        let json: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
            .map_err(|e| LearnError::Parse { path: json_path.clone(), line: e.line(), message: e.to_string() })?;
        let (env, algo) = (json.get("env").and_then(|v| v.as_str()), json.get("algo").and_then(|v| v.as_str()));
        if env != Some(env_name) || algo != Some(algo_name) {
            return Err(bad(
                &json_path,
                format!(
                    "the train state is {} {}; cannot resume it as {} {}",
                    env.unwrap_or("?"),
                    algo.unwrap_or("?"),
                    env_name,
                    algo_name
                ),
            ));
        }
        let tensor_path = dir.join("train_state.safetensors");
        let bytes = std::fs::read(&tensor_path).map_err(io_error(&tensor_path))?;
        let tensors = from_safetensors(&bytes, &tensor_path)?.0;
        Ok(Self { tensors, json, tensor_path, json_path })
    }

    /// Loads weights and Adam moments into `network`, which has the run's layer sizes and
    /// activations.
    pub(crate) fn network(&self, prefix: &str, network: &mut Mlp) -> Result<(), LearnError> {
        self.weights(prefix, network)?;
        let mut moments = Vec::new();
        for i in 0..network.sizes().len() - 1 {
            let name = format!("{prefix}.{}", 2 * i);
            let get = |suffix: &str| self.f32s(&format!("{name}.{suffix}"), None);
            moments.push([
                get("weight.exp_avg")?,
                get("weight.exp_avg_sq")?,
                get("bias.exp_avg")?,
                get("bias.exp_avg_sq")?,
            ]);
        }
        if network.set_moments(&moments) {
            Ok(())
        } else {
            Err(bad(&self.tensor_path, format!("the optimizer moments of `{prefix}` do not fit the network")))
        }
    }

    /// Loads weights into `network` (its activations kept; layer sizes must match).
    pub(crate) fn weights(&self, prefix: &str, network: &mut Mlp) -> Result<(), LearnError> {
        let loaded = read_network(&self.tensors, prefix, &self.tensor_path)?;
        if loaded.sizes() != network.sizes() {
            return Err(bad(
                &self.tensor_path,
                format!("`{prefix}` has layer sizes {:?}; the run needs {:?}", loaded.sizes(), network.sizes()),
            ));
        }
        network.set_parameters_from(&loaded);
        Ok(())
    }

    /// An F32 tensor, of `len` values when given.
    pub(crate) fn f32s(&self, name: &str, len: Option<usize>) -> Result<Vec<f32>, LearnError> {
        match self.tensors.get(name).map(|t| &t.data) {
            Some(TensorData::F32(values)) if len.is_none_or(|n| n == values.len()) => Ok(values.clone()),
            Some(TensorData::F32(values)) => Err(bad(
                &self.tensor_path,
                format!("tensor `{name}` has {} values; the run needs {}", values.len(), len.unwrap_or(0)),
            )),
            _ => Err(bad(&self.tensor_path, format!("no F32 tensor `{name}`"))),
        }
    }

    pub(crate) fn flags(&self, name: &str, len: usize) -> Result<Vec<bool>, LearnError> {
        Ok(self.f32s(name, Some(len))?.iter().map(|v| *v != 0.0).collect())
    }

    pub(crate) fn value<T: serde::de::DeserializeOwned>(&self, name: &str) -> Result<T, LearnError> {
        let value = self.json.get(name).ok_or_else(|| bad(&self.json_path, format!("no `{name}`")))?;
        serde_json::from_value(value.clone()).map_err(|e| bad(&self.json_path, format!("`{name}`: {e}")))
    }

    /// The replay buffer's `[capacity, len, next]`, checked to be a position in a buffer of at
    /// most `max_capacity` transitions (the buffer the resumed run already has) before anything
    /// is allocated:
    /// a capacity of 10^15 in a hand-edited file would otherwise abort the resume.
    pub(crate) fn replay_position(&self, max_capacity: usize) -> Result<[usize; 3], LearnError> {
        let [capacity, len, next]: [usize; 3] = self.value("replay")?;
        if capacity == 0 || len > capacity || next >= capacity {
            return Err(bad(&self.json_path, format!("`replay` [{capacity}, {len}, {next}] is not a buffer position")));
        }
        if capacity > max_capacity {
            return Err(bad(
                &self.json_path,
                format!("`replay` capacity {capacity} is more than the run's buffer of {max_capacity} transitions"),
            ));
        }
        Ok([capacity, len, next])
    }

    pub(crate) fn adam(&self, name: &str) -> Result<Adam, LearnError> {
        self.value(name)
    }

    pub(crate) fn rng(&self, name: &str) -> Result<ChaCha8Rng, LearnError> {
        let state: RngState = self.value(name)?;
        let wrong = || bad(&self.json_path, format!("`{name}.seed` must be 64 hex digits"));
        if state.seed.len() != 64 || !state.seed.is_ascii() {
            return Err(wrong());
        }
        let mut seed = [0u8; 32];
        for (byte, i) in seed.iter_mut().zip((0..64).step_by(2)) {
            *byte = u8::from_str_radix(&state.seed[i..i + 2], 16).map_err(|_| wrong())?;
        }
        let word_pos: u128 = state
            .word_pos
            .parse()
            .map_err(|_| bad(&self.json_path, format!("`{name}.word_pos` must be a decimal integer")))?;
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::from_seed(seed);
        rng.set_stream(state.stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }

    /// Restores an environment from its saved words.
    pub(crate) fn env(&self, name: &str, env: &mut (impl EnvState + ?Sized)) -> Result<(), LearnError> {
        let words: Vec<u64> = self.value(name)?;
        if env.load_state(&words) {
            Ok(())
        } else {
            Err(bad(&self.json_path, format!("`{name}` does not fit this environment")))
        }
    }

    /// The learning curve saved with the state.
    pub(crate) fn curve(&self) -> Result<LearningCurve, LearnError> {
        let steps = match self.tensors.get("curve.step").map(|t| &t.data) {
            Some(TensorData::F64(values)) => values.clone(),
            _ => return Err(bad(&self.tensor_path, "no F64 tensor `curve.step`".into())),
        };
        let returns = match self.tensors.get("curve.return").map(|t| &t.data) {
            Some(TensorData::F64(values)) if values.len() == steps.len() => values.clone(),
            _ => return Err(bad(&self.tensor_path, "no F64 tensor `curve.return` as long as `curve.step`".into())),
        };
        Ok(LearningCurve { points: steps.iter().map(|s| *s as usize).zip(returns).collect() })
    }

    /// The JSON file's path (for errors of the caller's own checks).
    pub(crate) fn json_path(&self) -> &Path {
        &self.json_path
    }
}

pub(crate) fn f32_tensor(tensors: &BTreeMap<String, Tensor>, name: &str, path: &Path) -> Result<Vec<f32>, LearnError> {
    match tensors.get(name).map(|t| &t.data) {
        Some(TensorData::F32(values)) => Ok(values.clone()),
        _ => Err(bad(path, format!("no F32 tensor `{name}`"))),
    }
}

pub(crate) fn insert_moments(tensors: &mut BTreeMap<String, Tensor>, prefix: &str, network: &Mlp) {
    for (i, [mw, vw, mb, vb]) in network.moments().iter().enumerate() {
        let name = format!("{prefix}.{}", 2 * i);
        tensors.insert(format!("{name}.weight.exp_avg"), flat(mw));
        tensors.insert(format!("{name}.weight.exp_avg_sq"), flat(vw));
        tensors.insert(format!("{name}.bias.exp_avg"), flat(mb));
        tensors.insert(format!("{name}.bias.exp_avg_sq"), flat(vb));
    }
}

pub(crate) fn read_moments(
    tensors: &BTreeMap<String, Tensor>,
    prefix: &str,
    network: &mut Mlp,
    path: &Path,
) -> Result<(), LearnError> {
    let mut moments = Vec::new();
    for i in 0..network.sizes().len() - 1 {
        let name = format!("{prefix}.{}", 2 * i);
        let get = |suffix: &str| f32_tensor(tensors, &format!("{name}.{suffix}"), path);
        moments.push([
            get("weight.exp_avg")?,
            get("weight.exp_avg_sq")?,
            get("bias.exp_avg")?,
            get("bias.exp_avg_sq")?,
        ]);
    }
    if network.set_moments(&moments) {
        Ok(())
    } else {
        Err(bad(path, format!("the optimizer moments of `{prefix}` do not fit the network")))
    }
}

pub(crate) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, LearnError> {
    let text = std::fs::read_to_string(path).map_err(io_error(path))?;
    serde_json::from_str(&text).map_err(|e| LearnError::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        message: e.to_string(),
    })
}

pub(crate) fn read_tensors(path: &Path) -> Result<BTreeMap<String, Tensor>, LearnError> {
    let bytes = std::fs::read(path).map_err(io_error(path))?;
    Ok(from_safetensors(&bytes, path)?.0)
}

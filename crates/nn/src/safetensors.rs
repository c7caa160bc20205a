//! Checkpoint tensors in the safetensors format (Hugging Face): an 8-byte little-endian header
//! length, a JSON header naming each tensor's dtype, shape and byte range, then the raw
//! little-endian data. Written by hand: the format is this small.

// The reader's errors keep the name they had in ferrobot-learn, so its code moved unchanged.
use crate::error::NnError as LearnError;
use std::collections::BTreeMap;
use std::path::Path;

/// The longest JSON header read (100 MB, the reference implementation's limit).
const MAX_HEADER_BYTES: u64 = 100_000_000;

/// A tensor's values, row-major.
#[derive(Debug, Clone, PartialEq)]
pub enum TensorData {
    /// `F32` values (network weights).
    F32(Vec<f32>),
    /// `F64` values (tabular action values).
    F64(Vec<f64>),
    /// `I64` values (index buffers that PyTorch saves beside the weights, such as BERT's
    /// `position_ids`).
    I64(Vec<i64>),
}

impl TensorData {
    fn len(&self) -> usize {
        match self {
            TensorData::F32(v) => v.len(),
            TensorData::F64(v) => v.len(),
            TensorData::I64(v) => v.len(),
        }
    }

    fn element_size(&self) -> usize {
        match self {
            TensorData::F32(_) => 4,
            TensorData::F64(_) | TensorData::I64(_) => 8,
        }
    }
}

/// A named tensor with its shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    /// The array shape; its product is the number of values.
    pub shape: Vec<usize>,
    /// The values.
    pub data: TensorData,
}

/// Tensors by name and the string metadata of a safetensors file.
pub type SafetensorsContent = (BTreeMap<String, Tensor>, BTreeMap<String, String>);

/// Serializes tensors (sorted by name) with optional string metadata.
pub fn to_safetensors(tensors: &BTreeMap<String, Tensor>, metadata: &BTreeMap<String, String>) -> Vec<u8> {
    let mut header = serde_json::Map::new();
    if !metadata.is_empty() {
        header.insert("__metadata__".into(), serde_json::json!(metadata));
    }
    let mut offset = 0usize;
    for (name, tensor) in tensors {
        let end = offset + tensor.data.element_size() * tensor.data.len();
        let dtype = match tensor.data {
            TensorData::F32(_) => "F32",
            TensorData::F64(_) => "F64",
            TensorData::I64(_) => "I64",
        };
        header.insert(
            name.clone(),
            serde_json::json!({"dtype": dtype, "shape": tensor.shape, "data_offsets": [offset, end]}),
        );
        offset = end;
    }
    let mut header = serde_json::Value::Object(header).to_string().into_bytes();
    // Pad the header with spaces so the data starts 8-byte aligned, as the reference does.
    while (8 + header.len()) % 8 != 0 {
        header.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + header.len() + offset);
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(&header);
    for tensor in tensors.values() {
        match &tensor.data {
            TensorData::F32(values) => values.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            TensorData::F64(values) => values.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            TensorData::I64(values) => values.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
        }
    }
    out
}

/// Parses F32/F64/I64 tensors and metadata from safetensors bytes; `path` names the input in errors.
pub fn from_safetensors(bytes: &[u8], path: &Path) -> Result<SafetensorsContent, LearnError> {
    let bad = |message: String| LearnError::Parse { path: path.to_path_buf(), line: 1, message };
    let length = bytes
        .get(..8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
        .ok_or_else(|| bad("shorter than the 8-byte header length".into()))?;
    // Checked as u64 so that a length near 2^64 neither overflows nor wraps on 32-bit targets.
    if length > MAX_HEADER_BYTES {
        return Err(bad(format!("header length {length} bytes is more than the limit of {MAX_HEADER_BYTES} bytes")));
    }
    let length = length as usize;
    let header = bytes.get(8..8 + length).ok_or_else(|| {
        bad(format!("header length {length} bytes runs past the end of the file ({} bytes)", bytes.len()))
    })?;
    let header: serde_json::Map<String, serde_json::Value> =
        serde_json::from_slice(header).map_err(|e| bad(format!("header is not a JSON object: {e}")))?;
    let data = &bytes[8 + length..];
    let mut tensors = BTreeMap::new();
    let mut metadata = BTreeMap::new();
    for (name, entry) in header {
        if name == "__metadata__" {
            if let Some(map) = entry.as_object() {
                for (key, value) in map {
                    metadata.insert(key.clone(), value.as_str().unwrap_or_default().to_string());
                }
            }
            continue;
        }
        let dtype = entry["dtype"].as_str();
        let element_size = match dtype {
            Some("F32") => 4,
            Some("F64" | "I64") => 8,
            _ => {
                return Err(bad(format!(
                    "tensor `{name}` has dtype {}; only F32, F64 and I64 are supported",
                    entry["dtype"]
                )));
            }
        };
        let shape: Vec<usize> = serde_json::from_value(entry["shape"].clone())
            .map_err(|e| bad(format!("tensor `{name}`: bad shape: {e}")))?;
        let offsets: [usize; 2] = serde_json::from_value(entry["data_offsets"].clone())
            .map_err(|e| bad(format!("tensor `{name}`: bad offsets: {e}")))?;
        let raw = data.get(offsets[0]..offsets[1]).ok_or_else(|| bad(format!("tensor `{name}` runs past the end")))?;
        // The shape is checked against the bytes present with overflow-checked arithmetic: a
        // shape like [2^32, 2^32, 2] must be an error, not an overflow.
        let expected = shape.iter().try_fold(element_size, |n: usize, &d| n.checked_mul(d));
        if expected != Some(raw.len()) {
            return Err(bad(format!(
                "tensor `{name}`: shape {shape:?} of {} needs {} bytes, data_offsets give {}",
                entry["dtype"].as_str().unwrap_or_default(),
                expected.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
                raw.len()
            )));
        }
        let eight = |c: &[u8]| <[u8; 8]>::try_from(c).unwrap_or([0; 8]);
        let data = match dtype {
            Some("F32") => {
                TensorData::F32(raw.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
            }
            Some("F64") => TensorData::F64(raw.chunks_exact(8).map(|c| f64::from_le_bytes(eight(c))).collect()),
            _ => TensorData::I64(raw.chunks_exact(8).map(|c| i64::from_le_bytes(eight(c))).collect()),
        };
        tensors.insert(name, Tensor { shape, data });
    }
    Ok((tensors, metadata))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(header: &str) -> Vec<u8> {
        let mut bytes = (header.len() as u64).to_le_bytes().to_vec();
        bytes.extend_from_slice(header.as_bytes());
        bytes
    }

    fn error(bytes: &[u8]) -> String {
        from_safetensors(bytes, Path::new("w.safetensors")).unwrap_err().to_string()
    }

    /// Issue 17: a header length near 2^64 overflowed `8 + length` (a panic in debug builds).
    #[test]
    fn issue_17_header_length_is_checked_against_the_limit() {
        let mut bytes = u64::MAX.to_le_bytes().to_vec();
        bytes.extend_from_slice(b"{}");
        assert_eq!(
            error(&bytes),
            "w.safetensors:1: header length 18446744073709551615 bytes is more than the limit of 100000000 bytes"
        );
        let mut bytes = 1000u64.to_le_bytes().to_vec();
        bytes.extend_from_slice(b"{}");
        assert_eq!(error(&bytes), "w.safetensors:1: header length 1000 bytes runs past the end of the file (10 bytes)");
    }

    /// Issue 17: a shape whose product overflows `usize` panicked in debug builds.
    #[test]
    fn issue_17_tensor_shape_is_checked_against_the_data() {
        let huge = file(r#"{"w":{"dtype":"F32","shape":[4294967296,4294967296,2],"data_offsets":[0,0]}}"#);
        assert_eq!(
            error(&huge),
            "w.safetensors:1: tensor `w`: shape [4294967296, 4294967296, 2] of F32 needs more than 2^64 bytes, data_offsets give 0"
        );
        let mut short = file(r#"{"w":{"dtype":"F64","shape":[2,3],"data_offsets":[0,8]}}"#);
        short.extend_from_slice(&[0; 8]);
        assert_eq!(
            error(&short),
            "w.safetensors:1: tensor `w`: shape [2, 3] of F64 needs 48 bytes, data_offsets give 8"
        );
    }
}

//! OMG CDR, little endian, as ROS 2 puts it on the wire: a 4-byte encapsulation header
//! (`00 01 00 00`, CDR_LE), then the fields in declaration order, each primitive aligned to its
//! own size counted from the end of the header (XCDR1 "classic" CDR: 8-byte types align to 8).
//! A string is a `u32` length that counts its NUL, the bytes, and the NUL; a sequence is a `u32`
//! count and its elements; a fixed array is its elements alone.

use crate::error::{Result, RosError};

/// The encapsulation header of a little-endian CDR payload (representation id `0x0001`,
/// options `0x0000`).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes one CDR payload.
#[derive(Debug)]
pub struct CdrWriter {
    buffer: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        CdrWriter::new()
    }
}

impl CdrWriter {
    /// A payload with its encapsulation header written.
    pub fn new() -> CdrWriter {
        CdrWriter::with_capacity(64)
    }

    /// A payload with room for `capacity` bytes before it grows.
    pub fn with_capacity(capacity: usize) -> CdrWriter {
        let mut buffer = Vec::with_capacity(capacity.max(4));
        buffer.extend_from_slice(&CDR_LE_HEADER);
        CdrWriter { buffer }
    }

    fn align(&mut self, size: usize) {
        // Alignment counts from the end of the 4-byte header.
        let offset = self.buffer.len() - 4;
        let padding = (size - offset % size) % size;
        self.buffer.resize(self.buffer.len() + padding, 0);
    }

    /// Writes a `u8` (also `bool`, `byte`, `char`).
    pub fn u8(&mut self, value: u8) {
        self.buffer.push(value);
    }
    /// Writes an `i8`.
    pub fn i8(&mut self, value: i8) {
        self.buffer.push(value as u8);
    }
    /// Writes a `u16`.
    pub fn u16(&mut self, value: u16) {
        self.align(2);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes an `i16`.
    pub fn i16(&mut self, value: i16) {
        self.align(2);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes a `u32`.
    pub fn u32(&mut self, value: u32) {
        self.align(4);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes an `i32`.
    pub fn i32(&mut self, value: i32) {
        self.align(4);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes a `u64`.
    pub fn u64(&mut self, value: u64) {
        self.align(8);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes an `i64`.
    pub fn i64(&mut self, value: i64) {
        self.align(8);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes an `f32`.
    pub fn f32(&mut self, value: f32) {
        self.align(4);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes an `f64`.
    pub fn f64(&mut self, value: f64) {
        self.align(8);
        self.buffer.extend_from_slice(&value.to_le_bytes());
    }
    /// Writes `f32`s back to back: the bytes of [`CdrWriter::f32`] on each, aligned once.
    pub fn f32s(&mut self, values: &[f32]) {
        if values.is_empty() {
            return;
        }
        self.align(4);
        self.buffer.reserve(4 * values.len());
        for value in values {
            self.buffer.extend_from_slice(&value.to_le_bytes());
        }
    }
    /// Writes `f64`s back to back: the bytes of [`CdrWriter::f64`] on each, aligned once.
    pub fn f64s(&mut self, values: &[f64]) {
        if values.is_empty() {
            return;
        }
        self.align(8);
        self.buffer.reserve(8 * values.len());
        for value in values {
            self.buffer.extend_from_slice(&value.to_le_bytes());
        }
    }
    /// Writes a string: length with the NUL, bytes, NUL.
    pub fn string(&mut self, value: &str) {
        self.u32(value.len() as u32 + 1);
        self.buffer.extend_from_slice(value.as_bytes());
        self.buffer.push(0);
    }
    /// Writes a sequence's element count.
    pub fn sequence_length(&mut self, count: usize) {
        self.u32(count as u32);
    }
    /// Writes raw bytes (the body of a `uint8[]` after its count).
    pub fn bytes(&mut self, bytes: &[u8]) {
        self.buffer.extend_from_slice(bytes);
    }

    /// The payload, header included.
    pub fn finish(self) -> Vec<u8> {
        self.buffer
    }
}

/// Reads one CDR payload. Every read checks the bytes are there; a length that claims more
/// than the payload holds is an error, never an allocation.
#[derive(Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    position: usize,
    big_endian: bool,
}

impl<'a> CdrReader<'a> {
    /// A reader over a payload; checks its encapsulation header (CDR little or big endian).
    pub fn new(payload: &'a [u8]) -> Result<CdrReader<'a>> {
        if payload.len() < 4 {
            return Err(RosError::Malformed {
                reason: format!("{} bytes is shorter than the CDR header", payload.len()),
            });
        }
        let big_endian = match (payload[0], payload[1]) {
            (0x00, 0x01) => false,
            (0x00, 0x00) => true,
            (a, b) => {
                return Err(RosError::Malformed {
                    reason: format!("encapsulation {a:#04x} {b:#04x} is not plain CDR (expected 00 01)"),
                });
            }
        };
        Ok(CdrReader { body: &payload[4..], position: 0, big_endian })
    }

    fn take(&mut self, size: usize, align: usize) -> Result<&'a [u8]> {
        let padding = (align - self.position % align) % align;
        let start = self.position + padding;
        let end = start.checked_add(size).filter(|&end| end <= self.body.len()).ok_or_else(|| RosError::Malformed {
            reason: format!(
                "payload ends at byte {} but a field needs bytes {start}..{}",
                self.body.len(),
                start + size
            ),
        })?;
        self.position = end;
        Ok(&self.body[start..end])
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        let mut bytes = [0u8; N];
        bytes.copy_from_slice(self.take(N, N)?);
        if self.big_endian {
            bytes.reverse();
        }
        Ok(bytes)
    }

    /// Reads a `u8`.
    pub fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1, 1)?[0])
    }
    /// Reads an `i8`.
    pub fn i8(&mut self) -> Result<i8> {
        Ok(self.take(1, 1)?[0] as i8)
    }
    /// Reads a `u16`.
    pub fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.array()?))
    }
    /// Reads an `i16`.
    pub fn i16(&mut self) -> Result<i16> {
        Ok(i16::from_le_bytes(self.array()?))
    }
    /// Reads a `u32`.
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    /// Reads an `i32`.
    pub fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    /// Reads a `u64`.
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    /// Reads an `i64`.
    pub fn i64(&mut self) -> Result<i64> {
        Ok(i64::from_le_bytes(self.array()?))
    }
    /// Reads an `f32`.
    pub fn f32(&mut self) -> Result<f32> {
        Ok(f32::from_le_bytes(self.array()?))
    }
    /// Reads an `f64`.
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    /// Reads a string; it must end in NUL and be UTF-8.
    pub fn string(&mut self) -> Result<String> {
        let length = self.u32()? as usize;
        if length == 0 {
            // Some writers send an empty string as length 0 with no NUL; accept it.
            return Ok(String::new());
        }
        let bytes = self.take(length, 1)?;
        let (text, nul) = bytes.split_at(length - 1);
        if nul != [0] {
            return Err(RosError::Malformed { reason: "a string does not end in NUL".to_string() });
        }
        String::from_utf8(text.to_vec())
            .map_err(|_| RosError::Malformed { reason: "a string is not UTF-8".to_string() })
    }
    /// Reads a sequence's element count, checked against the bytes left (every element takes
    /// at least `min_element_bytes`).
    pub fn sequence_length(&mut self, min_element_bytes: usize) -> Result<usize> {
        let count = self.u32()? as usize;
        let left = self.body.len() - self.position;
        if count.saturating_mul(min_element_bytes.max(1)) > left {
            return Err(RosError::Malformed {
                reason: format!("a sequence claims {count} elements but only {left} bytes are left"),
            });
        }
        Ok(count)
    }
    /// Reads `count` raw bytes.
    pub fn bytes(&mut self, count: usize) -> Result<&'a [u8]> {
        self.take(count, 1)
    }

    /// Bytes not yet read (CDR pads a payload to a multiple of 4, so up to 3 may be left).
    pub fn remaining(&self) -> usize {
        self.body.len() - self.position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_of_floats_are_the_bytes_of_one_write_per_element() {
        for lead in 0..3u8 {
            let (mut one, mut each) = (CdrWriter::new(), CdrWriter::new());
            for w in [&mut one, &mut each] {
                for k in 0..lead {
                    w.u8(k);
                }
            }
            let floats = [1.5f32, -0.25, f32::INFINITY];
            let doubles = [0.1f64, 2.0];
            one.f32s(&floats);
            one.f64s(&doubles);
            one.f32s(&[]);
            one.u8(9);
            floats.iter().for_each(|&v| each.f32(v));
            doubles.iter().for_each(|&v| each.f64(v));
            each.u8(9);
            assert_eq!(one.finish(), each.finish(), "after {lead} bytes");
        }
    }

    #[test]
    fn alignment_counts_from_the_end_of_the_header() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.0);
        w.string("hi");
        let bytes = w.finish();
        // header, u8, 7 pad bytes, f64, u32 length 3, "hi\0"
        assert_eq!(&bytes[..5], &[0, 1, 0, 0, 7]);
        assert_eq!(&bytes[5..12], &[0; 7]);
        assert_eq!(&bytes[12..20], &1.0f64.to_le_bytes());
        assert_eq!(&bytes[20..27], &[3, 0, 0, 0, b'h', b'i', 0]);
        let mut r = CdrReader::new(&bytes).unwrap();
        assert_eq!(r.u8().unwrap(), 7);
        assert_eq!(r.f64().unwrap(), 1.0);
        assert_eq!(r.string().unwrap(), "hi");
    }

    #[test]
    fn a_sequence_longer_than_the_payload_is_an_error_not_an_allocation() {
        let mut w = CdrWriter::new();
        w.u32(u32::MAX);
        let bytes = w.finish();
        let err = CdrReader::new(&bytes).unwrap().sequence_length(4).unwrap_err();
        assert_eq!(
            err.to_string(),
            "malformed message: a sequence claims 4294967295 elements but only 0 bytes are left"
        );
    }
}

//! What a ROS 2 message is here: fields that write and read themselves as CDR, and a type
//! description from which the REP 2011 type hash is computed.
//!
//! The hash is SHA-256 over a JSON text of the type's description and of every type it refers
//! to (sorted by name), written exactly as `rosidl_generator_type_description` writes it
//! (`json.dumps(..., separators=(", ", ": "))`, keys in a fixed order, default values left out).
//! Getting one byte of that text wrong gives another hash, and a real rmw_zenoh node would then
//! not match our topics: the tests pin the hashes ROS 2's own generated files publish.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::OnceLock;

use sha2::{Digest, Sha256};

use crate::cdr::{CdrReader, CdrWriter};
use crate::error::{Result, RosError};

/// A field type id of `type_description_interfaces/msg/FieldType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
#[repr(u8)]
pub enum TypeId {
    Nested = 1,
    Int8 = 2,
    Uint8 = 3,
    Int16 = 4,
    Uint16 = 5,
    Int32 = 6,
    Uint32 = 7,
    Int64 = 8,
    Uint64 = 9,
    Float = 10,
    Double = 11,
    Char = 13,
    Boolean = 15,
    Byte = 16,
    String = 17,
}

/// How a field holds its type: once, a fixed array, or an unbounded sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Multiplicity {
    /// One value.
    Single,
    /// `T[N]`.
    Array(usize),
    /// `T[]`.
    Sequence,
}

/// The type of one field, as the type description records it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldType {
    /// The element's type id.
    pub id: TypeId,
    /// Single, array or sequence.
    pub multiplicity: Multiplicity,
    /// The nested type's name (`geometry_msgs/msg/Vector3`), for [`TypeId::Nested`].
    pub nested: Option<&'static str>,
}

impl FieldType {
    /// A single field of a primitive type.
    pub const fn primitive(id: TypeId) -> FieldType {
        FieldType { id, multiplicity: Multiplicity::Single, nested: None }
    }

    /// The number rosidl writes: the element's id, +48 for an array, +144 for an unbounded
    /// sequence (`type_description_interfaces/msg/FieldType.msg`).
    pub fn type_id(&self) -> u8 {
        self.id as u8
            + match self.multiplicity {
                Multiplicity::Single => 0,
                Multiplicity::Array(_) => 48,
                Multiplicity::Sequence => 144,
            }
    }

    fn capacity(&self) -> usize {
        match self.multiplicity {
            Multiplicity::Array(n) => n,
            _ => 0,
        }
    }
}

/// One field of a type description.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldDescription {
    /// The field's name.
    pub name: &'static str,
    /// Its type.
    pub field_type: FieldType,
}

/// A value that is a field of a message: it writes and reads itself as CDR.
pub trait Field: Sized {
    /// Its type in a type description.
    fn field_type() -> FieldType;
    /// The smallest number of bytes one value takes on the wire (bounds a sequence's count).
    const MIN_BYTES: usize;
    /// Writes the value.
    fn write(&self, w: &mut CdrWriter);
    /// Reads a value.
    fn read(r: &mut CdrReader<'_>) -> Result<Self>;
    /// Adds the descriptions of the message types this field refers to.
    fn referenced(_out: &mut BTreeMap<&'static str, Vec<FieldDescription>>) {}
}

/// A ROS 2 message type.
pub trait Message: Field + Clone + std::fmt::Debug + PartialEq + Default + Send + Sync + 'static {
    /// Its interface name, `package/msg/Name`.
    const TYPE_NAME: &'static str;
    /// Its fields, in order.
    fn fields() -> Vec<FieldDescription>;
    /// Its REP 2011 type hash, `RIHS01_<sha256 hex>`.
    fn type_hash() -> &'static str;

    /// The full message definition as ROS 2 tools carry it (rosbag2's MCAP `ros2msg` schemas,
    /// Foxglove's channels): this type's fields in `.msg` syntax, then each referenced type after
    /// a line of 80 `=` and `MSG: package/Name`.
    fn definition() -> String {
        let mut referenced = BTreeMap::new();
        Self::referenced(&mut referenced);
        referenced.remove(Self::TYPE_NAME);
        message_definition(&Self::fields(), &referenced)
    }

    /// The DDS type name rmw_zenoh puts in key expressions: `package::msg::dds_::Name_`.
    fn dds_type_name() -> String {
        dds_type_name(Self::TYPE_NAME)
    }

    /// The message as a CDR payload with its encapsulation header.
    fn to_cdr(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.write(&mut w);
        w.finish()
    }

    /// A message from a CDR payload; every byte must be accounted for but CDR's final padding.
    fn from_cdr(payload: &[u8]) -> Result<Self> {
        let mut r = CdrReader::new(payload)?;
        let message = Self::read(&mut r)?;
        if r.remaining() > 3 {
            return Err(RosError::Malformed {
                reason: format!("{} bytes left after a {}", r.remaining(), Self::TYPE_NAME),
            });
        }
        Ok(message)
    }
}

fn msg_field_lines(out: &mut String, fields: &[FieldDescription]) {
    for field in fields {
        let t = &field.field_type;
        let element = match t.id {
            TypeId::Nested => t.nested.map(|n| n.replace("/msg/", "/")).unwrap_or_default(),
            TypeId::Int8 => "int8".into(),
            TypeId::Uint8 => "uint8".into(),
            TypeId::Int16 => "int16".into(),
            TypeId::Uint16 => "uint16".into(),
            TypeId::Int32 => "int32".into(),
            TypeId::Uint32 => "uint32".into(),
            TypeId::Int64 => "int64".into(),
            TypeId::Uint64 => "uint64".into(),
            TypeId::Float => "float32".into(),
            TypeId::Double => "float64".into(),
            TypeId::Char => "char".into(),
            TypeId::Boolean => "bool".into(),
            TypeId::Byte => "byte".into(),
            TypeId::String => "string".into(),
        };
        let suffix = match t.multiplicity {
            Multiplicity::Single => String::new(),
            Multiplicity::Array(n) => format!("[{n}]"),
            Multiplicity::Sequence => "[]".into(),
        };
        let _ = writeln!(out, "{element}{suffix} {}", field.name);
    }
}

/// A message definition in the concatenated `.msg` form (see [`Message::definition`]).
pub fn message_definition(
    fields: &[FieldDescription],
    referenced: &BTreeMap<&'static str, Vec<FieldDescription>>,
) -> String {
    let mut out = String::new();
    msg_field_lines(&mut out, fields);
    for (name, fields) in referenced {
        out.push_str(&"=".repeat(80));
        let _ = writeln!(out, "\nMSG: {}", name.replace("/msg/", "/"));
        msg_field_lines(&mut out, fields);
    }
    out
}

/// `geometry_msgs/msg/Twist` → `geometry_msgs::msg::dds_::Twist_`.
pub fn dds_type_name(type_name: &str) -> String {
    match type_name.rsplit_once('/') {
        Some((prefix, name)) => format!("{}::dds_::{name}_", prefix.replace('/', "::")),
        None => type_name.to_string(),
    }
}

/// The REP 2011 hash of a type with `fields` and the types they refer to.
pub fn compute_type_hash(
    type_name: &'static str,
    fields: &[FieldDescription],
    referenced: &BTreeMap<&'static str, Vec<FieldDescription>>,
) -> String {
    let text = hashable_json(type_name, fields, referenced);
    let digest = Sha256::digest(text.as_bytes());
    let mut hash = String::with_capacity(7 + 64);
    hash.push_str("RIHS01_");
    for byte in digest {
        let _ = write!(hash, "{byte:02x}");
    }
    hash
}

/// The JSON text REP 2011 hashes, byte for byte as Python's `json.dumps` with `", "` and `": "`
/// separators writes it. Names here are ASCII identifiers, so no escaping is needed.
pub fn hashable_json(
    type_name: &'static str,
    fields: &[FieldDescription],
    referenced: &BTreeMap<&'static str, Vec<FieldDescription>>,
) -> String {
    fn description(out: &mut String, name: &str, fields: &[FieldDescription]) {
        let _ = write!(out, "{{\"type_name\": \"{name}\", \"fields\": [");
        for (i, field) in fields.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            let _ = write!(
                out,
                "{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": 0, \"nested_type_name\": \"{}\"}}}}",
                field.name,
                field.field_type.type_id(),
                field.field_type.capacity(),
                field.field_type.nested.unwrap_or("")
            );
        }
        out.push_str("]}");
    }
    let mut out = String::with_capacity(512);
    out.push_str("{\"type_description\": ");
    description(&mut out, type_name, fields);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, (name, fields)) in referenced.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        description(&mut out, name, fields);
    }
    out.push_str("]}");
    out
}

/// Caches a type's hash (a `OnceLock` per type, filled on first use).
#[doc(hidden)]
pub fn cached_hash<M: Message>(cell: &'static OnceLock<String>) -> &'static str {
    cell.get_or_init(|| {
        let mut referenced = BTreeMap::new();
        M::referenced(&mut referenced);
        referenced.remove(M::TYPE_NAME);
        compute_type_hash(M::TYPE_NAME, &M::fields(), &referenced)
    })
}

macro_rules! primitive {
    ($ty:ty, $id:ident, $bytes:literal, $write:ident, $read:ident) => {
        impl Field for $ty {
            fn field_type() -> FieldType {
                FieldType::primitive(TypeId::$id)
            }
            const MIN_BYTES: usize = $bytes;
            fn write(&self, w: &mut CdrWriter) {
                w.$write(*self);
            }
            fn read(r: &mut CdrReader<'_>) -> Result<Self> {
                r.$read()
            }
        }
    };
}

primitive!(u8, Uint8, 1, u8, u8);
primitive!(i8, Int8, 1, i8, i8);
primitive!(u16, Uint16, 2, u16, u16);
primitive!(i16, Int16, 2, i16, i16);
primitive!(u32, Uint32, 4, u32, u32);
primitive!(i32, Int32, 4, i32, i32);
primitive!(u64, Uint64, 8, u64, u64);
primitive!(i64, Int64, 8, i64, i64);
primitive!(f32, Float, 4, f32, f32);
primitive!(f64, Double, 8, f64, f64);

impl Field for bool {
    fn field_type() -> FieldType {
        FieldType::primitive(TypeId::Boolean)
    }
    const MIN_BYTES: usize = 1;
    fn write(&self, w: &mut CdrWriter) {
        w.u8(u8::from(*self));
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(r.u8()? != 0)
    }
}

impl Field for String {
    fn field_type() -> FieldType {
        FieldType::primitive(TypeId::String)
    }
    const MIN_BYTES: usize = 4;
    fn write(&self, w: &mut CdrWriter) {
        w.string(self);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        r.string()
    }
}

impl<T: Field + 'static> Field for Vec<T> {
    fn field_type() -> FieldType {
        FieldType { multiplicity: Multiplicity::Sequence, ..T::field_type() }
    }
    const MIN_BYTES: usize = 4;
    fn write(&self, w: &mut CdrWriter) {
        w.sequence_length(self.len());
        // A byte buffer (an image, a map) goes in one copy rather than a call per element.
        if let Some(bytes) = (self as &dyn std::any::Any).downcast_ref::<Vec<u8>>() {
            w.bytes(bytes);
            return;
        }
        // So do a scan's ranges and intensities (the same bytes: after the first element
        // every one is aligned already).
        if let Some(values) = (self as &dyn std::any::Any).downcast_ref::<Vec<f32>>() {
            w.f32s(values);
            return;
        }
        if let Some(values) = (self as &dyn std::any::Any).downcast_ref::<Vec<f64>>() {
            w.f64s(values);
            return;
        }
        for element in self {
            element.write(w);
        }
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let count = r.sequence_length(T::MIN_BYTES)?;
        if T::field_type().id == TypeId::Uint8 {
            let bytes: Box<dyn std::any::Any> = Box::new(r.bytes(count)?.to_vec());
            if let Ok(out) = bytes.downcast::<Vec<T>>() {
                return Ok(*out);
            }
        }
        let mut out = Vec::with_capacity(count);
        for _ in 0..count {
            out.push(T::read(r)?);
        }
        Ok(out)
    }
    fn referenced(out: &mut BTreeMap<&'static str, Vec<FieldDescription>>) {
        T::referenced(out);
    }
}

impl<T: Field + Copy + Default, const N: usize> Field for [T; N] {
    fn field_type() -> FieldType {
        FieldType { multiplicity: Multiplicity::Array(N), ..T::field_type() }
    }
    const MIN_BYTES: usize = N * T::MIN_BYTES;
    fn write(&self, w: &mut CdrWriter) {
        for element in self {
            element.write(w);
        }
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let mut out = [T::default(); N];
        for slot in &mut out {
            *slot = T::read(r)?;
        }
        Ok(out)
    }
    fn referenced(out: &mut BTreeMap<&'static str, Vec<FieldDescription>>) {
        T::referenced(out);
    }
}

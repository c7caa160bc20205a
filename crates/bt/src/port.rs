//! A node's ports as the XML connected them (a literal, a blackboard key, or nothing) and the
//! typed reads and writes through them.

use crate::{Blackboard, BtError, NodeMeta, PortDirection, PortType, PortValue, ScriptEnums, Value};

#[derive(Clone, Debug)]
pub(crate) enum PortSource {
    Literal(String),
    Key(String),
    Unset,
}

#[derive(Clone, Debug)]
pub(crate) struct PortBinding {
    pub name: String,
    pub direction: PortDirection,
    pub port_type: PortType,
    pub source: PortSource,
}

/// `{key}` → `Some("key")`; `{=}` means "same name as the port".
pub(crate) fn blackboard_key(text: &str, port: &str) -> Option<String> {
    let inner = text.trim().strip_prefix('{')?.strip_suffix('}')?;
    if inner == "=" {
        return Some(port.to_string());
    }
    (!inner.is_empty()).then(|| inner.to_string())
}

pub(crate) fn port_binding<'p>(
    ports: &'p [PortBinding],
    meta: &NodeMeta,
    name: &str,
) -> Result<&'p PortBinding, BtError> {
    ports.iter().find(|p| p.name == name).ok_or_else(|| BtError::Port {
        node: meta.path.clone(),
        port: name.to_string(),
        message: "not declared in the node's model".into(),
    })
}

/// The blackboard key a port names, written either as `{key}` or as the bare key (the
/// `SetBlackboard`/`UnsetBlackboard`/`WasEntryUpdated` family takes both).
pub(crate) fn named_key(ports: &[PortBinding], meta: &NodeMeta, name: &str) -> Result<String, BtError> {
    match &port_binding(ports, meta, name)?.source {
        PortSource::Key(k) | PortSource::Literal(k) => Ok(k.clone()),
        PortSource::Unset => {
            Err(BtError::Port { node: meta.path.clone(), port: name.to_string(), message: "missing".into() })
        }
    }
}

pub(crate) fn read_port_value(
    ports: &[PortBinding],
    meta: &NodeMeta,
    blackboard: &Blackboard,
    enums: &ScriptEnums,
    name: &str,
) -> Result<Option<Value>, BtError> {
    let binding = port_binding(ports, meta, name)?;
    Ok(match &binding.source {
        PortSource::Literal(text) => {
            Some(binding.port_type.parse_literal(text, enums).unwrap_or_else(|| Value::Str(text.clone())))
        }
        PortSource::Key(key) => match blackboard.get(key) {
            Some(Value::Empty) | None => None,
            Some(v) => Some(v),
        },
        PortSource::Unset => None,
    })
}

pub(crate) fn read_port<T: PortValue>(
    ports: &[PortBinding],
    meta: &NodeMeta,
    blackboard: &Blackboard,
    enums: &ScriptEnums,
    name: &str,
) -> Result<T, BtError> {
    let error = |message: String| BtError::Port { node: meta.path.clone(), port: name.to_string(), message };
    let binding = port_binding(ports, meta, name)?;
    let value = match &binding.source {
        PortSource::Literal(text) => Value::Str(text.clone()),
        PortSource::Key(key) => match blackboard.get(key) {
            Some(Value::Empty) | None => return Err(error(format!("blackboard entry `{key}` is not set"))),
            Some(v) => v,
        },
        PortSource::Unset => return Err(error("not set in the XML and has no default".into())),
    };
    if let Some(v) = T::from_value(&value) {
        return Ok(v);
    }
    if let Value::Str(text) = &value {
        if let Some(v) = enums.get(text.trim()).and_then(|&e| T::from_value(&Value::Int(e))) {
            return Ok(v);
        }
    }
    Err(error(format!("cannot convert {value:?} to {}", T::port_type().cpp_name())))
}

pub(crate) fn write_port(
    ports: &[PortBinding],
    meta: &NodeMeta,
    blackboard: &Blackboard,
    enums: &ScriptEnums,
    name: &str,
    value: Value,
) -> Result<(), BtError> {
    let binding = port_binding(ports, meta, name)?;
    if binding.direction == PortDirection::Input {
        return Err(BtError::Port {
            node: meta.path.clone(),
            port: name.to_string(),
            message: "is an input port; only output and inout ports can be written".into(),
        });
    }
    match &binding.source {
        PortSource::Key(key) => blackboard.set_with_enums(key, value, enums),
        PortSource::Literal(text) => Err(BtError::Port {
            node: meta.path.clone(),
            port: name.to_string(),
            message: format!("output port holds the literal `{text}`, not a `{{key}}`"),
        }),
        PortSource::Unset => Err(BtError::Port {
            node: meta.path.clone(),
            port: name.to_string(),
            message: "output port is not connected to a blackboard entry".into(),
        }),
    }
}
